"""``rigbridge calibrate`` in-process on the virtual rigs, with a fake person at the keyboard.

The person reads the last instruction the command printed, moves the joint it names by hand
(VirtualServo.move_by_hand) to where the rig's true mounting puts that point, and presses
Enter. To reach the virtual bus the command opens, the ``sim:`` opener is wrapped.
"""

from __future__ import annotations

import re
from collections.abc import Callable

import pytest

from rigbridge import data
from rigbridge.calibration import Calibration
from rigbridge.cli import main
from rigbridge.formats import load_body
from rigbridge.formats.calibration_xml import load_calibration
from rigbridge.servo import bus as bus_module
from rigbridge.servo.bus import SIM_PREFIX, ServoBus

INSTRUCTION = re.compile(r"Move (\S+) to (?:its )?(.+) \((\S+) (?:deg|mm)\), then press Enter")
KNEE_SERVOS = ["--servo", "femur_tibia.flexion=1", "--servo", "femur_tibia.rotation=2",
               "--servo", "femur_patella.flexion=3"]


def bundled(name: str) -> Calibration:
    return load_calibration(data.path(f"{name}_calibration"), load_body(data.path(name)))


@pytest.fixture
def buses(monkeypatch) -> list[ServoBus]:
    """Every bus a ``sim:`` spec opens from now on, in order."""
    opened: list[ServoBus] = []
    open_sim = bus_module.SPEC_OPENERS[SIM_PREFIX]

    def keep(spec: str, **options) -> ServoBus:
        opened.append(open_sim(spec, **options))
        return opened[-1]

    monkeypatch.setitem(bus_module.SPEC_OPENERS, SIM_PREFIX, keep)
    return opened


class Person:
    """A fake stdin: each readline() is a person doing what the last instruction said, then Enter.

    ``answers``, one a readline while they last: "move" (as asked), "stay" (Enter, the joint left
    where it is), an int (the joint moved to that tick instead) or any other text, typed.
    """

    def __init__(self, capsys, buses: list[ServoBus], mounting: Calibration | None,
                 interrupt_at: int | None = None, lines: int | None = None, answers: list | None = None):
        self.capsys, self.buses, self.mounting = capsys, buses, mounting
        self.interrupt_at, self.lines = interrupt_at, lines
        self.answers = list(answers or [])
        self.out = ""
        self.err = ""
        self.enters = 0

    def readline(self) -> str:
        self.read_output()
        self.enters += 1
        if self.enters == self.interrupt_at:
            raise KeyboardInterrupt
        if self.lines is not None and self.enters > self.lines:
            return ""  # the input ends
        dof, _, value = INSTRUCTION.findall(self.out)[-1]
        answer = self.answers.pop(0) if self.answers else "move"
        if isinstance(answer, str) and answer not in ("move", "stay"):
            return answer + "\n"
        if self.mounting is not None and answer != "stay":
            servo = self.mounting.servo_of(dof)
            virtual = next(s for s in self.buses[-1].virtual.servos if s.id == servo.servo_id)
            virtual.move_by_hand(answer if isinstance(answer, int) else round(float(servo.to_ticks(float(value)))))
        return "\n"

    def read_output(self) -> None:
        captured = self.capsys.readouterr()
        self.out += captured.out
        self.err += captured.err


@pytest.fixture
def run(capsys, buses, monkeypatch) -> Callable[..., tuple[int, Person]]:
    def calibrate(*args: str, mounting: Calibration | None = None, **person) -> tuple[int, Person]:
        stdin = Person(capsys, buses, mounting, **person)
        monkeypatch.setattr("sys.stdin", stdin)
        status = main(["calibrate", *args])
        stdin.read_output()
        return status, stdin

    return calibrate


def assert_same_calibration(got: Calibration, expected: Calibration) -> None:
    assert (got.body_name, got.bus, got.passive) == (expected.body_name, expected.bus, expected.passive)
    assert len(got.servos) == len(expected.servos)
    for mine, theirs in zip(got.servos, expected.servos):
        assert (mine.dof, mine.servo_id, mine.model, mine.direction) == \
            (theirs.dof, theirs.servo_id, theirs.model, theirs.direction)
        assert mine.ratio == pytest.approx(theirs.ratio, abs=1e-3)
        assert (mine.reference_ticks, mine.range_ticks) == (theirs.reference_ticks, theirs.range_ticks)


