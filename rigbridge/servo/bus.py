"""ServoBus: the interface through which rigbridge talks to servos, and ``open_bus(spec)``.

A bus spec is a string, the same everywhere (CLI ``--bus``, API, pytest option):

- ``/dev/ttyUSB0``, ``COM3``, a pty path: a serial port;
- ``socket://host:port``: a serial-over-TCP bridge or ``rigbridge sim serve --tcp``;
- ``sim:knee``, ``sim:arm``, ``sim:path/to/rig.toml``: a virtual rig in this process, through
  the real SDK and real bytes (``bus.virtual`` is the virtual bus, for tests).

As python-can's ``BusABC``, ServoBus declares everything a backend gives: identity and scans,
registers by name, group transfers, actions, set-up helpers, and the capabilities callers ask
about instead of probing for attributes (``virtual``, ``baud``, ``wire_timing``,
``decodes_alerts``, ``alerts``). There is one backend, DynamixelBus over dynamixel-sdk
(rigbridge.servo.dynamixel).
"""

from __future__ import annotations

import warnings
from abc import ABC, abstractmethod
from collections import Counter
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Protocol, TypeVar

from rigbridge.errors import BusError

if TYPE_CHECKING:
    from rigbridge.firmware_profiles import ControlItem, Profile
    from rigbridge.sim import VirtualBus

DEFAULT_BAUD = 57600  # the X series' factory rate
REBOOT_WAIT_S = 1.0  # how long a rebooted servo may take to answer again
SIM_PREFIX = "sim:"

_Bus = TypeVar("_Bus", bound="ServoBus")


@dataclass(frozen=True)
class ServoInfo:
    """What a ping (and a few reads) tells about one servo."""

    id: int
    model_number: int
    model: str  # the firmware profile's name, or "unknown model N"
    firmware: int
    protocol: int
    baud: int


class ServoBus(ABC):
    """Servos on one bus, addressed by id, their registers by the firmware profile's names.

    Every error names the servo (rigbridge.errors: ServoTimeout, ServoStatusError, PortError,
    ...). A bus is safe to share between threads. Use it as a context manager or call
    ``close()``; a bus that is never closed warns when it is collected, because an open port
    blocks the next program that wants it.
    """

    spec: str  # the bus as it was asked for (a port, a URL, sim:NAME), for messages

    def __enter__(self: _Bus) -> _Bus:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def __del__(self) -> None:
        if not getattr(self, "closed", True):  # True too for a bus whose opening failed
            warnings.warn(f"servo bus {self.spec!r} was never closed", ResourceWarning, stacklevel=1)
            try:
                self.close()
            except Exception:
                pass

    @abstractmethod
    def close(self) -> None:
        """Release the port (and whatever else the bus holds); closing again does nothing."""

    # ---- capabilities ----------------------------------------------------------------------

    @property
    @abstractmethod
    def closed(self) -> bool:
        """Whether ``close()`` was called; a closed bus raises BusError on every transaction."""

    @property
    @abstractmethod
    def counters(self) -> Counter[str]:
        """What happened on the bus so far: ``sent``, ``retries``, ``timeouts``, ``corrupt``, ..."""

    @property
    @abstractmethod
    def virtual(self) -> VirtualBus | None:
        """The sim's VirtualBus behind a virtual bus (``sim:`` specs, the pytest fixtures), for
        tests to inject faults and move its clock; None on a real port."""

    @property
    def is_virtual(self) -> bool:
        """Whether the servos are virtual ones in this process (``virtual`` is set)."""
        return self.virtual is not None

    @property
    @abstractmethod
    def baud(self) -> int:
        """The rate the bus talks at now, in bits per second."""

    @property
    def wire_timing(self) -> bool:
        """Whether traffic takes the wire's real time: True on a real port; on a virtual bus,
        whether its VirtualBus emulates the wire's timing."""
        virtual = self.virtual
        return True if virtual is None else bool(virtual.wire_timing)

    @property
    @abstractmethod
    def decodes_alerts(self) -> bool:
        """Whether the backend sees the Alert bit of status packets and reports in ``alerts``
        which servos have a hardware error."""

    @property
    @abstractmethod
    def alerts(self) -> Mapping[int, list[str]]:
        """Servo id -> the hardware errors it reports now (as the last status packets said)."""

    # ---- identity --------------------------------------------------------------------------

    @abstractmethod
    def ping(self, servo_id: int) -> ServoInfo:
        """Ping one servo (with retries); ServoTimeout if it does not answer."""

    @abstractmethod
    def profile(self, servo_id: int) -> Profile:
        """The servo's firmware profile, from a ping the first time."""

    @abstractmethod
    def scan(self, ids: Iterable[int] = range(253), bauds: Iterable[int] | None = None,
             progress: Callable[[int, int], None] | None = None) -> list[ServoInfo]:
        """Every servo among ``ids`` that answers, at each of ``bauds`` (default: the bus's own
        rate), which the bus is back at afterwards; ``progress(done, total)`` as it goes."""

    @abstractmethod
    def set_baud(self, baud: int) -> None:
        """Talk at another rate from now on (the servos' own rates are not changed)."""

    # ---- registers -------------------------------------------------------------------------

    @abstractmethod
    def item(self, name: str, servo_id: int) -> ControlItem:
        """The control-table item of that name in the servo's profile (BusError if it has none)."""

    @abstractmethod
    def read(self, name: str, servo_id: int, *, physical: bool = False) -> int | float:
        """One register, decoded; in its physical unit (``item.physical_unit``) if asked."""

    @abstractmethod
    def write(self, name: str, servo_id: int, value: float, *, physical: bool = False) -> None:
        """One register, ``value`` raw or, if ``physical``, in the item's physical unit."""

    # ---- group transfers -------------------------------------------------------------------

    @abstractmethod
    def sync_read(self, name: str, ids: Iterable[int], *, fast: bool | None = None,
                  while_waiting: Callable[[], None] | None = None) -> dict[int, int]:
        """One register of many servos in one transaction; ``fast``: Fast Sync Read (None: where
        it works, True: insist, False: never). ``while_waiting`` is called once, after the
        request has gone out and before the replies are collected: work done while the status
        packets are on the wire (it must not use the bus)."""

    @abstractmethod
    def sync_write(self, name: str, values: Mapping[int, int]) -> None:
        """One register of many servos (id -> raw value) in one packet."""

    @abstractmethod
    def bulk_read(self, requests: Sequence[tuple[int, str]]) -> dict[tuple[int, str], int]:
        """Items of several servos, of any models, in one transaction: (id, name) -> value."""

    @abstractmethod
    def bulk_write(self, values: Mapping[tuple[int, str], int]) -> None:
        """Items of several servos, of any models: (id, name) -> raw value."""

    # ---- actions ---------------------------------------------------------------------------

    @abstractmethod
    def torque(self, servo_id: int, on: bool) -> None:
        """Torque Enable on or off; never turned on unless asked."""

    @abstractmethod
    def led(self, servo_id: int, on: bool) -> None:
        """The servo's LED on or off."""

    @abstractmethod
    def reboot(self, servo_id: int, *, wait_s: float = REBOOT_WAIT_S) -> None:
        """REBOOT: clears a shutdown (torque stays off); returns once the servo answers again,
        within ``wait_s``."""

    @abstractmethod
    def hardware_error(self, servo_id: int) -> list[str]:
        """Names of the hardware errors the servo reports now (empty if none)."""

    @abstractmethod
    def raise_for_hardware(self, servo_id: int) -> None:
        """HardwareError if the servo reports a hardware error now."""

    # ---- set-up helpers: each returns notes for the user -----------------------------------

    @abstractmethod
    def set_return_delay(self, servo_id: int, us: float) -> list[str]:
        """Return Delay Time, in microseconds (0 is usual on a rig)."""

    @abstractmethod
    def set_status_return_level(self, servo_id: int, level: int) -> list[str]:
        """Status Return Level: 2 answers everything, 1 only reads (and pings), 0 only pings."""

    @abstractmethod
    def set_operating_mode(self, servo_id: int, mode: str) -> list[str]:
        """Operating Mode by name: a kind of the profile ("position", "velocity", ...) or the
        e-Manual's name ("Extended Position Control Mode", "Wheel Mode")."""

    @abstractmethod
    def set_drive_mode(self, servo_id: int, time_based: bool, reverse: bool) -> list[str]:
        """Drive Mode: a time-based profile and/or the reverse direction."""

    @abstractmethod
    def set_profile(self, servo_id: int, velocity: int, acceleration: int) -> list[str]:
        """Profile Velocity and Profile Acceleration, raw (milliseconds with a time-based profile)."""

    @abstractmethod
    def set_position_limits(self, servo_id: int, low: int, high: int) -> list[str]:
        """The position range in ticks (Min/Max Position Limit, or CW/CCW Angle Limit)."""

    @abstractmethod
    def set_watchdog(self, servo_id: int, ms: float) -> list[str]:
        """Bus Watchdog: stop the motor when no packet comes for this long (0 turns it off)."""


