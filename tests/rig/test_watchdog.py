"""The Bus Watchdog never freezes a rig silently: armed while commanding, checked after a pause,
cleared and resumed from where the joints stopped, or a RigFault that names the servo and the
pause. Everything goes through dynamixel-sdk to the virtual knee, whose servos implement the
watchdog from the e-Manual (it reads -1 once tripped, and Goal Position writes are refused)."""

from __future__ import annotations

import logging
import time

import pytest

from rigbridge import data, load_body
from rigbridge.errors import RigFault
from rigbridge.formats.calibration_xml import load_calibration
from rigbridge.rig import Rig
from rigbridge.servo.bus import open_bus
from rigbridge.servo.setup import WATCHDOG_TRIPPED

FLEXION = "femur_tibia.flexion"
FLEXION_SERVO = 1  # knee_calibration: the flexion servo's id


def stream(rig: Rig, values: dict[str, float], seconds: float) -> None:
    """Tick towards a posture at the rig's rate for ``seconds`` on its clock, as a window or a
    network client streams one."""
    requests, by_param = rig.body.posture().update(values=values).requests()
    period = 1.0 / rig.rate_hz
    start = rig.clock.now_s()
    while rig.clock.now_s() - start < seconds:
        rig.tick(requests, by_param, rig.clock.now_s() - start)
        rig.clock.sleep(period)


def test_an_idle_rig_does_not_trip_its_watchdog_and_a_stream_after_a_pause_follows(open_knee):
    """The issue's reproduction: command 30, pause 0.6 s, stream towards 40 for 1.5 s."""
    rig, _ = open_knee(torque=True)
    rig.command({FLEXION: 30})
    rig.clock.sleep(0.6)
    assert rig.bus.read("Bus Watchdog", FLEXION_SERVO) == 0  # idle: disarmed, so nothing to trip
    stream(rig, {FLEXION: 40}, 1.5)
    assert rig.read()[FLEXION] == pytest.approx(40, abs=1.0)
    assert rig.watchdog_trips == 0
    assert rig.bus.read("Bus Watchdog", FLEXION_SERVO) > 0  # armed while streaming


def test_a_pause_in_a_stream_that_trips_the_watchdog_is_cleared_said_and_resumed(open_knee, caplog):
    rig, _ = open_knee(torque=True)
    stream(rig, {FLEXION: 20}, 0.5)
    rig.clock.sleep(0.6)  # the streaming client stalls, longer than the 100 ms watchdog
    assert rig.bus.read("Bus Watchdog", FLEXION_SERVO) == WATCHDOG_TRIPPED
    with caplog.at_level(logging.WARNING, logger="rigbridge.rig"):
        stream(rig, {FLEXION: 40}, 1.5)
    assert rig.read()[FLEXION] == pytest.approx(40, abs=1.0)
    assert rig.watchdog_trips == 1
    warning = " ".join(r.getMessage() for r in caplog.records)
    assert f"Bus Watchdog of servo {FLEXION_SERVO} ({FLEXION})" in warning
    assert "610 ms passed between two ticks, more than its 100 ms" in warning  # the stall and a tick
    assert "cleared and armed again" in warning
    assert any("cleared and armed again" in note for note in rig.notes)


def test_resuming_starts_from_where_the_joint_stopped_not_from_the_last_goal(open_knee):
    """The watchdog stopped the joint part way: the guard's velocity limit applies from there."""
    rig, _ = open_knee(torque=True)
    rig.command({FLEXION: 0})
    stream(rig, {FLEXION: 90}, 0.2)  # moving fast towards 90
    rig.clock.sleep(0.6)
    stopped_at = rig.read()[FLEXION]
    requests, by_param = rig.body.posture().update(values={FLEXION: 90}).requests()
    tick = rig.tick(requests, by_param, 0.0)
    v_max = rig.body.dof(FLEXION).max_velocity_per_s
    assert abs(tick.sent[rig.body.dof_index(FLEXION)] - stopped_at) <= v_max / rig.rate_hz + 0.2


def test_with_the_fault_policy_a_tripped_watchdog_stops_the_rig_naming_servo_and_pause(open_knee):
    rig, _ = open_knee(torque=True, watchdog_policy="fault")
    stream(rig, {FLEXION: 20}, 0.3)
    rig.clock.sleep(0.6)
    with pytest.raises(RigFault) as stopped:
        stream(rig, {FLEXION: 40}, 0.1)
    assert stopped.value.reason == "watchdog"
    assert stopped.value.servo_id == FLEXION_SERVO
    assert "Bus Watchdog of servo 1 (femur_tibia.flexion)" in str(stopped.value)
    assert "610 ms passed between two ticks" in str(stopped.value)


def test_a_play_that_stalls_resumes_and_counts_the_trip(open_knee, knee_cycle):
    rig, _ = open_knee(torque=True)
    stalls = iter([0.6])

    def stall_once(tick):
        if tick.t_s > 0.5:
            pause = next(stalls, None)
            if pause:
                rig.clock.sleep(pause)  # e.g. a garbage collection on a slow laptop

    stats = rig.play(knee_cycle, on_tick=stall_once)
    assert stats.watchdog_trips == 1
    assert stats.missed > 0  # the stall's ticks were skipped, not rushed through
    assert stats.stopped_by is None


def test_a_rig_opened_without_torque_says_so_instead_of_blaming_a_blockage(open_knee):
    rig, _ = open_knee()  # torque off
    with pytest.raises(RigFault) as stopped:
        rig.command({FLEXION: 8})
    message = str(stopped.value)
    assert stopped.value.reason == "torque off"
    assert f"torque is off on servo {FLEXION_SERVO}" in message
    assert "Rig.open(..., torque=True)" in message and f"rigbridge servo torque {FLEXION_SERVO} on" in message
    assert "blocks" not in message


def test_the_issue_reproduction_on_the_real_clock_through_a_sim_bus():
    """As a user would: sim:knee, the real clock, torque on, command, pause 0.6 s, stream 1.5 s."""
    knee = load_body(data.path("knee"))
    calibration = load_calibration(data.path("knee_calibration"), knee)
    with open_bus("sim:knee") as bus:
        rig = Rig.open(knee, calibration, bus, torque=True)
        rig.command({FLEXION: 30})
        time.sleep(0.6)
        requests, by_param = knee.posture().update(values={FLEXION: 40}).requests()
        start = time.monotonic()
        while time.monotonic() - start < 1.5:
            rig.tick(requests, by_param, time.monotonic() - start)
            time.sleep(0.01)
        measured = rig.read()[FLEXION]
        rig.close()
    assert measured == pytest.approx(40, abs=1.0)