def test_calibrating_the_virtual_knee_by_hand_writes_the_bundled_calibration(run, buses, tmp_path):
    out = tmp_path / "knee.xml"
    status, person = run("knee", "--bus", "sim:knee", "-o", str(out), *KNEE_SERVOS, mounting=bundled("knee"))
    assert status == 0, person.err
    assert_same_calibration(load_calibration(out, load_body(data.path("knee"))), bundled("knee"))
    lines = person.out.splitlines()
    assert "Calibrating body 'knee' on sim:knee: 3 servos, 8 points; " in lines[0]
    assert "Torque is off on servos 1, 2, 3: move the joints by hand." in lines
    assert "[1/8] Move femur_tibia.flexion to its rest position and minimum (0 deg), then press Enter" in lines
    assert "[2/8] Move femur_tibia.flexion to its maximum (120 deg), then press Enter" in lines
    assert "[4/8] Move femur_tibia.rotation to its minimum (-10 deg), then press Enter" in lines
    assert "      now: servo 1 at 2048 ticks (about 0.0 deg)" in lines  # before the person moves it
    assert "      captured servo 1 at 3413 ticks (about 120.0 deg)" in lines
    assert "femur_tibia.flexion              1        +1  1            2048..3413" in lines
    assert "femur_tibia.rotation             2        +1  1            1934..2162" in lines
    assert lines[-1] == f"wrote {out}"
    rotation = next(s for s in buses[-1].virtual.servos if s.id == 2)  # the command has closed its bus
    assert (rotation.table.get("Min Position Limit"), rotation.table.get("Max Position Limit")) == (1934, 2162)
    assert not any(s.torque_on for s in buses[-1].virtual.servos)
    assert "VIRTUAL" not in person.err  # --bus was given


def test_without_servo_the_scan_assigns_the_independent_dofs_in_order(run, tmp_path):
    out = tmp_path / "arm.xml"
    status, person = run("arm", "--bus", "sim:arm", "-o", str(out), "--passive", "shoulder.rotation",
                         mounting=bundled("arm"))
    assert status == 0, person.err
    assert "  shoulder.flexion = servo 1" in person.out and "  wrist.abduction = servo 6" in person.out
    assert "shoulder.rotation            passive (moved by nothing)" in person.out
    assert_same_calibration(load_calibration(out, load_body(data.path("arm"))), bundled("arm"))


def test_the_knee_without_servo_calibrates_its_one_independent_dof(run, tmp_path):
    out = tmp_path / "knee.xml"
    status, person = run("knee", "--bus", "sim:knee", "-o", str(out), mounting=bundled("knee"))
    assert status == 0, person.err
    assert "  femur_tibia.flexion = servo 1" in person.out
    assert "servos 2, 3 left out" in person.out
    assert load_calibration(out).dofs == ("femur_tibia.flexion",)


def test_a_joint_that_does_not_move_is_asked_for_again_at_once(run, tmp_path):
    out = tmp_path / "knee.xml"
    status, person = run("knee", "--bus", "sim:knee", "-o", str(out), *KNEE_SERVOS, lines=3)  # nobody moves it
    assert status == 2 and not out.exists()
    lines = person.out.splitlines()
    refused = "      servo 1 reads 2048 ticks, as at its rest position and minimum (0 deg): the joint did not move"
    again = "[2/8] Move femur_tibia.flexion to its maximum (120 deg), then press Enter (q gives up)"
    assert lines.count(refused) == 2 and lines.count(again) == 2
    assert lines.index(refused) == lines.index("[2/8] Move femur_tibia.flexion to its maximum (120 deg), then "
                                               "press Enter") + 2  # right after the reading it refused
    assert not any(line.startswith("[3/8]") for line in lines)  # not one point more is asked
    assert "the input ended before femur_tibia.flexion was at its maximum (120 deg)" in person.err


def test_q_gives_up_exit_1_no_file_torque_off(run, buses, tmp_path):
    out = tmp_path / "knee.xml"
    status, person = run("knee", "--bus", "sim:knee", "-o", str(out), *KNEE_SERVOS, answers=["stay", "stay", "q"])
    assert status == 1 and not out.exists()
    assert f"rigbridge: calibration given up: {out} was not written; torque is off on every servo" in person.err
    assert "the joint did not move" in person.out
    assert not any(s.torque_on for s in buses[-1].virtual.servos)


def test_a_point_retaken_after_a_refusal_gives_the_bundled_calibration(run, tmp_path):
    out = tmp_path / "knee.xml"
    # [2/8] Enter before moving the joint, then moved; [5/8] (rotation's maximum) first moved the wrong way.
    status, person = run("knee", "--bus", "sim:knee", "-o", str(out), *KNEE_SERVOS, mounting=bundled("knee"),
                         answers=["move", "stay", "move", "move", "move", 1900, "move"])
    assert status == 0, person.err
    assert_same_calibration(load_calibration(out, load_body(data.path("knee"))), bundled("knee"))
    assert "      servo 2 reads 1900 ticks, on the wrong side: its ticks must rise (or fall) with the value " \
           "(minimum -10 deg: 1934, rest position 0 deg: 2048): was the joint moved the other way?" in person.out
    assert person.out.count("the joint did not move") == 1


