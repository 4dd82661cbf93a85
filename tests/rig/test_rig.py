"""Rig.open's checks and set-up, command and read, and the play loop with its recording."""

from __future__ import annotations

import csv
import dataclasses
import math

import numpy as np
import pytest

from rigbridge.errors import CalibrationError, ServoTimeout
from rigbridge.rig import Rig
from rigbridge.rig.recorder import columns


def test_open_sets_the_servos_up_for_a_rig_and_leaves_torque_off(open_knee):
    rig, virtual = open_knee(rate_hz=200)
    for servo in virtual.servos:
        table = servo.table
        assert table.get("Return Delay Time") == 0
        assert table.get("Drive Mode") & 0x04  # time-based profile: all servos arrive together
        assert table.get("Profile Velocity") == 5  # ms: one control tick at 200 Hz
        assert table.get("Profile Acceleration") == 0
        assert table.get("Bus Watchdog") == 0  # idle: off, so an idle rig never trips it
        assert table.get("Torque Enable") == 0  # only when asked
    rig.start_commanding()
    assert all(s.table.get("Bus Watchdog") == 5 for s in virtual.servos)  # 100 ms in 20 ms steps: the dead-man stop


def test_torque_goes_on_when_asked(open_knee):
    _rig, virtual = open_knee(torque=True)
    assert all(s.table.get("Torque Enable") == 1 for s in virtual.servos)


def test_open_refuses_a_servo_of_another_model(open_knee, knee_calibration):
    servos = list(knee_calibration.servos)
    servos[1] = dataclasses.replace(servos[1], model="XM430-W350")
    wrong = dataclasses.replace(knee_calibration, servos=tuple(servos))
    with pytest.raises(CalibrationError, match=r"servo 2 \(femur_tibia\.rotation\) answers as a XL430-W250-T; the "
                                               r"calibration expects a XM430-W350"):
        open_knee(calibration=wrong)


def test_open_names_the_servo_that_does_not_answer(knee, knee_calibration, virtual_rig_bus, stepped_clock):
    bus = virtual_rig_bus("knee")
    bus.virtual.faults_of(3).vanished = True
    with pytest.raises(ServoTimeout, match="servo 3 did not answer PING"):
        Rig.open(knee, knee_calibration, bus, clock=stepped_clock)


def test_open_refuses_a_servo_not_in_position_mode(knee, knee_calibration, virtual_rig_bus, stepped_clock):
    bus = virtual_rig_bus("knee")
    bus.write("Operating Mode", 2, 1)  # velocity
    with pytest.raises(CalibrationError, match="servo 2 .* is in velocity mode, not position mode"):
        Rig.open(knee, knee_calibration, bus, clock=stepped_clock)


def test_open_refuses_servo_limits_inside_the_calibrated_range(knee, knee_calibration, virtual_rig_bus, stepped_clock):
    bus = virtual_rig_bus("knee")
    bus.write("Max Position Limit", 1, 3000)
    with pytest.raises(CalibrationError, match=r"servo 1 .* limits itself to ticks 0\.\.3000, inside the calibrated "
                                               r"2048\.\.3413"):
        Rig.open(knee, knee_calibration, bus, clock=stepped_clock)


def test_command_moves_to_a_posture_and_reads_it_back(open_knee):
    rig, virtual = open_knee(torque=True)
    measured = rig.command({"femur_tibia.flexion": 60})
    assert measured["femur_tibia.flexion"] == pytest.approx(60, abs=0.1)
    assert virtual.servo(1).table.get("Present Position") == pytest.approx(2048 + 60 * 4096 / 360, abs=1)
    assert measured["femur_patella.flexion"] == pytest.approx(rig.read()["femur_patella.flexion"])
    # the menisci have no servo: their measured value follows the measured flexion
    assert measured["femur_menisci.translation"] == pytest.approx(
        rig.body.posture().set_value("femur_tibia.flexion", 60).value("femur_menisci.translation"), abs=0.05)


def test_command_beyond_the_limit_stops_at_it(open_knee):
    rig, _ = open_knee(torque=True)
    measured = rig.command({"femur_tibia.flexion": 170})
    assert 119.9 <= measured["femur_tibia.flexion"] <= 120


def test_play_records_every_tick_and_flushes_as_it_goes(open_knee, knee_cycle, tmp_path):
    rig, _ = open_knee(torque=True, rate_hz=50)
    record = tmp_path / "run.csv"
    lines_seen = []
    stats = rig.play(knee_cycle, record=record,
                     on_tick=lambda tick: lines_seen.append(len(record.read_text().splitlines())))
    assert stats.ticks == 201 and stats.overruns == 0 and stats.missed == 0
    assert lines_seen[:3] == [2, 3, 4]  # the header and each row, on disk as soon as it was taken
    with record.open(newline="") as f:
        rows = list(csv.reader(f))
    assert rows[0] == columns(rig.body.dof_names)
    assert rows[0][:4] == ["t_s", "femur_tibia.flexion.asked", "femur_tibia.flexion.sent",
                           "femur_tibia.flexion.measured"]
    assert len(rows) == 202
    flexion_sent = [float(r[2]) for r in rows[1:]]
    assert max(flexion_sent) == pytest.approx(120, abs=0.1)
    assert float(rows[-1][0]) == pytest.approx(4.0)


