"""The Dynamixel backend of ServoBus, over the official dynamixel-sdk (Protocol 2.0 and 1.0).

Registers are addressed by their firmware-profile names (``bus.read("Present Position", 3)``),
values come back decoded and, on request, in physical units. Every SDK result is turned into
one rigbridge error naming the servo.

DynamixelBus is made of parts, each with one job, that all talk through one Transactor
(transactor.py: port, lock, retries, counters, status errors, alerts): Registers (pings and
one register by name), GroupTransfers (sync, fast sync and bulk reads and writes), Scanner,
HardwareErrors (and REBOOT) and SetupHelpers (settings by what they mean). The bus opens the
port, composes the parts and implements ServoBus by handing each call to its part. Its Protocol
2.0 packets go through the SDK's handler with a cheaper CRC and stuffing check (packet_handler.py).
"""

from __future__ import annotations

import os
import sys
from collections import Counter
from collections.abc import Callable, Iterable, Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import serial
from dynamixel_sdk import PacketHandler

from rigbridge.errors import PortError
from rigbridge.firmware_profiles import ControlItem, Profile
from rigbridge.servo.bus import DEFAULT_BAUD, REBOOT_WAIT_S, ServoBus, ServoInfo
from rigbridge.servo.groups import GroupTransfers
from rigbridge.servo.hardware import HardwareErrors
from rigbridge.servo.packet_handler import packet_handler
from rigbridge.servo.ports import UrlPortHandler
from rigbridge.servo.registers import Registers
from rigbridge.servo.scanner import Scanner
from rigbridge.servo.setup import SetupHelpers
from rigbridge.servo.transactor import Transactor
from rigbridge.servo.usb import SYSFS, warn_if_slow

if TYPE_CHECKING:
    from rigbridge.sim import VirtualBus

REBOOT_INTERVAL_S = 1.0  # at most one REBOOT per servo in this time


class _Port(UrlPortHandler):
    """The SDK's reply timeout is the bytes' wire time plus twice a 16 ms adapter latency and
    2 ms; ``timeout_ms`` replaces that allowance (e.g. 5 ms on an adapter set to 1 ms)."""

    timeout_ms: float | None = None

    def setPacketTimeout(self, packet_length: int) -> None:
        if self.timeout_ms is None:
            super().setPacketTimeout(packet_length)
        else:
            self.packet_start_time = self.getCurrentTime()
            self.packet_timeout = self.tx_time_per_byte * packet_length + self.timeout_ms


