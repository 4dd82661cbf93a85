"""Hardware errors: which ones a servo reports now, and the REBOOT that clears a shutdown.

Protocol 2.0 servos keep them in Hardware Error Status; Protocol 1.0 servos say them in every
status packet (the Transactor keeps them in ``alerts``), so one ping asks.
"""

from __future__ import annotations

import time

from dynamixel_sdk import COMM_SUCCESS

from rigbridge.errors import BusError, HardwareError, ServoTimeout
from rigbridge.servo.registers import Registers
from rigbridge.servo.transactor import Transactor, error_names


class HardwareErrors:
    """Hardware errors and reboots of the servos behind ``link``."""

    def __init__(self, link: Transactor, registers: Registers):
        self.link = link
        self.registers = registers
        self._reboots: dict[int, float] = {}  # servo id -> time.monotonic() of its last REBOOT

    def names(self, servo_id: int) -> list[str]:
        """Names of the hardware errors the servo reports now (empty if none); also kept in
        the Transactor's ``alerts``."""
        return self._status(servo_id)[1]

    def raise_for(self, servo_id: int) -> None:
        """HardwareError if the servo reports a hardware error now."""
        status, names = self._status(servo_id)
        if names:
            raise HardwareError(f"servo {servo_id} reports {', '.join(names)}; torque is off until a REBOOT",
                                servo_id, status, names)

    def _status(self, servo_id: int) -> tuple[int, list[str]]:
        link = self.link
        profile = self.registers.profile(servo_id)
        if not profile.has("Hardware Error Status"):
            link.ping(servo_id)  # its status packet says them
            names = list(link.alerts.get(servo_id, []))
            return sum(profile.hardware_error_bits.get(n, 0) for n in names), names
        status = int(self.registers.read("Hardware Error Status", servo_id))
        names = error_names(profile, status)
        link.set_alerts(servo_id, names)
        return status, names

    def reboot(self, servo_id: int, *, wait_s: float, min_interval_s: float) -> None:
        """REBOOT (Protocol 2.0): clears a shutdown; torque stays off until asked for.

        At most one reboot per servo every ``min_interval_s``: a loop that reboots a failing
        servo over and over gets a BusError instead; for the same reason REBOOT is never
        retried (a lost status is a ServoTimeout). Returns once the servo answers a ping again
        (within ``wait_s``).
        """
        link, registers = self.link, self.registers
        what = "REBOOT"
        if link.protocol != 2:
            raise BusError("Protocol 1.0 has no REBOOT instruction: power-cycle the servo", servo_id, what)
        link.check_one_servo(servo_id, what)  # before its time is noted: 254 would reboot every servo
        with link.lock:
            now = time.monotonic()
            last = self._reboots.get(servo_id)
            if last is not None and now - last < min_interval_s:
                raise BusError(f"servo {servo_id} was rebooted {now - last:.2f} s ago: rigbridge reboots a servo at "
                               f"most once every {min_interval_s:g} s; find out why it stopped "
                               f"(bus.hardware_error({servo_id})) before rebooting it again", servo_id, what)
            self._reboots[servo_id] = now
            # Sent once: a retry could restart it twice. Below Status Return Level 2 it says nothing.
            if registers.return_levels.get(servo_id, 2) < 2:
                with link.sdk(what, servo_id):
                    link.packets.reboot(link.port, servo_id)
                link.counters["sent"] += 1
            else:
                link.transact(what, servo_id, lambda: (*link.packets.reboot(link.port, servo_id),), retry=False)
            link.counters["reboots"] += 1
            link.alerts.pop(servo_id, None)
            profile = link.models.get(servo_id)
            if profile is not None and profile.has("Status Return Level") and \
                    not profile.item("Status Return Level").eeprom:
                registers.return_levels.pop(servo_id, None)  # RAM: back to its initial value
            self._wait_for(servo_id, wait_s)

    def _wait_for(self, servo_id: int, wait_s: float) -> None:
        link = self.link
        deadline = time.monotonic() + wait_s
        while True:
            link.counters["sent"] += 1
            with link.sdk("PING", servo_id):
                _, result, error = link.packets.ping(link.port, servo_id)
            if result == COMM_SUCCESS:
                link.check_status("PING", servo_id, error)
                return
            if time.monotonic() >= deadline:
                raise ServoTimeout(f"servo {servo_id} did not answer within {wait_s:g} s after its REBOOT on "
                                   f"{link.spec}", servo_id, "PING")