def test_the_servos_track_within_the_stated_tolerance(open_knee, knee_cycle):
    """docs/guard.md: measured within one tick of motion at the velocity limit plus two ticks."""
    rig, _ = open_knee(torque=True, rate_hz=100)
    stats = rig.play(knee_cycle)
    rms, worst = stats.tracking()["femur_tibia.flexion"]
    assert worst <= 180 / 100 + 2 * 360 / 4096
    assert rms < 1.0


def test_a_late_tick_is_an_overrun_and_the_motion_keeps_its_time(open_knee, knee_cycle, manual_clock):
    rig, _ = open_knee(torque=True, rate_hz=50)
    times = []

    def slow(tick):
        times.append(tick.t_s)
        if len(times) == 10:
            manual_clock.advance(0.1)  # this tick took five periods

    stats = rig.play(knee_cycle, on_tick=slow)
    assert stats.overruns >= 1 and stats.missed == 4
    assert times[10] == pytest.approx(times[9] + 5 * 0.02)  # the motion went on in time, ticks skipped
    assert stats.ticks == 201 - 4


def test_speed_plays_slower(open_knee, knee_cycle):
    rig, _ = open_knee(torque=True, rate_hz=50)
    assert rig.play(knee_cycle, speed=0.5).ticks == 401  # 8 s at 50 Hz


def test_after_a_run_the_servos_hold_and_accept_the_next_command(open_knee, knee_cycle, manual_clock):
    rig, virtual = open_knee(torque=True)
    rig.play(knee_cycle)
    manual_clock.advance(5.0)  # a long pause: an armed watchdog would have tripped
    assert all(s.table.get("Bus Watchdog") == 0 for s in virtual.servos)
    assert all(s.table.get("Torque Enable") == 1 for s in virtual.servos)
    assert rig.command({"femur_tibia.flexion": 30})["femur_tibia.flexion"] == pytest.approx(30, abs=0.1)


def test_a_rig_on_the_arm_keeps_the_figure_8_envelope(arm, arm_calibration, virtual_rig_bus, stepped_clock):
    bus = virtual_rig_bus("arm")
    rig = Rig.open(arm, arm_calibration, bus, torque=True, clock=stepped_clock)
    rig.command({"wrist.flexion": -70, "wrist.abduction": -35})
    measured = rig.command({"wrist.flexion": 80, "wrist.abduction": -35})
    assert measured["wrist.flexion"] == pytest.approx(80, abs=0.1)
    sent = rig.guard.last
    r = arm.resolve(sent[None, :])
    assert np.all(sent >= r.lower[0] - 1e-9) and np.all(sent <= r.upper[0] + 1e-9)
    assert rig.guard.counts[("wrist.abduction", "path envelope")] > 0


def test_a_stepped_clock_is_refused_on_real_servos(knee, knee_calibration, virtual_rig_bus, stepped_clock):
    bus = virtual_rig_bus("knee")
    bus.virtual = None  # as a bus on a real port is
    with pytest.raises(ValueError, match="a stepped clock drives virtual servos only"):
        Rig.open(knee, knee_calibration, bus, clock=stepped_clock)


def test_open_warns_when_the_bus_cannot_carry_a_tick(open_knee, tmp_path):
    rig, _ = open_knee(rate_hz=100)
    assert not any("on the wire" in note for note in rig.notes + rig.advice)  # virtual, and no wire timing: no wire
    from rigbridge.sim.rig import bundled_path

    timed = tmp_path / "timed_knee.toml"
    timed.write_text(bundled_path("knee").read_text().replace("baud = 57600", "baud = 57600\nwire_timing = true"))
    rig, _ = open_knee(rig_name=str(timed), rate_hz=100)  # 57600 baud: about 16 ms a tick on the wire
    assert any("at 57600 baud a tick of 3 servos takes at least 15.8 ms on the wire, more than the 10.0 ms period"
               in note for note in rig.advice)
    rig, _ = open_knee(rig_name=str(timed), rate_hz=20)
    assert not any("on the wire" in note for note in rig.advice)


def test_the_wire_time_of_a_tick_counts_every_byte():
    from rigbridge.rig.connect import cycle_wire_s

    # 3 servos: Sync Write 14 + 15, Sync Read 14 + 3, three status packets of 15: 91 bytes.
    assert cycle_wire_s(3, 1_000_000) == pytest.approx(91 * 10 / 1e6)


def test_the_system_clock_wakes_on_time():
    from rigbridge.rig.clock import SystemClock

    clock = SystemClock()
    for wait in (0.0005, 0.003):
        start = clock.now_s()
        clock.sleep(wait)
        assert clock.now_s() - start >= wait  # never early: a tick never starts before its deadline


@pytest.mark.parametrize("rate_hz", [0.0, -10.0, math.inf, math.nan])
def test_a_control_rate_must_be_positive_and_finite(rate_hz):
    """An infinite rate has no period: the schedule would divide by it."""
    from rigbridge.rig.clock import SystemClock
    from rigbridge.rig.ticker import Ticker

    with pytest.raises(ValueError, match="rate_hz must be a positive finite number"):
        Ticker(SystemClock(), rate_hz)
