"""Set-up helpers: the settings a rig makes once when it opens, by what they mean.

Each helper takes the value in the unit the name says, writes the model's own item (Min/Max
Position Limit on the X series, CW/CCW Angle Limit on the AX-12A and XL-320) and returns notes
for the user. EEPROM items are written only when they change (EEPROM wears), and on Protocol
2.0 servos, which refuse EEPROM writes while torque is on, torque is turned off for the write
and back on after it: the joint goes limp for a moment, so that is logged (logger
``rigbridge.servo``, WARNING) and returned as a note. Torque is never turned back on for a
servo that reports a hardware error meanwhile.
"""

from __future__ import annotations

import logging
from collections.abc import Mapping
from typing import TYPE_CHECKING

from rigbridge.errors import BusError, ServoRangeError
from rigbridge.firmware_profiles import ControlItem, Profile

if TYPE_CHECKING:  # not imported for the constants: rigbridge.rig uses them without the SDK
    from rigbridge.servo.registers import Registers
    from rigbridge.servo.transactor import Transactor

LOG = logging.getLogger("rigbridge.servo")
ANGLE_LIMITS = "angle_limits"  # Profile.mode_select of AX-style servos: wheel mode when both limits are 0
DRIVE_REVERSE, DRIVE_TIME_BASED = 0x01, 0x04  # e-Manual, Drive Mode(10): bit 0 and bit 2
WATCHDOG_TRIPPED = -1  # e-Manual, Bus Watchdog(98): the value after the watchdog stopped the motor


def position_limit_names(profile: Profile) -> tuple[str, str]:
    """The items that bound the position: Min/Max Position Limit (X, MX 2.0) or CW/CCW Angle
    Limit (AX-12A, XL-320)."""
    return ("Min Position Limit", "Max Position Limit") if profile.has("Min Position Limit") \
        else ("CW Angle Limit", "CCW Angle Limit")


