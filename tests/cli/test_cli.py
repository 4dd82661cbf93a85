"""The rigbridge command, run as a user runs it: a subprocess, its output and exit status."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from rigbridge import data


def rigbridge(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "rigbridge", *args], capture_output=True, text=True)


@pytest.mark.parametrize("command", [[], ["validate"], ["pose"], ["demo"]])
def test_every_command_has_help(command):
    result = rigbridge(*command, "--help")
    assert result.returncode == 0
    assert "usage: rigbridge" in result.stdout


@pytest.mark.parametrize("name", data.BODIES + data.MOTIONS)
def test_validate_every_bundled_file(name):
    result = rigbridge("validate", str(data.path(name)))
    assert result.returncode == 0, result.stderr
    assert ": ok: " in result.stdout


def test_validate_summarizes_the_knee():
    out = rigbridge("validate", "knee").stdout
    assert "4 joints, 6 Dofs (5 driven), 0 Modifiers, 5 Couplings" in out


def test_validate_broken_file_prints_one_line_and_exits_2(tmp_path):
    broken = tmp_path / "broken.xml"
    broken.write_text('<body name="b" version="1.0">\n  <joint name="j" type="fixed">\n</body>\n')
    result = rigbridge("validate", str(broken))
    assert result.returncode == 2
    assert result.stdout == ""
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1
    assert f"{broken}:3:" in lines[0]


def test_pose_table_reports_every_dof_and_joint():
    result = rigbridge("pose", "knee", "femur_tibia.flexion=30")
    assert result.returncode == 0, result.stderr
    for name in ("femur_tibia.flexion", "femur_tibia.rotation", "femur_menisci.translation",
                 "femur_patella.flexion", "joint femur_patella (plane), parent world_femur"):
        assert name in result.stdout
    flexion_line = next(line for line in result.stdout.splitlines() if line.startswith("femur_tibia.flexion"))
    assert flexion_line.split()[1:4] == ["30.000", "deg", "0.250"]


def test_pose_json_has_the_documented_shape():
    result = rigbridge("pose", "knee", "femur_tibia.flexion=p0.5", "--json")
    assert result.returncode == 0, result.stderr
    out = json.loads(result.stdout)
    flexion = out["dofs"]["femur_tibia.flexion"]
    assert {"value", "param", "min", "max", "comfort"} <= set(flexion)
    assert flexion["value"] == pytest.approx(60.0) and flexion["param"] == pytest.approx(0.5)
    tibia = out["joints"]["femur_tibia"]
    assert tibia["parent"] == "world_femur"
    assert len(tibia["lim"]) == 4 and all(len(row) == 4 for row in tibia["gim"])
    assert tibia["gim"][1][3] == pytest.approx(900 - 405.5, abs=0.5)  # millimetres


def test_pose_out_of_range_is_reported_not_moved():
    result = rigbridge("pose", "knee", "femur_tibia.flexion=130", "--json")
    assert result.returncode == 1
    out = json.loads(result.stdout)
    assert out["dofs"]["femur_tibia.flexion"]["value"] == 130
    assert "femur_tibia.flexion" in out["violations"]
    assert "femur_tibia.flexion is outside its effective range" in result.stderr


@pytest.mark.parametrize(
    ("args", "fragment"),
    [
        (["knee", "femur_tibia.rotation=3"], "driven by a Coupling"),
        (["knee", "femur_tibia.flex=3"], "no Dof 'femur_tibia.flex'"),
        (["knee", "femur_tibia.flexion"], "cannot read"),
        (["knee", "femur_tibia.flexion=p1.5"], "must lie in 0..1"),
        (["knee", "femur_tibia.flexion=nan"], "value of 'femur_tibia.flexion' must be a finite number, got nan"),
        (["knee", "femur_tibia.flexion=inf", "--bus", "sim:knee"],
         "value of 'femur_tibia.flexion' must be a finite number, got inf"),
        (["nosuchbody"], "nosuchbody"),
    ],
)
def test_pose_bad_input_is_one_line_exit_2(args, fragment):
    result = rigbridge("pose", *args)
    assert result.returncode == 2
    assert len(result.stderr.strip().splitlines()) == 1
    assert fragment in result.stderr


@pytest.mark.parametrize("command", [["scan"], ["servo"], ["servo", "read"], ["servo", "write"], ["servo", "reboot"],
                                     ["servo", "torque"], ["sim"], ["sim", "serve"]])
def test_servo_commands_have_help(command):
    result = rigbridge(*command, "--help")
    assert result.returncode == 0 and "usage: rigbridge" in result.stdout


def test_scan_defaults_to_the_virtual_knee_and_says_so():
    result = rigbridge("scan", "--ids", "0-5")
    assert result.returncode == 0, result.stderr
    assert "VIRTUAL knee" in result.stderr
    rows = [line.split() for line in result.stdout.splitlines() if line[:3].strip().isdigit()]
    assert [(r[0], r[1], r[4]) for r in rows] == [("1", "XL430-W250-T", "2.0"), ("2", "XL430-W250-T", "2.0"),
                                                 ("3", "XL430-W250-T", "2.0")]
    assert "3 servos found on sim:knee" in result.stdout
    # The virtual rig's file says its rate: that rate only, not the seven a real port gets.
    assert "sim:knee is a virtual rig at 57600 baud: scanning at that rate only" in result.stderr
    assert {r[3] for r in rows} == {"57600"}


def test_servo_read_write_and_refusals_on_the_virtual_arm():
    assert rigbridge("servo", "read", "1", "Model Number", "--bus", "sim:arm").stdout.strip() == "1020"
    degrees = rigbridge("servo", "read", "3", "Present Position", "--physical", "--bus", "sim:arm")
    assert degrees.stdout.strip() == "180 deg"
    refused = rigbridge("servo", "write", "1", "Present Position", "5", "--bus", "sim:arm")
    assert refused.returncode == 2 and "Access Error" in refused.stderr
    missing = rigbridge("servo", "read", "9", "ID", "--bus", "sim:arm")
    assert missing.returncode == 2 and "servo 9 did not answer" in missing.stderr


@pytest.mark.parametrize(("args", "fragment"), [
    (["servo", "reboot", "254"], "servo id 254 is the broadcast id: every servo on the bus would act on it"),
    (["servo", "torque", "300", "off"], "servo id 300 is not one a servo can have: Protocol 2.0 ids are 0 to 252"),
    (["servo", "write", "1", "LED", "1.5"], "servo 1: LED = 1.5 is not a whole number of its raw unit (not sent)"),
    (["servo", "write", "1", "Goal Position", "nan", "--physical"], "Goal Position = nan is not a finite number"),
])
def test_servo_bad_input_is_one_line_exit_2(args, fragment):
    result = rigbridge(*args, "--bus", "sim:knee")
    assert result.returncode == 2 and len(result.stderr.strip().splitlines()) == 1
    assert fragment in result.stderr


@pytest.mark.parametrize(("args", "fragment"), [
    (["play", "knee", "knee_flexion_cycle", "--rate", "inf"], "argument --rate: 'inf' is not a finite number"),
    (["play", "knee", "knee_flexion_cycle", "--speed", "nan"], "argument --speed: 'nan' is not a finite number"),
    (["play", "knee", "knee_flexion_cycle", "--speed", "0"], "argument --speed: '0' is not a positive number"),
    (["preview", "knee", "--motion", "knee_flexion_cycle", "--video", "v.mp4", "--fps", "inf"],
     "argument --fps: 'inf' is not a finite number"),
    (["scan", "--bauds", "0"], "argument --bauds: '0' is not a positive number"),
    (["sim", "make-rig", "knee", "--baud", "12345"], "--baud 12345: XL430-W250-T talks at 9600, 57600, "),
])
def test_a_number_option_out_of_its_range_is_refused_before_anything_runs(args, fragment, tmp_path):
    result = subprocess.run([sys.executable, "-m", "rigbridge", *args], capture_output=True, text=True, cwd=tmp_path)
    assert result.returncode == 2 and fragment in result.stderr
    assert not list(tmp_path.iterdir())  # nothing written


@pytest.mark.parametrize(("args", "fragment"), [
    (["serve", "knee", "--name", "bad"], "a rig's name is LAB/RIG, two parts of letters, digits, - and _"),
    (["demo", "--bus", "zenoh:a/b/c"], "a rig's name is LAB/RIG"),
    (["serve", "knee", "--name", "lab/knee", "--listen", "garbage"],
     "'garbage' to listen on: not a Zenoh endpoint: write PROTOCOL/ADDRESS, such as tcp/127.0.0.1:7447"),
    (["rigs", "--zenoh-connect", "garbage"], "'garbage' to connect to: not a Zenoh endpoint"),
])
def test_a_bad_rig_name_or_endpoint_is_one_line_exit_2(args, fragment):
    result = rigbridge(*args)
    errors = [line for line in result.stderr.splitlines() if line.startswith("rigbridge: error:")]
    assert result.returncode == 2 and "Traceback" not in result.stderr, result.stderr
    assert len(errors) == 1 and fragment in errors[0]


def test_an_output_that_cannot_be_written_is_refused_before_the_work(tmp_path):
    """A folder where a file should go, a folder that is not there: one line, exit 2, and for a
    rig, before it opens (before: a traceback, after the run or with the rig open)."""
    folder, picture_file = tmp_path / "out", tmp_path / "knee.xml"
    folder.mkdir()
    picture_file.write_text("not a folder")
    cases = [
        (["preview", "knee", "--png", str(folder)], f"{folder}: cannot write the file: that is a folder"),
        (["play", "knee", "knee_flexion_cycle", "--record", str(tmp_path / "nowhere" / "run.csv")],
         f"cannot write the file: no folder {str(tmp_path / 'nowhere')!r}"),
        (["play", "knee", "knee_flexion_cycle", "--record", str(folder)], "cannot write the file: that is a folder"),
        (["demo", "--pictures", str(picture_file)], "that is a file, not a folder for the pictures"),
    ]
    for args, fragment in cases:
        result = rigbridge(*args)
        assert result.returncode == 2 and len(result.stderr.strip().splitlines()) == 1, (args, result.stderr)
        assert fragment in result.stderr
        assert "playing" not in result.stdout and "rigbridge demo:" not in result.stdout  # nothing ran
    assert [p.name for p in folder.iterdir()] == [] and picture_file.read_text() == "not a folder"


def test_a_missing_port_is_one_clear_line():
    result = rigbridge("scan", "--bus", "/dev/ttyUSB99")
    assert result.returncode == 2
    assert "cannot open /dev/ttyUSB99" in result.stderr and "plugged in" in result.stderr
