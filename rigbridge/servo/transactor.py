"""The Transactor: every exchange with the servos on one port, over dynamixel-sdk.

It owns what each exchange needs: the port and the SDK's packet handler, the lock that keeps
threads from interleaving packets, bounded retries, the counters, and the mapping of SDK
results and status error bytes to rigbridge errors that name the servo. From those status
bytes it keeps ``alerts``: the hardware errors each servo reports now. The parts of a
DynamixelBus (registers, group transfers, scans, hardware errors, set-up) are given it and
make their SDK calls through it.
"""

from __future__ import annotations

import logging
import threading
from collections import Counter
from collections.abc import Callable
from typing import Any

import serial
from dynamixel_sdk import COMM_RX_CORRUPT, COMM_RX_TIMEOUT, COMM_SUCCESS, PacketHandler

from rigbridge.errors import (
    BusError,
    CorruptReply,
    PortError,
    ServoAccessError,
    ServoRangeError,
    ServoStatusError,
    ServoTimeout,
)
from rigbridge.firmware_profiles import Profile
from rigbridge.servo.ports import UrlPortHandler

LOG = logging.getLogger("rigbridge.servo")
ALERT = 0x80
UNKNOWN_ALERT = "Alert (hardware error)"  # the Alert bit, when Hardware Error Status cannot be read
# Protocol 2.0 status errors (e-Manual, Protocol 2.0, "Error").
STATUS_ERRORS = {1: "Result Fail", 2: "Instruction Error", 3: "CRC Error", 4: "Data Range Error",
                 5: "Data Length Error", 6: "Data Limit Error", 7: "Access Error"}
# Protocol 1.0 error bits that refuse an instruction; the others are alarms (e-Manual, Protocol 1.0).
P1_REFUSALS = {0x02: "Angle Limit Error", 0x08: "Range Error", 0x10: "Checksum Error", 0x40: "Instruction Error"}
P1_ALARMS = {0x01: "Input Voltage Error", 0x04: "Overheating Error", 0x20: "Overload Error"}

# An SDK call as the Transactor runs it: its values, then the COMM_* result and the status error byte.
SdkCall = Callable[[], tuple[Any, ...]]


# The highest id one servo can have (e-Manual: Protocol 2.0 IDs 0 to 252, 253 reserved; Protocol
# 1.0 IDs 0 to 253); 254 (0xFE) is the broadcast id, which every servo on the bus obeys.
MAX_ID = {1: 253, 2: 252}
BROADCAST = 0xFE


def _not_one_servo(servo_id: int, protocol: int) -> str:
    if servo_id == BROADCAST:
        return (f"servo id {BROADCAST} is the broadcast id: every servo on the bus would act on it; "
                "name one servo")
    return f"servo id {servo_id} is not one a servo can have: Protocol {protocol}.0 ids are 0 to {MAX_ID[protocol]}"


class _SdkGuard:
    """Around every SDK call: the port's ``is_using`` flag is reset whatever happens (the SDK
    leaves it set after an exception, and every later call would get "port busy"), and a port
    that fails (adapter unplugged) becomes a PortError. A class, not a generator: it is on
    every cycle's path."""

    __slots__ = ("link", "servo_id", "what")

    def __init__(self, link: Transactor, what: str, servo_id: int | None):
        self.link, self.what, self.servo_id = link, what, servo_id

    def __enter__(self) -> None:
        if self.servo_id is not None:
            self.link.check_one_servo(self.servo_id, self.what)

    def __exit__(self, kind: type[BaseException] | None, error: BaseException | None, _tb: object) -> None:
        self.link.port.is_using = False
        if kind is not None and issubclass(kind, (serial.SerialException, OSError)):
            who = f" to servo {self.servo_id}" if self.servo_id is not None else ""
            raise PortError(f"{self.link.spec}: the port failed during {self.what}{who}: {error}: is the adapter "
                            "still plugged in?", self.servo_id, self.what) from error


