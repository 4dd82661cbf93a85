"""``rigbridge import-osim`` and ``rigbridge sim make-rig``: from an .osim file to a moving virtual
rig, as a user runs them (subprocesses)."""

from __future__ import annotations

import csv
import subprocess
import sys

import numpy as np

from rigbridge.formats import load_body
from rigbridge.formats.calibration_xml import load_calibration
from tests.conftest import REFERENCE

RAJAGOPAL = REFERENCE / "opensim" / "Rajagopal2016.osim"
KNEE_JOINTS = "walker_knee_r,patellofemoral_r"


def rigbridge(*args: str, cwd=None) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "rigbridge", *args], capture_output=True, text=True,
                          timeout=120, cwd=cwd)


def test_commands_have_help():
    for command in (["import-osim"], ["sim", "make-rig"]):
        result = rigbridge(*command, "--help")
        assert result.returncode == 0 and "usage: rigbridge" in result.stdout
    assert "--joints" in rigbridge("import-osim", "--help").stdout


def test_import_writes_a_body_and_says_what_it_skipped(tmp_path):
    out = tmp_path / "rajagopal_knee.xml"
    result = rigbridge("import-osim", str(RAJAGOPAL), "--joints", KNEE_JOINTS, "-o", str(out))
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip() == (f"{out}: body 'rajagopal_knee': 3 joints, 6 Dofs (5 driven), "
                                     "0 Modifiers, 5 Couplings")
    skipped = [line for line in result.stderr.splitlines() if "skipped" in line]
    assert len(skipped) == 1 and "97 forces (muscles, actuators)" in skipped[0] and "66 markers" in skipped[0]
    body = load_body(out)
    assert body.name == "rajagopal_knee" and body.joints[0].name == "femur_r"
    assert rigbridge("validate", str(out)).returncode == 0


def test_a_broken_model_is_one_error_line_and_no_file(tmp_path):
    broken = tmp_path / "broken.osim"
    lines = RAJAGOPAL.read_text().splitlines()
    at = next(i for i, line in enumerate(lines) if '<CustomJoint name="walker_knee_r">' in line)
    lines.insert(at + 1, "<twist>0.1</twist>")
    broken.write_text("\n".join(lines))
    out = tmp_path / "knee.xml"
    result = rigbridge("import-osim", str(broken), "--joints", KNEE_JOINTS, "-o", str(out))
    assert result.returncode == 2
    assert result.stderr.startswith(f"rigbridge: error: {broken}:{at + 2}:")
    assert "<twist>" in result.stderr and result.stderr.count("\n") == 1
    assert not out.exists()


def test_the_imported_knee_plays_on_a_generated_virtual_rig(tmp_path):
    """import-osim, sim make-rig, play: every sent value inside the imported limits, the guard
    clamping what the motion asks beyond them, the virtual knee following."""
    assert rigbridge("import-osim", str(RAJAGOPAL), "--joints", KNEE_JOINTS, "-o", "knee.xml",
                     cwd=tmp_path).returncode == 0
    made = rigbridge("sim", "make-rig", "knee.xml", cwd=tmp_path)
    assert made.returncode == 0, made.stderr
    assert "play a motion on it: rigbridge play knee.xml MOTION.xml --bus sim:knee.rig.toml " \
           "--calibration knee.cal.xml" in made.stdout
    body = load_body(tmp_path / "knee.xml")
    calibration = load_calibration(tmp_path / "knee.cal.xml", body)
    checked = rigbridge("validate", "knee.cal.xml", cwd=tmp_path)  # its body found beside it
    assert checked.returncode == 0, checked.stderr
    assert "calibration for body 'knee': 1 servo (ids 1)" in checked.stdout
    assert calibration.dofs == ("walker_knee_r.knee_angle_r",)
    flexion = "walker_knee_r.knee_angle_r"
    (tmp_path / "bend.xml").write_text(f"""<?xml version="1.0" encoding="UTF-8"?>
<motion name="bend" body="knee.xml" version="1.0">
  <keyframe time_s="0"><set dof="{flexion}" value="0"/></keyframe>
  <keyframe time_s="1"><set dof="{flexion}" value="135"/></keyframe>
  <keyframe time_s="1.6"><set dof="{flexion}" value="135"/></keyframe>
  <keyframe time_s="2.6"><set dof="{flexion}" value="30"/></keyframe>
  <keyframe time_s="3.2"><set dof="{flexion}" value="30"/></keyframe>
</motion>
""")
    played = rigbridge("play", "knee.xml", "bend.xml", "--bus", "sim:knee.rig.toml", "--calibration",
                       "knee.cal.xml", "--record", "run.csv", cwd=tmp_path)
    assert played.returncode == 0, played.stderr
    assert f"{flexion}: effective limit" in played.stdout  # 135 asked, 120 the model's maximum
    with (tmp_path / "run.csv").open(newline="") as f:
        rows = list(csv.DictReader(f))
    sent = np.array([float(r[f"{flexion}.sent"]) for r in rows])
    measured = np.array([float(r[f"{flexion}.measured"]) for r in rows])
    top = body.dof(flexion).max
    assert sent.max() <= top + 1e-9 and sent.max() > top - 0.1  # clamped to, and reaching, 120 degrees
    assert measured.max() <= top + 0.2
    assert abs(measured[-1] - 30) < 1.0  # the virtual servo followed back to 30 degrees
    patella = np.array([float(r["patellofemoral_r.rotation1.sent"]) for r in rows])
    assert patella.min() < -90  # the patella turned with the knee, through its Coupling


def test_names_that_are_not_rigbridge_names(tmp_path, capsys):
    """OpenSim names may hold spaces and dots; rigbridge's may not: they are changed, and said so.
    A --name that is not a rigbridge name is refused (the user asked for it as written)."""
    from rigbridge.cli import main

    odd = tmp_path / "odd.osim"
    odd.write_text(RAJAGOPAL.read_text().replace('name="walker_knee_r"', 'name="walker knee.r"'))
    assert main(["import-osim", str(odd), "--joints", "walker knee.r", "-o", str(tmp_path / "3d-knee.xml")]) == 0
    err = capsys.readouterr().err
    assert "note: OpenSim names that are not rigbridge names were changed: 'walker knee.r' -> 'walker_knee_r'" in err
    body = load_body(tmp_path / "3d-knee.xml")
    assert body.name == "_3d-knee" and "walker_knee_r.knee_angle_r" in body.dof_names
    assert main(["import-osim", str(odd), "--joints", "walker knee.r", "-o", str(tmp_path / "k.xml"),
                 "--name", "my knee"]) == 2
    assert "the body name 'my knee' must start with a letter" in capsys.readouterr().err
    assert not (tmp_path / "k.xml").exists()


def test_make_rig_for_a_bundled_body_writes_here_not_into_the_package(tmp_path):
    from rigbridge import data

    made = rigbridge("sim", "make-rig", "arm", cwd=tmp_path)
    assert made.returncode == 0, made.stderr
    assert (tmp_path / "arm.rig.toml").exists() and (tmp_path / "arm.cal.xml").exists()
    assert not data.path("arm").with_suffix(".rig.toml").exists()
    assert "rigbridge play arm MOTION.xml --bus sim:arm.rig.toml --calibration arm.cal.xml" in made.stdout