# ---- specs ---------------------------------------------------------------------------------


class SpecOpener(Protocol):
    """What opens the buses of specs with one prefix (see SPEC_OPENERS)."""

    def __call__(self, spec: str, *, baud: int | None, protocol: float, timeout_ms: float | None,
                 retries: int) -> ServoBus: ...


def _open_sim(spec: str, *, baud: int | None, protocol: float, timeout_ms: float | None, retries: int) -> ServoBus:
    """``sim:NAME`` or ``sim:path.toml``: a virtual rig served in-process (the sim is loaded only now)."""
    from rigbridge.servo.virtual import open_virtual
    from rigbridge.sim import RigFileError, load_rig

    try:
        rig = load_rig(spec[len(SIM_PREFIX):])
    except RigFileError as e:
        raise BusError(f"bus {spec!r}: {e}") from None
    return open_virtual(rig.build(), display=spec, baud=baud, protocol=protocol, timeout_ms=timeout_ms,
                        retries=retries)


SPEC_OPENERS: dict[str, SpecOpener] = {SIM_PREFIX: _open_sim}


def open_bus(spec: str, *, baud: int | None = None, protocol: float = 2.0, timeout_ms: float | None = None,
             retries: int = 2) -> ServoBus:
    """A bus for a spec (see the module docstring). Nothing falls back to simulation: a port
    that cannot be opened is a PortError."""
    for prefix, opener in SPEC_OPENERS.items():
        if spec.startswith(prefix):
            return opener(spec, baud=baud, protocol=protocol, timeout_ms=timeout_ms, retries=retries)
    from rigbridge.servo.dynamixel import DynamixelBus

    return DynamixelBus(str(Path(spec)) if "://" not in spec else spec, baud=DEFAULT_BAUD if baud is None else baud,
                        protocol=protocol, timeout_ms=timeout_ms, retries=retries)
