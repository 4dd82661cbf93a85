"""``rigbridge play``, ``pose --bus`` and ``demo`` as a user runs them (subprocesses)."""

from __future__ import annotations

import csv
import re
import subprocess
import sys

import numpy as np
import pytest

RIGBRIDGE = [sys.executable, "-m", "rigbridge"]


def rigbridge(*args: str, cwd=None) -> subprocess.CompletedProcess:
    return subprocess.run([*RIGBRIDGE, *args], capture_output=True, text=True, timeout=120, cwd=cwd)


@pytest.mark.parametrize("command", [["play"], ["pose"], ["demo"]])
def test_rig_commands_have_help(command):
    result = rigbridge(*command, "--help")
    assert result.returncode == 0 and "usage: rigbridge" in result.stdout
    if command != ["demo"]:
        assert "--calibration" in result.stdout and "--strict" in result.stdout


def ticks_played(stdout: str) -> tuple[int, int]:
    """(ticks sent, ticks missed) from a run's summary. A loaded machine may miss a tick (the
    play loop skips it rather than fall behind), so tests count both, never timing alone."""
    found = re.search(r"^(\d+) ticks at 100 Hz in .*missed ticks (\d+),", stdout, re.MULTILINE)
    assert found, stdout
    return int(found.group(1)), int(found.group(2))


def test_play_defaults_to_the_virtual_rig_says_so_and_records(tmp_path):
    record = tmp_path / "run.csv"
    result = rigbridge("play", "arm", "wrist_circumduction", "--record", str(record))
    assert result.returncode == 0, result.stderr
    assert "using sim:arm, the bundled VIRTUAL arm rig" in result.stderr
    ticks, missed = ticks_played(result.stdout)
    assert ticks + missed == 401  # 4 s at 100 Hz
    assert "wrist.abduction: effective limit" in result.stdout  # the Figure 8 Modifier at work
    with record.open(newline="") as f:
        rows = list(csv.reader(f))
    assert len(rows) == ticks + 1 and rows[0][0] == "t_s" and rows[0][-1] == "wrist.abduction.measured"
    picture = record.with_suffix(".png")
    assert f"plot: {picture}" in result.stdout
    assert picture.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_play_strict_refuses_a_motion_outside_the_limits(tmp_path):
    record = tmp_path / "run.csv"
    result = rigbridge("play", "arm", "wrist_circumduction", "--strict", "--record", str(record))
    assert result.returncode == 2
    assert "rigbridge: stopped: wrist.abduction = " in result.stderr
    assert "is outside its effective range" in result.stderr and "Modifier of wrist.flexion" in result.stderr
    rows = len(record.read_text().splitlines()) - 1
    assert 0 < rows < 401 and f"recording: {record} ({rows} rows)" in result.stdout
    assert "tracking error" in result.stdout  # the summary of the run up to the refusal


def test_play_on_a_real_port_needs_a_calibration():
    result = rigbridge("play", "knee", "knee_flexion_cycle", "--bus", "/dev/ttyUSB9")
    assert result.returncode == 2
    assert "give --calibration FILE" in result.stderr


def test_play_names_a_missing_port(tmp_path):
    from rigbridge import data

    result = rigbridge("play", "knee", "knee_flexion_cycle", "--bus", "/dev/ttyUSB9",
                       "--calibration", str(data.path("knee_calibration")))
    assert result.returncode == 2
    assert "/dev/ttyUSB9" in result.stderr


def test_play_refuses_a_calibration_of_another_body():
    from rigbridge import data

    result = rigbridge("play", "knee", "knee_flexion_cycle", "--calibration", str(data.path("arm_calibration")))
    assert result.returncode == 2
    assert "arm_calibration.xml" in result.stderr and "is for body 'arm', not 'knee'" in result.stderr


def test_pose_with_a_bus_moves_the_rig_and_prints_the_measured_posture():
    result = rigbridge("pose", "knee", "femur_tibia.flexion=45", "--bus", "sim:knee")
    assert result.returncode == 0, result.stderr
    line = next(x for x in result.stdout.splitlines() if x.strip().startswith("femur_tibia.flexion"))
    assert float(line.split()[1]) == pytest.approx(45, abs=0.1)


def test_pose_beyond_the_limit_is_clamped_and_says_so():
    result = rigbridge("pose", "knee", "femur_tibia.flexion=150", "--bus", "sim:knee")
    assert result.returncode == 1
    assert "guard: femur_tibia.flexion: effective limit" in result.stdout