class SetupHelpers:
    """The set-up helpers of a DynamixelBus: they read and write through ``registers`` and
    leave torque off for a servo that ``link`` knows to report a hardware error."""

    def __init__(self, link: Transactor, registers: Registers):
        self.link = link
        self.registers = registers

    # ---- the helpers -----------------------------------------------------------------------

    def set_return_delay(self, servo_id: int, us: float) -> list[str]:
        """Return Delay Time: how long the servo waits before it answers (2 us steps, 0 ~ 508 us).
        The factory 500 us costs half a millisecond per servo per read; 0 is usual on a rig."""
        item = self._item_of(servo_id, "Return Delay Time")
        return self._set(servo_id, {item.name: round(us / item.scale)}, {item.name: f"{us:g} us"})

    def set_status_return_level(self, servo_id: int, level: int) -> list[str]:
        """Status Return Level: 2 answers everything, 1 only reads (and pings), 0 only pings.
        The bus remembers it: writes to a servo below 2 are sent without waiting for an answer."""
        if level not in (0, 1, 2):
            raise BusError(f"servo {servo_id}: Status Return Level is 0, 1 or 2, not {level}", servo_id)
        return self._set(servo_id, {"Status Return Level": level})

    def set_operating_mode(self, servo_id: int, mode: str) -> list[str]:
        """Operating Mode by name: a kind of the profile ("position", "extended_position",
        "velocity", ...) or the e-Manual's name ("Extended Position Control Mode", "Wheel Mode").
        AX-12A: wheel mode is both angle limits at 0; joint mode then opens them to 0 ~ 1023."""
        profile = self.registers.profile(servo_id)
        kind = profile.mode_names.get(mode, mode)
        if kind not in profile.modes:
            names = ", ".join(f"{k!r}" for k in profile.modes)
            raise BusError(f"servo {servo_id} ({profile.name}) has no {mode!r} mode; it has {names}", servo_id)
        if profile.mode_select == ANGLE_LIMITS:
            if kind == "velocity":
                return self._set(servo_id, {"CW Angle Limit": 0, "CCW Angle Limit": 0})
            read = self.registers.read
            if read("CW Angle Limit", servo_id) == 0 and read("CCW Angle Limit", servo_id) == 0:
                return self._set(servo_id, {"CW Angle Limit": profile.position.min_tick,
                                            "CCW Angle Limit": profile.position.max_tick})
            return []
        code = next(c for c, k in profile.operating_modes.items() if k == kind)
        return self._set(servo_id, {profile.mode_select: code}, {profile.mode_select: f"{code} ({kind})"})

    def set_drive_mode(self, servo_id: int, time_based: bool, reverse: bool) -> list[str]:
        """Drive Mode: a time-based profile (Profile Velocity/Acceleration in ms instead of
        speeds) and/or the reverse direction (Present and Goal Position count the other way).
        Other bits are kept."""
        value = int(self.registers.read(self._item_of(servo_id, "Drive Mode").name, servo_id))
        value = (value & ~(DRIVE_REVERSE | DRIVE_TIME_BASED)) | (DRIVE_REVERSE if reverse else 0) \
            | (DRIVE_TIME_BASED if time_based else 0)
        return self._set(servo_id, {"Drive Mode": value})

    def set_profile(self, servo_id: int, velocity: int, acceleration: int) -> list[str]:
        """Profile Velocity and Profile Acceleration, raw: 0.229 rev/min and 214.577 rev/min²
        steps with a velocity-based profile, milliseconds with a time-based one (Drive Mode).
        0 means no limit. RAM: gone after a reboot."""
        self._item_of(servo_id, "Profile Velocity")
        return self._set(servo_id, {"Profile Acceleration": acceleration, "Profile Velocity": velocity})

    def set_position_limits(self, servo_id: int, low: int, high: int) -> list[str]:
        """The position range in ticks (Min/Max Position Limit; CW/CCW Angle Limit on AX-12A and
        XL-320). On the X series it holds in Position Control Mode only."""
        profile = self.registers.profile(servo_id)
        if low > high:
            raise BusError(f"servo {servo_id}: position limits {low} > {high}: give (low, high)", servo_id)
        if profile.mode_select == ANGLE_LIMITS and low == high == 0:
            raise BusError(f"servo {servo_id}: angle limits 0, 0 put an {profile.name} in wheel mode; "
                           "use set_operating_mode(id, 'velocity') for that", servo_id)
        return self._set(servo_id, dict(zip(position_limit_names(profile), (low, high))))

    def set_watchdog(self, servo_id: int, ms: float) -> list[str]:
        """Bus Watchdog: stop the motor when no packet comes for this long (20 ms steps,
        20 ~ 2540 ms; 0 turns it off). A tripped watchdog (-1) is cleared first, with a note."""
        item = self._item_of(servo_id, "Bus Watchdog")
        value = 0 if ms <= 0 else max(1, round(ms / item.scale))
        notes = []
        if self.registers.read(item.name, servo_id) == WATCHDOG_TRIPPED:
            self.registers.write(item.name, servo_id, 0)
            notes.append(f"servo {servo_id}: the Bus Watchdog had stopped the motor (-1); cleared")
            LOG.info(notes[-1])
        return notes + self._set(servo_id, {item.name: value}, {item.name: f"{ms:g} ms"})

    # ---- how they write --------------------------------------------------------------------

    def _torque(self, servo_id: int, on: bool) -> None:
        self.registers.write("Torque Enable", servo_id, int(on))

    def _item_of(self, servo_id: int, name: str) -> ControlItem:
        profile = self.registers.profile(servo_id)
        if not profile.has(name):
            raise BusError(f"servo {servo_id} ({profile.name}) has no {name}", servo_id)
        return profile.item(name)

    def _set(self, servo_id: int, values: Mapping[str, int], shown: Mapping[str, str] | None = None) -> list[str]:
        """Write items (EEPROM ones only if they change, with the torque dance); return notes."""
        profile = self.registers.profile(servo_id)
        items = {name: self._item_of(servo_id, name) for name in values}
        for name, item in items.items():
            _check_range(servo_id, item, values[name], (shown or {}).get(name))
        eeprom = {n: v for n, v in values.items() if items[n].eeprom and self.registers.read(n, servo_id) != v}
        notes = self._write_eeprom(servo_id, eeprom, profile) if eeprom else []
        for name, value in values.items():
            if not items[name].eeprom:
                self.registers.write(name, servo_id, value)
        return notes

    def _write_eeprom(self, servo_id: int, values: Mapping[str, int], profile: Profile) -> list[str]:
        if profile.protocol != 2 or not self.registers.read("Torque Enable", servo_id):
            for name, value in values.items():
                self.registers.write(name, servo_id, value)
            return []
        what = f"{', '.join(values)} (EEPROM)"
        self._torque(servo_id, False)
        try:
            for name, value in values.items():
                self.registers.write(name, servo_id, value)
        finally:
            trouble = self.link.alerts.get(servo_id)
            if trouble:
                note = (f"servo {servo_id}: torque turned off to write {what} and left off: it reports "
                        f"{', '.join(trouble)}")
            else:
                self._torque(servo_id, True)
                note = f"servo {servo_id}: torque turned off to write {what}, then back on"
            LOG.warning(note)
        return [note]


def _check_range(servo_id: int, item: ControlItem, value: int, shown: str | None) -> None:
    """Refuse, before sending, a value outside the item's fixed range (the servo would too)."""
    low, high = item.minimum, item.maximum
    if (low is not None and value < low) or (high is not None and value > high):
        unit = f" {item.physical_unit}" if item.physical_unit and item.scale != 1 else ""
        span = f"{(low or 0) * item.scale:g} ~ {(high or 0) * item.scale:g}{unit}" if unit else f"{low} ~ {high}"
        raise ServoRangeError(f"servo {servo_id}: {item.name} {shown or value} is outside {span} (not sent)",
                              servo_id, f"WRITE {item.name}", 4, "Data Range Error")
