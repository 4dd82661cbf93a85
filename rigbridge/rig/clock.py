"""Time for the play loop: the system's monotonic clock, or any object with the same two
methods (a test passes one that advances the virtual servos' manual clock)."""

from __future__ import annotations

import time
from typing import Protocol


class Clock(Protocol):
    # True for a test clock whose sleeps advance virtual time: Rig.open refuses it on real servos.
    steps_virtual_time: bool

    def now_s(self) -> float: ...

    def sleep(self, seconds: float) -> None: ...


SPIN_S = 0.001  # the last stretch before a deadline is waited out awake: time.sleep may wake late


class SystemClock:
    """``time.monotonic`` and ``time.sleep``: never jumps with the wall clock."""

    steps_virtual_time = False

    def now_s(self) -> float:
        return time.monotonic()

    def sleep(self, seconds: float) -> None:
        if seconds <= 0:
            return
        until = time.monotonic() + seconds
        if seconds > SPIN_S:
            time.sleep(seconds - SPIN_S)
        while time.monotonic() < until:
            pass
