"""Faults in the middle of a run, and what the user sees: a servo that stops answering, an
overload shutdown, Ctrl-C and SIGTERM. In each case the rig stops commanding, applies its stop
policy to the servos that still answer, keeps every sample taken, and says what happened."""

from __future__ import annotations

import csv
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from rigbridge import data
from rigbridge.errors import RigFault
from rigbridge.formats import save_motion
from rigbridge.motion import Keyframe, Motion
from rigbridge.sim.rig import bundled_path

RIGBRIDGE = [sys.executable, "-m", "rigbridge"]


def rows_of(path: Path) -> list[list[str]]:
    with path.open(newline="") as f:
        return list(csv.reader(f))


def knee_rig_with_stop(tmp_path: Path, high_ticks: int) -> Path:
    """The bundled knee rig, but its frame stops flexion at ``high_ticks`` (a jammed joint)."""
    text = bundled_path("knee").read_text().replace("stops_ticks = [1900, 3600]", f"stops_ticks = [1900, {high_ticks}]")
    path = tmp_path / "jammed_knee.toml"
    path.write_text(text)
    return path


def hold_at(flexion_deg: float, seconds: float) -> Motion:
    return Motion("hold", "knee", (Keyframe(0.0, {"femur_tibia.flexion": 0.0}),
                                   Keyframe(1.0, {"femur_tibia.flexion": flexion_deg}),
                                   Keyframe(1.0 + seconds, {"femur_tibia.flexion": flexion_deg})))


def test_a_servo_that_stops_answering_stops_the_run(open_knee, knee_cycle, tmp_path):
    rig, virtual = open_knee(torque=True)
    record = tmp_path / "run.csv"

    def unplug(tick):
        if tick.t_s >= 1.0:
            virtual.faults_of(2).vanished = True

    with pytest.raises(RigFault) as caught:
        rig.play(knee_cycle, record=record, on_tick=unplug)
    fault = caught.value
    assert fault.reason == "servo lost" and fault.servo_id == 2
    assert "servo 2 (femur_tibia.rotation) stopped answering" in str(fault)
    rows = rows_of(record)
    assert len(rows) - 1 == fault.stats.ticks == 101  # every tick up to t = 1.0 s, none after
    assert float(rows[-1][0]) == pytest.approx(1.0)
    # Stop policy "hold": the servos that answer hold, their watchdog off so they keep holding.
    for sid in (1, 3):
        assert virtual.servo(sid).table.get("Torque Enable") == 1
        assert virtual.servo(sid).table.get("Bus Watchdog") == 0


def test_the_torque_off_policy_lets_the_joints_go(open_knee, knee_cycle):
    rig, virtual = open_knee(torque=True, stop_policy="torque_off")

    def unplug(tick):
        if tick.t_s >= 0.5:
            virtual.faults_of(1).vanished = True

    with pytest.raises(RigFault, match="servo 1 .* stopped answering"):
        rig.play(knee_cycle, on_tick=unplug)
    assert [virtual.servo(sid).table.get("Torque Enable") for sid in (2, 3)] == [0, 0]


def test_an_overload_shutdown_stops_the_run(open_knee, tmp_path):
    """The joint jams at 48 degrees (a stop in the frame); asked for 90 it stalls there, and after
    the overload time the servo shuts down (e-Manual: torque off, Alert bit)."""
    rig, _virtual = open_knee(rig_name=str(knee_rig_with_stop(tmp_path, 2600)), torque=True)
    record = tmp_path / "run.csv"
    with pytest.raises(RigFault) as caught:
        rig.play(hold_at(90, 10.0), record=record)
    fault = caught.value
    assert fault.reason == "hardware error" and fault.servo_id == 1
    assert "servo 1 (femur_tibia.flexion) reports Overload Error: it has shut down" in str(fault)
    assert "rigbridge servo reboot 1" in str(fault)
    t_stop = float(rows_of(record)[-1][0])
    assert 5.0 < t_stop < 7.0  # about 0.5 s to reach the stop, then the overload time