def test_demo_plays_the_knee_on_the_virtual_rig(tmp_path):
    result = rigbridge("demo", cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    assert "bundled VIRTUAL knee rig" in result.stdout
    rows = [line.split() for line in result.stdout.splitlines() if line[:1] == " " and line.split()[0][0].isdigit()
            and line.split()[-1] in ("ok", "OUTSIDE")]
    asked = [float(r[1]) for r in rows]
    measured = [float(r[2]) for r in rows]
    assert len(rows) == 9 and max(asked) == pytest.approx(120) and asked[0] == asked[-1] == 0
    assert all(abs(a - m) < 2.0 for a, m in zip(asked, measured))  # the servos follow
    assert all(r[-1] == "ok" for r in rows)
    assert sum(ticks_played(result.stdout)) == 401 and "tracking error" in result.stdout


def test_play_says_when_a_motion_sets_a_dof_no_servo_moves(tmp_path):
    motion = tmp_path / "rotate.xml"
    motion.write_text('<motion name="rotate" version="1.0" body="arm">\n'
                      '  <keyframe time_s="0"><set dof="shoulder.rotation" value="0"/></keyframe>\n'
                      '  <keyframe time_s="0.2"><set dof="shoulder.rotation" value="30"/></keyframe>\n'
                      '</motion>\n')
    result = rigbridge("play", "arm", str(motion))
    assert result.returncode == 0, result.stderr
    assert "the motion sets shoulder.rotation, which is passive (no servo): nothing moves it" in result.stderr


def test_demo_leaves_a_picture_and_a_film_of_its_run(tmp_path):
    from PIL import Image

    result = rigbridge("demo", "--pictures", str(tmp_path / "pictures"))
    assert result.returncode == 0, result.stderr
    assert "pictures: " in result.stdout and "blue ghost" in result.stdout
    with Image.open(tmp_path / "pictures" / "knee.png") as image:
        assert image.size == (960, 720)
    with Image.open(tmp_path / "pictures" / "knee.gif") as film:
        assert film.n_frames == 41  # 4 s at 10 frames a second
        # The measured ghost shows in every frame, though it lies almost exactly under the bones:
        # pixels of its outline's blue (rigbridge.preview.scene.GHOST_OUTLINE), which nothing else has.
        for k in (0, 20, 40):
            film.seek(k)
            rgb = np.asarray(film.convert("RGB")).astype(int)
            blue = (rgb[..., 2] > 180) & (rgb[..., 0] < 110) & (rgb[..., 2] - rgb[..., 0] > 100)
            assert blue.sum() > 200, f"frame {k}: {blue.sum()} ghost pixels"


def test_demo_without_pictures_writes_nothing(tmp_path):
    result = rigbridge("demo", "--no-pictures", cwd=tmp_path)
    assert result.returncode == 0 and list(tmp_path.iterdir()) == []


def test_demo_without_gl_plays_and_says_how_to_get_pictures(tmp_path, monkeypatch, capsys):
    from rigbridge.cli import main
    from rigbridge.preview import render
    from rigbridge.preview.context import PreviewUnavailable

    def no_gl():
        raise PreviewUnavailable("no OpenGL context could be made ... apt install libegl1 libgl1 libgl1-mesa-dri")

    monkeypatch.setattr(render, "create_context", no_gl)
    assert main(["demo", "--pictures", str(tmp_path / "pictures")]) == 0
    out = capsys.readouterr().out
    assert sum(ticks_played(out)) == 401
    assert "pictures: none (no OpenGL context could be made ... apt install libegl1 libgl1 libgl1-mesa-dri)" in out


def test_a_motion_whose_file_names_another_body_plays_saying_so(tmp_path):
    """Its Dofs are the body's (or it would be refused), but the file says it is another body's:
    a copy edited for a new rig, or the wrong file. ``validate`` checks it against the body it
    names; ``play`` says which it plays it on."""
    from rigbridge import data

    text = data.path("knee_flexion_cycle").read_text()
    moved = tmp_path / "cycle.xml"
    moved.write_text(text.replace('body="knee"', 'body="arm"', 1))
    result = rigbridge("play", "knee", str(moved), "--rate", "50")
    assert result.returncode == 0, result.stderr
    assert (f"rigbridge: warning: {moved}: a motion of body 'arm' (its body attribute), played on 'knee', whose "
            "Dofs it sets") in result.stderr
    plain = rigbridge("play", "knee", "knee_flexion_cycle", "--rate", "50")
    assert plain.returncode == 0 and "a motion of body" not in plain.stderr