class DynamixelBus(ServoBus):
    """Servos on one port, over dynamixel-sdk. See ServoBus for the interface and closing.

    ``retries`` is how often a transaction is repeated after a timeout or a corrupt reply
    (``counters`` counts what happened); ``timeout_ms`` the wait for a reply beyond its wire
    time (default: the SDK's 34 ms); ``display`` how messages name the bus (default: the
    port); ``sysfs_root`` where Linux's sysfs is (for the USB latency-timer check; tests point
    it elsewhere). ``reboot_interval_s`` is the least time between two REBOOTs of one servo.
    """

    reboot_interval_s = REBOOT_INTERVAL_S

    def __init__(self, port: str, *, baud: int = DEFAULT_BAUD, protocol: float = 2.0,
                 timeout_ms: float | None = None, retries: int = 2, display: str | None = None,
                 sysfs_root: str | Path = SYSFS):
        self.spec = display or port
        self.port_name = port
        self.timeout_ms = timeout_ms
        self.on_close: list[Callable[[], None]] = []  # what else closing releases (a published virtual bus)
        self._virtual: VirtualBus | None = None
        link = Transactor(_open_port(port, baud, timeout_ms), packet_handler(protocol), spec=self.spec, baud=baud,
                          protocol=int(protocol), retries=retries)
        registers = Registers(link)
        self._link = link
        self._registers = registers
        self._groups = GroupTransfers(link, registers)
        self._scanner = Scanner(link, registers, timeout_ms=timeout_ms)
        self._hardware = HardwareErrors(link, registers)
        self._setup = SetupHelpers(link, registers)
        if sys.platform.startswith("linux"):
            warn_if_slow(port, sysfs_root, stacklevel=2)

    def close(self) -> None:
        if self._link.close():
            for release in self.on_close:
                release()

    # ---- capabilities and state ------------------------------------------------------------

    @property
    def closed(self) -> bool:
        return self._link.closed

    @property
    def counters(self) -> Counter[str]:
        return self._link.counters

    @property
    def virtual(self) -> VirtualBus | None:
        return self._virtual

    @virtual.setter
    def virtual(self, virtual: VirtualBus | None) -> None:
        self._virtual = virtual

    @property
    def baud(self) -> int:
        return self._link.baud

    @property
    def decodes_alerts(self) -> bool:
        return True  # from the status packets' error bytes, which the group reads keep too

    @property
    def alerts(self) -> dict[int, list[str]]:
        return self._link.alerts

    @property
    def protocol(self) -> int:
        return self._link.protocol

    @property
    def models(self) -> dict[int, Profile]:
        """Servo id -> its firmware profile, as learnt from pings."""
        return self._link.models

    @property
    def return_levels(self) -> dict[int, int]:
        """Servo id -> its Status Return Level, where set below 2 through this bus."""
        return self._registers.return_levels

    @property
    def fast_sync_read(self) -> bool | None:
        """Whether Fast Sync Read works on this bus (None: not probed yet)."""
        return self._groups.fast_sync_read

    @property
    def port(self) -> UrlPortHandler:
        """The SDK port handler (benchmarks put an instant port in its place)."""
        return self._link.port

    @port.setter
    def port(self, port: UrlPortHandler) -> None:
        self._link.port = port

    @property
    def packets(self) -> PacketHandler:
        """The SDK packet handler of the bus's protocol."""
        return self._link.packets

    # ---- identity --------------------------------------------------------------------------

    def ping(self, servo_id: int) -> ServoInfo:
        return self._registers.ping(servo_id)

    def profile(self, servo_id: int) -> Profile:
        return self._registers.profile(servo_id)

    def scan(self, ids: Iterable[int] = range(253), bauds: Iterable[int] | None = None,
             progress: Callable[[int, int], None] | None = None) -> list[ServoInfo]:
        return self._scanner.scan(ids, bauds, progress)

    def set_baud(self, baud: int) -> None:
        self._link.set_baud(baud)

    # ---- registers -------------------------------------------------------------------------

    def item(self, name: str, servo_id: int) -> ControlItem:
        return self._registers.item(name, servo_id)

    def read(self, name: str, servo_id: int, *, physical: bool = False) -> int | float:
        return self._registers.read(name, servo_id, physical=physical)

    def write(self, name: str, servo_id: int, value: float, *, physical: bool = False) -> None:
        self._registers.write(name, servo_id, value, physical=physical)

    # ---- group transfers -------------------------------------------------------------------

    def sync_read(self, name: str, ids: Iterable[int], *, fast: bool | None = None,
                  while_waiting: Callable[[], None] | None = None) -> dict[int, int]:
        return self._groups.sync_read(name, ids, fast=fast, while_waiting=while_waiting)

    def sync_write(self, name: str, values: Mapping[int, int]) -> None:
        self._groups.sync_write(name, values)

    def bulk_read(self, requests: Sequence[tuple[int, str]]) -> dict[tuple[int, str], int]:
        return self._groups.bulk_read(requests)

    def bulk_write(self, values: Mapping[tuple[int, str], int]) -> None:
        self._groups.bulk_write(values)

    # ---- actions ---------------------------------------------------------------------------

    def torque(self, servo_id: int, on: bool) -> None:
        """Torque Enable. Turning it off works while the servo is in alert; turning it on is
        only ever done when asked (never after a shutdown by itself)."""
        self._registers.write("Torque Enable", servo_id, int(on))

    def led(self, servo_id: int, on: bool) -> None:
        self._registers.write("LED", servo_id, int(on))

    def reboot(self, servo_id: int, *, wait_s: float = REBOOT_WAIT_S) -> None:
        """REBOOT (Protocol 2.0), at most once per servo every ``reboot_interval_s`` (see
        HardwareErrors.reboot)."""
        self._hardware.reboot(servo_id, wait_s=wait_s, min_interval_s=self.reboot_interval_s)

    def hardware_error(self, servo_id: int) -> list[str]:
        return self._hardware.names(servo_id)

    def raise_for_hardware(self, servo_id: int) -> None:
        self._hardware.raise_for(servo_id)

    # ---- set-up helpers (setup.py) ---------------------------------------------------------

    def set_return_delay(self, servo_id: int, us: float) -> list[str]:
        return self._setup.set_return_delay(servo_id, us)

    def set_status_return_level(self, servo_id: int, level: int) -> list[str]:
        return self._setup.set_status_return_level(servo_id, level)

    def set_operating_mode(self, servo_id: int, mode: str) -> list[str]:
        return self._setup.set_operating_mode(servo_id, mode)

    def set_drive_mode(self, servo_id: int, time_based: bool, reverse: bool) -> list[str]:
        return self._setup.set_drive_mode(servo_id, time_based, reverse)

    def set_profile(self, servo_id: int, velocity: int, acceleration: int) -> list[str]:
        return self._setup.set_profile(servo_id, velocity, acceleration)

    def set_position_limits(self, servo_id: int, low: int, high: int) -> list[str]:
        return self._setup.set_position_limits(servo_id, low, high)

    def set_watchdog(self, servo_id: int, ms: float) -> list[str]:
        return self._setup.set_watchdog(servo_id, ms)


def _open_port(port: str, baud: int, timeout_ms: float | None) -> _Port:
    """The port open at ``baud``, or a PortError that says what to check."""
    handler = _Port(port)
    handler.timeout_ms = timeout_ms
    try:
        opened = handler.setBaudRate(baud)
    except (serial.SerialException, OSError, ValueError) as e:  # ValueError: a URL pyserial does not know
        raise _port_error(port, e) from None
    if not opened:
        raise PortError(f"{port}: the SDK cannot set {baud} baud (it takes 9600 ... 4000000)")
    return handler


def _port_error(port: str, error: Exception) -> PortError:
    text = str(error)
    if "No such file" in text or isinstance(error, FileNotFoundError):
        hint = "is the adapter plugged in? `ls /dev/ttyUSB* /dev/ttyACM*` lists serial ports"
    elif "Permission denied" in text or isinstance(error, PermissionError):
        hint = f"add yourself to the dialout group (sudo usermod -aG dialout {os.environ.get('USER', '$USER')}), " \
               "then log in again"
    elif "lock" in text.lower() or "busy" in text.lower():
        return PortError(f"cannot open {port}: it is busy: another program has it open (Dynamixel Wizard, another "
                         "rigbridge): close that program and retry")
    elif isinstance(error, ValueError):
        hint = "a port is a device path (/dev/ttyUSB0, COM3), socket://host:port or sim:knee"
    else:
        hint = "check the port name"
    return PortError(f"cannot open {port}: {text}: {hint}")
