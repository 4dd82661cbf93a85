"""Connecting a calibration to live servos: check each one, then set it up for a rig.

Checks (each failure one error naming the servo): it answers, it is the model the calibration
names, it is in position mode, and its own position limits leave the calibrated range open.
Set-up: Return Delay Time 0, the time-based profile (every servo reaches its goal in the same
time, so joints move along straight segments), and the Bus Watchdog off (a watchdog tripped by an
earlier program cleared): the rig arms it only while it commands, as a dead-man stop.
"""

from __future__ import annotations

from rigbridge.calibration import Calibration
from rigbridge.errors import CalibrationError
from rigbridge.servo.bus import ServoBus
from rigbridge.servo.setup import ANGLE_LIMITS, DRIVE_REVERSE, position_limit_names


def check_servos(calibration: Calibration, bus: ServoBus,
                 source: str = "the calibration") -> dict[int, tuple[int, int]]:
    """Every calibrated servo as the calibration expects it; returns each one's own limits."""
    limits: dict[int, tuple[int, int]] = {}
    for servo in calibration.servos:
        sid = servo.servo_id
        info = bus.ping(sid)  # a ServoTimeout names the servo that does not answer
        if info.model != servo.model:
            raise CalibrationError(
                f"servo {sid} ({servo.dof}) answers as a {info.model}; {source} expects a {servo.model}: "
                "is the right rig connected, or has a servo been swapped?", sid, servo.dof)
        profile = bus.profile(sid)
        names = (profile.mode_select,) if profile.mode_select != ANGLE_LIMITS else ("CW Angle Limit", "CCW Angle Limit")
        mode = profile.mode_of({n: int(bus.read(n, sid)) for n in names})
        if mode != "position":
            raise CalibrationError(
                f"servo {sid} ({servo.dof}) is in {mode} mode, not position mode: run rigbridge calibrate, or "
                f"set it with rigbridge servo write {sid} \"{profile.mode_select}\" ...", sid, servo.dof)
        if profile.has("Drive Mode") and int(bus.read("Drive Mode", sid)) & DRIVE_REVERSE:
            raise CalibrationError(
                f"servo {sid} ({servo.dof}) counts in reverse (Drive Mode bit 0); rigbridge calibrates and drives "
                "servos counting forward (the calibration's direction says which way the joint turns): run "
                "rigbridge calibrate again, or clear the bit", sid, servo.dof)
        low_name, high_name = position_limit_names(profile)
        own = (int(bus.read(low_name, sid)), int(bus.read(high_name, sid)))
        low, high = servo.range_ticks
        if low < own[0] or high > own[1]:
            raise CalibrationError(
                f"servo {sid} ({servo.dof}) limits itself to ticks {own[0]}..{own[1]}, inside the calibrated "
                f"{low:g}..{high:g}: part of the Dof's range could not be reached. Run rigbridge calibrate, or "
                f"write {low_name}/{high_name}", sid, servo.dof)
        limits[sid] = own
    return limits


def configure(calibration: Calibration, bus: ServoBus, *, period_ms: int) -> list[str]:
    """Set every servo up for a rig; returns the notes of what had to be done (torque dances)."""
    notes: list[str] = []
    for sid in calibration.ids:
        profile = bus.profile(sid)
        notes += bus.set_return_delay(sid, 0)
        if profile.has("Drive Mode"):
            notes += bus.set_drive_mode(sid, time_based=True, reverse=False)
            notes += bus.set_profile(sid, velocity=period_ms, acceleration=0)
        if profile.has("Bus Watchdog"):
            notes += bus.set_watchdog(sid, 0)  # idle until the rig commands
    return notes


def arm_watchdogs(calibration: Calibration, bus: ServoBus, watchdog_ms: float) -> list[str]:
    """Before a motion: a tripped watchdog is cleared, then armed again; returns the notes."""
    notes: list[str] = []
    for sid in calibration.ids:
        if bus.profile(sid).has("Bus Watchdog"):
            notes += bus.set_watchdog(sid, watchdog_ms)
    return notes


def disarm_watchdogs(calibration: Calibration, bus: ServoBus) -> list[str]:
    """Idle servos must not trip their watchdog: they hold, and the next command is accepted."""
    return arm_watchdogs(calibration, bus, 0)


# Protocol 2.0 packet sizes (e-Manual, Protocol 2.0): header FF FF FD 00, ID, Length (2),
# Instruction, then parameters and a CRC (2). A Sync Write of 4-byte goals carries address,
# size and (id, 4 bytes) per servo; a Sync Read carries address, size and one id per servo;
# each servo answers a 4-byte read with a status packet of 15 bytes.
SYNC_WRITE_BYTES, SYNC_WRITE_PER_SERVO = 14, 5
SYNC_READ_BYTES, SYNC_READ_PER_SERVO = 14, 1
STATUS_BYTES = 15
BITS_PER_BYTE = 10  # start, 8 data bits, stop


def cycle_wire_s(servo_count: int, baud: int) -> float:
    """The least time one control tick (Sync Write of goals + Sync Read of positions) spends on
    the wire, with Return Delay Time 0."""
    count = SYNC_WRITE_BYTES + SYNC_WRITE_PER_SERVO * servo_count + SYNC_READ_BYTES \
        + (SYNC_READ_PER_SERVO + STATUS_BYTES) * servo_count
    return count * BITS_PER_BYTE / baud


def wire_note(servo_count: int, baud: int | None, rate_hz: float) -> str | None:
    """A warning when the bus cannot carry a tick in its period (overruns are then certain)."""
    if not baud:
        return None
    wire_s, period_s = cycle_wire_s(servo_count, baud), 1.0 / rate_hz
    if wire_s < 0.8 * period_s:
        return None
    return (f"at {baud} baud a tick of {servo_count} servos takes at least {wire_s * 1000:.1f} ms on the wire, "
            f"{'more than' if wire_s > period_s else 'most of'} the {period_s * 1000:.1f} ms period at {rate_hz:g} Hz: "
            "expect overruns; raise the servos' baud rate or lower --rate")
