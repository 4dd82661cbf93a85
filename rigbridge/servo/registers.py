"""Registers by name, and the pings that tell which names a servo has.

A servo's firmware profile (its control table) is learnt from a ping the first time it is
needed; reads and writes then address items by the profile's names, values come back decoded
(two's complement, Protocol 1.0 sign-magnitude) and, on request, in physical units. A servo
set to a Status Return Level below 2 is remembered, so that nothing waits for answers it will
not give.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable

from dynamixel_sdk import COMM_SUCCESS

from rigbridge.errors import BusError, ServoRangeError, ServoTimeout
from rigbridge.firmware_profiles import ControlItem, Profile, UnknownItemError, UnknownModelError, load_profile
from rigbridge.servo.bus import ServoInfo
from rigbridge.servo.transactor import Transactor

ID_SETTLE_S = 0.02  # after an ID write: time for the status packet (from either ID) to arrive


def raw_value(item: ControlItem, value: float, servo_id: int, physical: bool = False) -> int:
    """The register's whole number for ``value`` (in the item's unit if ``physical``): a raw
    value with a fraction, NaN or an infinity is refused, never truncated (every write, single,
    sync or bulk)."""
    raw = value / item.scale if physical else value
    if not math.isfinite(raw) or (not physical and raw != int(raw)):
        kind = "a finite number" if physical else "a whole number of its raw unit"
        raise ServoRangeError(f"servo {servo_id}: {item.name} = {value} is not {kind} (not sent)", servo_id,
                              f"WRITE {item.name}", 4, "Data Range Error")
    return round(raw) if physical else int(raw)


class Registers:
    """Pings, profiles, and reads and writes of one register of one servo, through ``link``.

    ``on_new_profiles`` are called when the profile at an id changes (another model answers
    there, or a servo took another id): what was worked out from the old profiles is wrong.
    """

    def __init__(self, link: Transactor):
        self.link = link
        self.return_levels: dict[int, int] = {}  # Status Return Level below 2, as set through this bus
        self.on_new_profiles: list[Callable[[], None]] = []

    def _profiles_changed(self) -> None:
        for forget in self.on_new_profiles:
            forget()

    # ---- identity --------------------------------------------------------------------------

    def ping(self, servo_id: int) -> ServoInfo:
        return self.identify(servo_id, self.link.ping(servo_id))

    def ping_once(self, servo_id: int) -> ServoInfo | None:
        """One ping without retries; None if nothing answers (a scan's, or an id's check)."""
        link = self.link
        with link.lock:
            link.check_open()
            with link.sdk("PING", servo_id):
                link.counters["sent"] += 1
                model_number, result, error = link.packets.ping(link.port, servo_id)
            if result != COMM_SUCCESS:
                return None
            link.check_status("PING", servo_id, error)
            return self.identify(servo_id, int(model_number))

    def identify(self, servo_id: int, model_number: int, firmware: int | None = None) -> ServoInfo:
        """What answered a ping at this id; its profile is remembered (and Firmware Version read
        unless ``firmware`` came with the answer, as a broadcast ping's does)."""
        link = self.link
        try:
            profile = load_profile(model_number)
        except UnknownModelError:
            return ServoInfo(servo_id, model_number, f"unknown model {model_number}", firmware or -1, link.protocol,
                             link.baud)
        if link.models.get(servo_id) is not profile:
            link.models[servo_id] = profile
            self._profiles_changed()
        link.note_unknown_alert(servo_id)  # now that the model is known, say which error
        if firmware is None:
            readable = profile.has("Firmware Version") and self.return_levels.get(servo_id) != 0
            firmware = int(self.read("Firmware Version", servo_id)) if readable else -1
        return ServoInfo(servo_id, model_number, profile.name, firmware, link.protocol, link.baud)

    def profile(self, servo_id: int) -> Profile:
        """The servo's firmware profile, from a ping the first time."""
        models = self.link.models
        if servo_id not in models:
            info = self.ping(servo_id)
            if servo_id not in models:
                raise BusError(f"servo {servo_id} is a {info.model}: rigbridge has no firmware profile for it",
                               servo_id)
        return models[servo_id]

    # ---- registers -------------------------------------------------------------------------

    def item(self, name: str, servo_id: int) -> ControlItem:
        try:
            return self.profile(servo_id).item(name)
        except UnknownItemError as e:
            raise BusError(f"servo {servo_id}: {e}", servo_id) from None

    def read(self, name: str, servo_id: int, *, physical: bool = False) -> int | float:
        """One register, decoded; in its physical unit (``item.physical_unit``) if asked."""
        item = self.item(name, servo_id)
        self.check_answers(servo_id, f"READ {name}")
        link = self.link
        data, = link.transact(f"READ {name}", servo_id,
                              lambda: link.packets.readTxRx(link.port, servo_id, item.address, item.size))
        value = item.decode(int.from_bytes(bytes(data), "little"))
        return value * item.scale if physical else value

    def write(self, name: str, servo_id: int, value: float, *, physical: bool = False) -> None:
        """One register. A servo set to a Status Return Level below 2 is not waited for."""
        item = self.item(name, servo_id)
        raw = raw_value(item, value, servo_id, physical)
        data = self.encode(item, raw, servo_id)
        if name == "Status Return Level":
            level = raw
            self.return_levels.pop(servo_id, None)
            silent = level < 2  # it applies the new level before it would answer
        else:
            silent = self.return_levels.get(servo_id, 2) < 2
        what = f"WRITE {name}"
        if item.name == "ID" and raw != servo_id:
            self._change_id(servo_id, raw, item, data)
            return
        link = self.link
        if silent:
            link.transact(what, servo_id, lambda: (link.packets.writeTxOnly(link.port, servo_id, item.address,
                                                                            item.size, data), 0))
        else:
            link.transact(what, servo_id,
                          lambda: (*link.packets.writeTxRx(link.port, servo_id, item.address, item.size, data),))
        if name == "Status Return Level" and level < 2:
            self.return_levels[servo_id] = level

    def _change_id(self, old: int, new: int, item: ControlItem, data: list[int]) -> None:
        """A new ID: the servo may answer from either ID (the e-Manual does not say which), so
        the write is sent without waiting for a reply, and a ping at the new ID confirms it."""
        link = self.link
        what = f"WRITE ID {new}"
        if self.ping_once(new) is not None:  # asked now, not remembered: servos come and go
            raise BusError(f"servo {old}: id {new} is taken on {link.spec}; two servos with one id both answer "
                           "and neither can be read", old, what)
        with link.lock:
            link.check_open()
            with link.sdk(what, old):
                link.packets.writeTxOnly(link.port, old, item.address, item.size, data)
                time.sleep(ID_SETTLE_S)
                link.port.clearPort()  # whatever status came back, from either id
        try:
            self.ping(new)
        except ServoTimeout:
            raise ServoTimeout(f"servo {old} was told to take id {new} but does not answer there; ping {old} "
                               "to see whether it kept its id (is torque on? ID is EEPROM)", old, what) from None
        profile = link.models.pop(old, None)
        if profile is not None:
            link.models[new] = profile
        if old in self.return_levels:
            self.return_levels[new] = self.return_levels.pop(old)
        self._profiles_changed()

    def encode(self, item: ControlItem, value: int, servo_id: int) -> list[int]:
        """The bytes to send; a value that does not fit is refused here, naming the servo."""
        try:
            return list(item.encode(value).to_bytes(item.size, "little"))
        except ValueError as e:
            raise ServoRangeError(f"servo {servo_id}: {e} (not sent)", servo_id, f"WRITE {item.name}", 4,
                                  "Data Range Error") from None

    def check_answers(self, servo_id: int, what: str) -> None:
        """BusError if the servo answers pings only (Status Return Level 0), so not ``what``."""
        if self.return_levels.get(servo_id) == 0:
            raise BusError(f"servo {servo_id} has Status Return Level 0: it answers PING only, so it cannot "
                           f"{what}; set_status_return_level({servo_id}, 1) lets it answer reads", servo_id, what)
