"""Scans: which servos answer on a bus, at which baud rates.

Protocol 2.0 uses one broadcast ping per baud rate (every servo answers in turn) unless pinging
the few ids asked for is quicker; Protocol 1.0 pings each id. Scans ping once, without retries.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable

from dynamixel_sdk import COMM_RX_CORRUPT

from rigbridge.servo.bus import ServoInfo
from rigbridge.servo.registers import Registers
from rigbridge.servo.transactor import Transactor

# SDK broadcast ping wait (protocol2_packet_handler.broadcastPing): 14-byte answers from 252 ids
# plus 3 ms each and 16 ms; a scan of few ids pings them one by one when that is quicker.
BROADCAST_WAIT = (14 * 252, 3.0 * 252 + 16.0)
SDK_ALLOWANCE_MS = 34.0  # the SDK's reply wait beyond the wire time: twice a 16 ms latency timer, 2 ms


class Scanner:
    """Scans through ``link``; what answers is identified by ``registers``. ``timeout_ms`` is
    the bus's reply allowance (None: the SDK's), which decides whether a broadcast is quicker."""

    def __init__(self, link: Transactor, registers: Registers, *, timeout_ms: float | None):
        self.link = link
        self.registers = registers
        self.timeout_ms = timeout_ms

    def scan(self, ids: Iterable[int] = range(253), bauds: Iterable[int] | None = None,
             progress: Callable[[int, int], None] | None = None) -> list[ServoInfo]:
        """Every servo that answers, at each baud rate (the current one by default); the bus
        is back at its own rate afterwards. ``progress(done, total)`` is called as it goes."""
        link = self.link
        wanted = list(ids)
        rates = list(bauds) if bauds else [link.baud]
        found: list[ServoInfo] = []
        own = link.baud
        broadcast = link.protocol == 2 and self._broadcast_is_quicker(len(wanted))
        steps = len(rates) * (1 if broadcast else len(wanted))
        done = 0
        try:
            for rate in rates:
                link.set_baud(rate)
                if broadcast:
                    found += self._broadcast(wanted)
                    done += 1
                    if progress:
                        progress(done, steps)
                    continue
                for servo_id in wanted:
                    info = self.registers.ping_once(servo_id)
                    if info is not None:
                        found.append(info)
                    done += 1
                    if progress:
                        progress(done, steps)
        finally:
            link.set_baud(own)
        return found

    def _broadcast_is_quicker(self, count: int) -> bool:
        byte_ms = 10_000.0 / self.link.baud
        broadcast_ms = BROADCAST_WAIT[0] * byte_ms + BROADCAST_WAIT[1]
        allowance = self.timeout_ms if self.timeout_ms is not None else SDK_ALLOWANCE_MS
        return broadcast_ms < count * (24 * byte_ms + allowance)

    def _broadcast(self, ids: list[int]) -> list[ServoInfo]:
        link = self.link
        with link.lock:
            link.check_open()
            link.counters["sent"] += 1
            with link.sdk("broadcast PING"):
                answers: dict[int, tuple[int, int]]  # id -> (model number, firmware)
                answers, result = link.packets.broadcastPing(link.port)
            if result == COMM_RX_CORRUPT:
                link.counters["corrupt"] += 1  # the answers that did come through are still good
            wanted = set(ids)
            return [self.registers.identify(i, model, firmware) for i, (model, firmware) in sorted(answers.items())
                    if i in wanted]
