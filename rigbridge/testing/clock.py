"""A rig clock for tests: sleeping advances the virtual servos' manual clock.

A play loop on this clock runs as fast as the machine can, yet every servo moves exactly as
it would in real time between ticks: results do not depend on how busy the machine is.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from rigbridge.sim import ManualClock


class SteppedClock:
    """Rig clock (``now_s``, ``sleep``) over a sim ManualClock (``now_s``, ``advance``)."""

    steps_virtual_time = True  # Rig.open refuses it on a bus of real servos

    def __init__(self, manual: ManualClock) -> None:
        self.manual = manual

    def now_s(self) -> float:
        return self.manual.now_s()

    def sleep(self, seconds: float) -> None:
        if seconds > 0:
            self.manual.advance(seconds)