def test_ctrl_c_stops_the_run_and_keeps_the_recording(open_knee, knee_cycle, tmp_path):
    rig, virtual = open_knee(torque=True)
    record = tmp_path / "run.csv"

    def press_ctrl_c(tick):
        if tick.t_s >= 2.0:
            raise KeyboardInterrupt

    with pytest.raises(RigFault, match="interrupted") as caught:
        rig.play(knee_cycle, record=record, on_tick=press_ctrl_c)
    assert caught.value.reason == "interrupted"
    assert len(rows_of(record)) - 1 == 201
    assert all(s.table.get("Torque Enable") == 1 for s in virtual.servos)  # held


def run_cli(*args: str, **options) -> subprocess.CompletedProcess:
    return subprocess.run([*RIGBRIDGE, *args], capture_output=True, text=True, timeout=120, **options)


def test_the_cli_reports_an_overload_and_exits_3(tmp_path):
    motion = tmp_path / "hold.xml"
    save_motion(hold_at(90, 6.0), motion)
    record = tmp_path / "run.csv"
    result = run_cli("play", "knee", str(motion), "--bus", f"sim:{knee_rig_with_stop(tmp_path, 2600)}",
                     "--calibration", str(data.path("knee_calibration")), "--record", str(record))
    assert result.returncode == 3, result.stderr
    assert "rigbridge: stopped: servo 1 (femur_tibia.flexion) reports Overload Error" in result.stderr
    assert "guard:" in result.stdout and "tracking error" in result.stdout
    rows = rows_of(record)
    assert f"recording: {record} ({len(rows) - 1} rows)" in result.stdout
    assert 5.0 < float(rows[-1][0]) < 7.0


