"""Command: what one control tick sends, as the guard planned it."""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from rigbridge.guard.audit import Intervention


class Command(NamedTuple):
    """What one tick sends: Goal Position ticks per servo id, and the values they stand for.

    A command is planned from the guard's state (``Guard.plan``) and becomes that state when it
    is committed, as it is sent (``Guard.commit``); ``notes`` are its interventions, counted then.
    Immutable, and a tuple: one is made every tick, and a tuple is the quickest thing to make.
    """

    t_s: float
    goals: dict[int, int]
    values: np.ndarray  # every Dof of the body, as sent (read back from the rounded ticks)
    asked: np.ndarray | None = None  # every Dof as asked, driven Dofs by their Couplings
    notes: tuple[Intervention, ...] = ()
    planned_from: int = 0  # the guard's state version it was planned from
    next_last: list[float] | None = None  # where the next tick starts (the values before rounding)
    next_velocity: list[float] | None = None
    next_target: list[float] | None = None  # the limited target, for the next tick's braking (None: keep the last)