class Transactor:
    """The one way to the servos on an open port (see the module docstring).

    ``models`` is each servo's firmware profile, learnt from pings (rigbridge.servo.registers
    fills it): an Alert is named from its Hardware Error Status. ``retries`` is how often a
    transaction is repeated after a timeout or a corrupt reply.
    """

    def __init__(self, port: UrlPortHandler, packets: PacketHandler, *, spec: str, baud: int, protocol: int,
                 retries: int):
        self.port = port
        self.packets = packets
        self.spec = spec
        self.baud = baud
        self.protocol = protocol
        self.retries = retries
        self.counters: Counter[str] = Counter()
        self.lock = threading.RLock()
        self.closed = False
        self.models: dict[int, Profile] = {}
        self.alerts: dict[int, list[str]] = {}  # servo id -> hardware errors it reports now

    def close(self) -> bool:
        """Close the port; True if this call closed it (False: it was closed already)."""
        with self.lock:
            if self.closed:
                return False
            self.closed = True
            self.port.closePort()
            return True

    def check_open(self) -> None:
        if self.closed:
            raise BusError(f"the bus {self.spec!r} is closed")

    def set_baud(self, baud: int) -> None:
        with self.lock:
            self.check_open()
            if baud != self.baud:
                with self.sdk(f"setting {baud} baud"):
                    if not self.port.setBaudRate(baud):
                        raise PortError(f"{self.spec}: the SDK cannot set {baud} baud")
                self.baud = baud

    # ---- transactions ----------------------------------------------------------------------

    def check_one_servo(self, servo_id: int, what: str) -> None:
        """BusError unless ``servo_id`` is an id one servo can have (never the broadcast id)."""
        if not 0 <= servo_id <= MAX_ID[self.protocol]:
            raise BusError(_not_one_servo(servo_id, self.protocol), servo_id, what)

    def sdk(self, what: str, servo_id: int | None = None) -> _SdkGuard:
        """Around every SDK call (see _SdkGuard)."""
        return _SdkGuard(self, what, servo_id)

    def transact(self, what: str, servo_id: int | None, call: SdkCall, *, retry: bool = True) -> tuple[Any, ...]:
        """Run one SDK call with bounded retries; return its values, or raise what went wrong."""
        retries = self.retries if retry else 0
        with self.lock:
            self.check_open()
            for attempt in range(retries + 1):
                with self.sdk(what, servo_id):  # refuses an id no one servo has, before counting it sent
                    self.counters["sent"] += 1
                    *values, result, error = call()
                if result == COMM_SUCCESS:
                    self.check_status(what, servo_id, error)
                    return tuple(values)
                self.count_failure(result, attempt < retries)
            raise self.comm_error(what, servo_id, result, retries)

    def ping(self, servo_id: int) -> int:
        """PING with retries; the model number that answered."""
        model_number, = self.transact("PING", servo_id, lambda: self.packets.ping(self.port, servo_id))
        return int(model_number)

    def count_failure(self, result: int, will_retry: bool) -> None:
        kind = "timeouts" if result == COMM_RX_TIMEOUT else "corrupt" if result == COMM_RX_CORRUPT else "failed"
        self.counters[kind] += 1
        if will_retry:
            self.counters["retries"] += 1

    def comm_error(self, what: str, servo_id: int | None, result: int, retries: int | None = None) -> BusError:
        """The error for an SDK result other than COMM_SUCCESS, after ``retries`` retries."""
        who = f"servo {servo_id}" if servo_id is not None else "the bus"
        retries = self.retries if retries is None else retries
        tries = f" after {retries + 1} tries" if retries else ""
        if result == COMM_RX_TIMEOUT:
            return ServoTimeout(f"{who} did not answer {what}{tries} on {self.spec} at {self.baud} baud: check its "
                                "power, cable, ID and baud rate", servo_id, what)
        if result == COMM_RX_CORRUPT:
            return CorruptReply(f"{who} answered {what} with a corrupt packet{tries} on {self.spec}: check the "
                                "cable and that no other program drives the bus", servo_id, what)
        return BusError(f"{what} to {who} failed: {self.packets.getTxRxResult(result)}", servo_id, what)

    # ---- status errors and alerts ----------------------------------------------------------

    def check_status(self, what: str, servo_id: int | None, error: int) -> None:
        """A status packet's error byte: a refusal raises; the Alert bit (alarm bits in
        Protocol 1.0) updates ``alerts``; a clean status clears the servo's alerts."""
        if servo_id is None:
            return
        if not error:
            if self.alerts:
                self.alerts.pop(servo_id, None)  # a clean status: nothing is wrong any more
            return
        if self.protocol == 2:
            if error & ALERT:
                self._note_alert(servo_id)
            elif self.alerts:
                self.alerts.pop(servo_id, None)
            code = error & 0x7F
            if code:
                name = STATUS_ERRORS.get(code, f"error {code}")
                kind = ServoAccessError if code == 7 else ServoRangeError if code in (4, 6) else ServoStatusError
                raise kind(f"servo {servo_id} refused {what}: {name}", servo_id, what, code, name)
        else:
            alarms = [n for bit, n in P1_ALARMS.items() if error & bit]
            self.set_alerts(servo_id, alarms)
            refusals = [n for bit, n in P1_REFUSALS.items() if error & bit]
            if refusals:
                kind = ServoRangeError if error & 0x0A else ServoStatusError
                raise kind(f"servo {servo_id} refused {what}: {', '.join(refusals)}", servo_id, what, error,
                           ", ".join(refusals))

    def _note_alert(self, servo_id: int) -> None:
        """The Alert bit: read Hardware Error Status to say why (never raises itself)."""
        profile = self.models.get(servo_id)
        names = [UNKNOWN_ALERT]
        if profile is not None and profile.has("Hardware Error Status"):
            item = profile.item("Hardware Error Status")
            result: int | None
            try:
                with self.sdk("READ Hardware Error Status", servo_id):
                    value, result, _ = self.packets.readTxRx(self.port, servo_id, item.address, item.size)
            except PortError:
                result = None
            self.counters["alert_reads"] += 1
            if result == COMM_SUCCESS:
                names = error_names(profile, value[0]) or names
        self.set_alerts(servo_id, names)

    def note_unknown_alert(self, servo_id: int) -> None:
        """Name an Alert reported before the servo's model was known (now it is)."""
        if self.alerts.get(servo_id) == [UNKNOWN_ALERT]:
            self._note_alert(servo_id)

    def set_alerts(self, servo_id: int, names: list[str]) -> None:
        if not names:
            self.alerts.pop(servo_id, None)
        elif self.alerts.get(servo_id) != names:
            self.alerts[servo_id] = names
            LOG.warning("servo %s on %s reports %s", servo_id, self.spec, ", ".join(names))


def error_names(profile: Profile, status: int) -> list[str]:
    """The hardware errors a Hardware Error Status value names (the profile's bits)."""
    return [n for n, mask in profile.hardware_error_bits.items() if status & mask]