def test_sigterm_stops_the_cli_like_ctrl_c(tmp_path):
    record = tmp_path / "run.csv"
    process = subprocess.Popen([*RIGBRIDGE, "play", "knee", "knee_flexion_cycle", "--record", str(record)],
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 60
    while (not record.exists() or len(record.read_text().splitlines()) < 51) and time.monotonic() < deadline:
        time.sleep(0.05)
    os.kill(process.pid, signal.SIGTERM)
    out, err = process.communicate(timeout=60)
    assert process.returncode == 130, err
    assert "rigbridge: stopped: interrupted" in err
    rows = rows_of(record)
    assert 50 <= len(rows) - 1 < 401
    assert all(len(r) == len(rows[0]) for r in rows)  # no half-written row
    assert f"recording: {record} ({len(rows) - 1} rows)" in out


def test_an_unreachable_rig_is_refused_before_anything_moves(tmp_path):
    rig = tmp_path / "silent.toml"
    label = 'label = "femur_tibia.rotation"'
    rig.write_text(bundled_path("knee").read_text().replace(label, label + "\nfaults = {vanished = true}"))
    result = run_cli("play", "knee", "knee_flexion_cycle", "--bus", f"sim:{rig}",
                     "--calibration", str(data.path("knee_calibration")))
    assert result.returncode == 2
    assert "servo 2 did not answer PING" in result.stderr
    assert "playing" not in result.stdout


def test_the_cli_reports_a_servo_that_stops_answering_and_exits_3(tmp_path):
    """The virtual knee served over TCP from this test, the CLI in its own process; halfway
    through the run the test unplugs servo 2."""
    from rigbridge.sim import TcpServer, load_rig

    virtual = load_rig("knee").build()
    record = tmp_path / "run.csv"
    with TcpServer(virtual) as server:
        process = subprocess.Popen([*RIGBRIDGE, "play", "knee", "knee_flexion_cycle", "--bus", server.url,
                                    "--calibration", str(data.path("knee_calibration")), "--record", str(record)],
                                   stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        deadline = time.monotonic() + 60
        while (not record.exists() or len(record.read_text().splitlines()) < 101) and time.monotonic() < deadline:
            time.sleep(0.02)
        virtual.faults_of(2).vanished = True
        out, err = process.communicate(timeout=60)
    assert process.returncode == 3, err
    assert "rigbridge: stopped: servo 2 (femur_tibia.rotation) stopped answering" in err
    rows = rows_of(record)
    assert 100 <= len(rows) - 1 < 401
    assert f"recording: {record} ({len(rows) - 1} rows)" in out
    assert virtual.servo(1).table.get("Bus Watchdog") == 0  # the others hold, and keep holding


def test_an_error_that_does_not_shut_the_servo_down_still_stops_the_run_and_says_so(open_knee, knee_cycle):
    """A brown-out sets Input Voltage Error (and the Alert bit); the XL430's default Shutdown mask
    does not turn torque off for it. The rig stops all the same, and says torque is still on."""
    rig, virtual = open_knee(torque=True)

    def sag(tick):
        if tick.t_s >= 1.0:
            virtual.servo(1).set_input_voltage(5.0)

    with pytest.raises(RigFault) as caught:
        rig.play(knee_cycle, on_tick=sag)
    assert "servo 1 (femur_tibia.flexion) reports Input Voltage Error: its torque is still on, but the run " \
           "stops to be safe" in str(caught.value)
    assert virtual.servo(1).table.get("Torque Enable") == 1


def test_a_posture_the_joint_cannot_reach_is_reported_and_the_servo_stops_pushing(open_knee, tmp_path, manual_clock):
    rig, virtual = open_knee(rig_name=str(knee_rig_with_stop(tmp_path, 2600)), torque=True)
    with pytest.raises(RigFault, match=r"femur_tibia\.flexion stopped at 48\.5 deg, short of 90\.0: something "
                                       r"blocks the joint") as caught:
        rig.command({"femur_tibia.flexion": 90})
    assert caught.value.reason == "blocked"
    assert abs(virtual.servo(1).table.get("Goal Position") - 2600) <= 2  # no longer driving into the stop
    manual_clock.advance(10.0)  # longer than the overload time
    assert virtual.servo(1).table.get("Hardware Error Status") == 0


@pytest.mark.parametrize(("start", "target"), [(0.088, 0.0), (1.9, 0.0), (0.0, 0.3), (0.0, 30.0)])
def test_a_fast_rate_reaches_a_posture_its_last_steps_approach_below_a_tick(open_knee, start, target):
    """At 2565 Hz (50 % of the knee's wire limit at 4 Mbps) the guard's last steps towards a
    posture are a fraction of a servo tick, so a goal in ticks stands for several control ticks
    and then moves once more: the servo following it is not a blocked joint."""
    rig, _ = open_knee(rate_hz=2565, torque=True)
    rig.command({"femur_tibia.flexion": start})
    reached = rig.command({"femur_tibia.flexion": target})
    assert abs(reached["femur_tibia.flexion"] - target) < 0.1


def test_a_blocked_joint_is_still_reported_at_a_fast_rate(open_knee, tmp_path):
    rig, _ = open_knee(rig_name=str(knee_rig_with_stop(tmp_path, 2600)), rate_hz=2565, torque=True)
    with pytest.raises(RigFault, match=r"femur_tibia\.flexion stopped at 48\.5 deg, short of 90\.0") as caught:
        rig.command({"femur_tibia.flexion": 90})
    assert caught.value.reason == "blocked"


def test_pose_reports_a_blocked_joint_and_exits_3(tmp_path):
    result = run_cli("pose", "knee", "femur_tibia.flexion=90", "--bus", f"sim:{knee_rig_with_stop(tmp_path, 2600)}",
                     "--calibration", str(data.path("knee_calibration")))
    assert result.returncode == 3
    assert "rigbridge: stopped: femur_tibia.flexion stopped at 48.5 deg, short of 90.0" in result.stderr