def test_a_failed_run_leaves_the_old_file_whole(run, tmp_path):
    out = tmp_path / "knee.xml"
    out.write_text("the old calibration")
    status, _ = run("knee", "--bus", "sim:knee", "-o", str(out), "--servo", "femur_tibia.flexion=1")
    assert status == 2 and out.read_text() == "the old calibration"


def test_ctrl_c_aborts_without_writing_and_leaves_torque_off(run, buses, tmp_path):
    out = tmp_path / "knee.xml"
    status, person = run("knee", "--bus", "sim:knee", "-o", str(out), *KNEE_SERVOS, mounting=bundled("knee"),
                         interrupt_at=3)
    assert status == 130
    assert not out.exists()
    assert f"calibration aborted: {out} was not written; torque is off on every servo" in person.err
    assert not any(s.torque_on for s in buses[-1].virtual.servos)


def test_input_that_ends_early_is_an_error_and_no_file(run, tmp_path):
    out = tmp_path / "knee.xml"
    status, person = run("knee", "--bus", "sim:knee", "-o", str(out), "--servo", "femur_tibia.flexion=1",
                         mounting=bundled("knee"), lines=1)
    assert status == 2 and not out.exists()
    assert "the input ended before femur_tibia.flexion was at its maximum (120 deg): nothing was written" in person.err


@pytest.mark.parametrize(("args", "fragment"), [
    (["--servo", "femur_tibia.flexio=1"], "body 'knee' has no Dof 'femur_tibia.flexio'"),
    (["--servo", "femur_tibia.flexion=1", "--servo", "femur_tibia.flexion=2"], "names Dof 'femur_tibia.flexion' "
                                                                               "twice"),
    (["--servo", "femur_tibia.flexion=7"], "Dof 'femur_tibia.flexion': servo 7 did not answer"),
    (["--servo", "femur_tibia.flexion=1", "--passive", "femur_tibia.rotation"],
     "'femur_tibia.rotation' is driven by a Coupling"),
])
def test_bad_assignments_are_one_line_exit_2(run, tmp_path, args, fragment):
    status, person = run("knee", "--bus", "sim:knee", "-o", str(tmp_path / "k.xml"), *args)
    assert status == 2
    lines = person.err.strip().splitlines()
    assert len(lines) == 1 and fragment in lines[0]
    assert not (tmp_path / "k.xml").exists()


def test_too_few_servos_for_the_arm_says_what_to_do(run, tmp_path):
    status, person = run("arm", "--bus", "sim:arm", "-o", str(tmp_path / "arm.xml"))
    assert status == 2
    assert "the scan found 6 servos (1, 2, 3, 4, 5, 6) for 7 independent Dofs" in person.err
    assert "--passive DOF" in person.err


def test_a_missing_output_folder_is_refused_before_anything_moves(run, tmp_path):
    status, person = run("knee", "--bus", "sim:knee", "-o", str(tmp_path / "nowhere" / "k.xml"))
    assert status == 2 and f"cannot write the file: no folder {str(tmp_path / 'nowhere')!r}" in person.err


def test_an_output_that_is_a_folder_is_refused_before_anything_moves(run, tmp_path):
    """Before: refused only when the file was written, after the person had moved every joint."""
    status, person = run("knee", "--bus", "sim:knee", "-o", str(tmp_path))
    assert status == 2 and "cannot write the file: that is a folder" in person.err
    assert "Move" not in person.out


def test_a_malformed_servo_option_is_a_usage_error(run, tmp_path):
    with pytest.raises(SystemExit) as exited:
        run("knee", "-o", str(tmp_path / "k.xml"), "--servo", "femur_tibia.flexion:1")
    assert exited.value.code == 2


def test_help_documents_every_option_with_an_example(capsys):
    with pytest.raises(SystemExit) as exited:
        main(["calibrate", "--help"])
    assert exited.value.code == 0
    text = capsys.readouterr().out
    assert text.startswith("usage: rigbridge calibrate")
    for option in ("BODY", "--bus", "-o FILE", "--servo DOF=ID", "--passive DOF", "--extra-points N", "example:",
                   "rigbridge calibrate knee --bus /dev/ttyUSB0 -o my_knee.xml", "130"):
        assert option in text, option
