"""Time for the virtual servos: the real clock, or a manual one that a test advances.

Servos never read the system time themselves; they ask their bus's clock, so a test can
step a motion profile exactly and check it against the analytic trapezoid.
"""

from __future__ import annotations

import threading
import time


class SimClock:
    """Seconds since some fixed origin. ``now_s`` must never go backwards.

    Not ``rigbridge.rig.Clock`` (the play loop's, which also sleeps): this one is the servos'."""

    def now_s(self) -> float:
        raise NotImplementedError


class RealClock(SimClock):
    def __init__(self) -> None:
        self._origin = time.monotonic()

    def now_s(self) -> float:
        return time.monotonic() - self._origin


class ManualClock(SimClock):
    """Stands still until ``advance`` is called: motion happens only when the test says."""

    def __init__(self, start_s: float = 0.0) -> None:
        self._now_s = start_s
        self._lock = threading.Lock()

    def now_s(self) -> float:
        return self._now_s  # reading one attribute is atomic; only advance needs the lock

    def advance(self, dt_s: float) -> float:
        if dt_s < 0:
            raise ValueError("a clock cannot run backwards")
        with self._lock:
            self._now_s += dt_s
            return self._now_s
