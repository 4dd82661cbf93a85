"""The fixed-rate schedule that every commanding loop of a rig runs on.

Tick k is due at start + k / rate_hz. The rule for a late loop is the same everywhere
(``Rig.command`` and ``play``): a tick that starts more than half a period after its deadline is
an overrun; a loop that has fallen more than a whole period behind skips the ticks it missed
(counted as missed, and as one overrun) rather than rushing to catch up, so a late tick never
slows a motion down.
"""

from __future__ import annotations

import gc
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass

from rigbridge.guard.guard import checked_rate_hz
from rigbridge.rig.clock import Clock


@dataclass(frozen=True)
class Slot:
    """One tick of the schedule: its index, its time since the start, how late it began and how
    many ticks were skipped just before it."""

    index: int
    t_s: float
    late_s: float
    skipped: int


class Ticker:
    """Waits for each tick's deadline on ``clock``; ``last`` (if given) is the final index, which
    a skip never passes."""

    def __init__(self, clock: Clock, rate_hz: float, *, last: int | None = None):
        self.clock = clock
        self.period_s = 1.0 / checked_rate_hz(rate_hz)
        self.last = last
        self.overruns = 0
        self.missed = 0
        self.worst_late_s = 0.0
        self._start_s = clock.now_s()
        self._next = 0

    @property
    def done(self) -> bool:
        return self.last is not None and self._next > self.last

    def wait(self) -> Slot:
        """Sleep until the next tick is due (or skip to the one now due) and return it."""
        period, k = self.period_s, self._next
        deadline = self._start_s + k * period
        now = self.clock.now_s()
        skipped = 0
        if now < deadline:
            self.clock.sleep(deadline - now)
        elif now - deadline > period:  # more than a period behind: skip what was missed
            behind = int((now - deadline) / period + 1e-9)  # 3.9999 periods are 4
            if self.last is not None:
                behind = min(behind, self.last - k)
            skipped = behind
            self.missed += behind
            self.overruns += 1
            k += behind
            deadline = self._start_s + k * period
        late = self.clock.now_s() - deadline
        if late > period / 2:
            self.overruns += 1
        self.worst_late_s = max(self.worst_late_s, late)
        self._next = k + 1
        return Slot(k, k * period, late, skipped)


@contextmanager
def collector_paused() -> Iterator[None]:
    """Python's cyclic garbage collector off while a loop of bounded length runs (a motion, a
    move), and as it was afterwards.

    A collection stops the whole process: on the 2-core development VM about 0.15 ms for the
    youngest generation and 1 to 2 ms for the next, which is a late tick at rates of a kilohertz
    and more. A rig's ticks make no reference cycles (tests/rig/test_collector.py), so what they
    allocate is freed as it goes and the collector would find nothing in them. Cycles made
    meanwhile by other code (another thread, a callback) wait for the first collection after.
    """
    was_enabled = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if was_enabled:
            gc.enable()
