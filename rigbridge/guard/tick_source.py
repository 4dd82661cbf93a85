"""The guard's arithmetic of one tick, written out once per guard as straight-line Python.

``paced`` is the pacing stage's step for every Dof (velocity and acceleration limits). Most
ticks are also quiet: the guard paces no Dof, clamps no tick and rounds no goal inwards; for
those the one-posture lane (rigbridge.guard.one_posture) runs ``pace`` and ``ticks`` instead of
its general stages. In all three every limit, tick bound and linear map is a constant in the
source and every branch a limit makes impossible is left out, while the operations that remain
are the lane's own, in its order, so the results are its results to the last bit. ``pace`` and
``ticks`` give up (return None) the moment the tick would not be quiet; the lane then runs its
general stage, which notes the intervention. tests/guard/test_quiet.py holds them to the
general stages, tests/guard/test_one_posture.py the lane to the batch path.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING

from rigbridge.generated import constant
from rigbridge.guard.tolerances import CHANGED

if TYPE_CHECKING:
    from rigbridge.calibration import ServoMap

# (target, last, last_target or None, speed, dt) -> the paced posture, or None: a Dof is paced
QuietPace = Callable[[list[float], list[float], "list[float] | None", list[float], float], "list[float] | None"]
# (values) -> (goals by servo id, the posture they read back as, or None where one must be rounded
# inwards), or None: a tick is clamped
QuietTicks = Callable[[list[float]], "tuple[dict[int, int], list[float] | None] | None"]
# (target, last, last_target or None, speed, dt) -> every Dof paced, and whether by its acceleration limit
Paced = Callable[[list[float], list[float], "list[float] | None", list[float], float], tuple[list[float], list[bool]]]


def _paced_step(i: int, v: float, a: float) -> list[str]:
    """``OnePostureLane._paced`` for Dof ``i`` (with ``g``, ``s`` and ``d = g - s`` set): its
    paced value ``p``, and in ``capped`` the velocity before the acceleration clip."""
    if v == math.inf and a == math.inf:  # no limit: _paced's shortcut
        step = ["c = d / dt"]
    else:
        step = ["w = d / dt"]
        if a == math.inf:  # no braking term: the cap is v_max whatever the target's speed (NaN too)
            step.append(f"cap = {constant(v)}")
        else:
            step += [f"h = {constant(a)} * dt / 2",
                     f"cap = (math.sqrt(h * h + 2.0 * {constant(a)} * abs(d)) - h) + "
                     f"(abs(g - last_target[{i}]) / dt if last_target is not None else 0.0)",
                     f"if not cap < {constant(v)}:", f"    cap = {constant(v)}"]
        step += ["c = -cap if -cap > w else w", "if cap < c:", "    c = cap"]
    step.append("capped = c")
    if a != math.inf:  # the acceleration clip around the last speed (with a = inf it keeps c)
        step += [f"a_dt = {constant(a)} * dt", f"low = speed[{i}] - a_dt", f"high = speed[{i}] + a_dt",
                 "c = low if low > c else c", "if high < c:", "    c = high"]
    return [*step, "m = c * dt", "p = s + (d if abs(m) > abs(d) else m)"]


def _each_dof(v_max: Sequence[float], a_max: Sequence[float], after: Callable[[int], list[str]],
              at_rest: Callable[[int], list[str]]) -> list[str]:
    """Per Dof: ``g``, ``s``, ``d``, then its step and ``after(i)``; a Dof at rest that stays
    (no distance, no speed) takes ``at_rest(i)`` instead: every cap and clip leaves it a zero
    step (or one of a few ulps, which d = 0 discards), so p = s + 0 = s."""
    lines: list[str] = []
    for i, (v, a) in enumerate(zip(v_max, a_max)):
        lines += [f"    g = target[{i}]", f"    s = last[{i}]", "    d = g - s"]
        step = _paced_step(i, v, a) + after(i)
        if a != math.inf:
            lines += [f"    if d == 0.0 and speed[{i}] == 0.0:"] + ["        " + x for x in at_rest(i)] + ["    else:"]
            lines += ["        " + line for line in step]
        else:
            lines += ["    " + line for line in step]
    return lines


def pace_source(v_max: Sequence[float], a_max: Sequence[float], independent: Sequence[bool],
                tolerance: Sequence[float]) -> str:
    """``OnePostureLane._pace`` for a tick where no independent Dof is held back and no driven
    Dof lags its Coupling: each Dof's step from ``_paced``, then the lane's two checks."""

    def check(i: int) -> list[str]:
        kept = [f"out[{i}] = p"] if independent[i] else []  # a driven Dof keeps its Coupling's value
        return [f"if abs(p - g) > {tolerance[i]!r}:", "    return None", *kept]

    def stays(i: int) -> list[str]:
        return [f"out[{i}] = s"] if independent[i] else ["pass"]

    lines = ["def pace(target, last, last_target, speed, dt):", "    out = list(target)"]
    lines += _each_dof(v_max, a_max, check, stays)
    lines.append("    return out")
    return "\n".join(lines) + "\n"


def paced_source(v_max: Sequence[float], a_max: Sequence[float]) -> str:
    """``OnePostureLane._paced``: every Dof one tick towards ``target``, and per Dof whether the
    acceleration limit (not the velocity limit) held it back."""

    def keep(i: int) -> list[str]:
        return [f"out[{i}] = p", f"by_acceleration[{i}] = not abs(capped - c) <= {CHANGED!r}"]

    n = len(v_max)
    lines = ["def paced(target, last, last_target, speed, dt):", f"    out = [0.0] * {n}",
             f"    by_acceleration = [False] * {n}"]
    lines += _each_dof(v_max, a_max, keep, lambda i: [f"out[{i}] = s"])
    lines.append("    return out, by_acceleration")
    return "\n".join(lines) + "\n"


def ticks_source(servos: Sequence[tuple[int, ServoMap, float, float, tuple[int, int] | None, int, int]],
                 static_lower: Sequence[float], static_upper: Sequence[float], modifiers: bool,
                 names: dict[str, object]) -> str:
    """``OnePostureLane._command``'s ticks for a tick where no tick is clamped by more than half
    a tick and no servo's own limit binds: the goals, and the posture they read back as when it
    lies inside at the first round (else None: the lane rounds those goals inwards).

    ``servos``: per servo, (Dof index, map, calibrated low and high ticks, own limits or None,
    lowest and highest whole tick). ``names`` receives the globals the source reads; with
    ``modifiers`` it holds ``within`` (``PosturePlan.within`` of the servos' Dofs).
    """
    lines = ["def ticks(values):", "    goals = {}", "    sent = list(values)"]
    for k, (i, servo, low, high, own, lowest, highest) in enumerate(servos):
        to_ticks, to_value = servo.scalar_source(names, str(k))
        forward, back = to_ticks.format(x=f"values[{i}]"), to_value.format(x="goal")
        lines += [f"    t = {forward}", f"    b = {constant(low)} if {constant(low)} > t else t",
                  f"    if {constant(high)} < b:", f"        b = {constant(high)}",
                  "    if abs(b - t) > 0.5 or b != b:", "        return None"]
        if own is not None:
            lines += [f"    if b < {own[0]} or b > {own[1]}:", "        return None"]
        lines += ["    goal = round(b)",
                  f"    goal = {lowest} if goal < {lowest} else {highest} if goal > {highest} else goal",
                  f"    goals[{servo.servo_id}] = goal", f"    sent[{i}] = {back}"]
    if modifiers:  # the limits at the posture the goals make (Couplings ignore the driven Dofs' numbers)
        lines += ["    if not within(sent):", "        return goals, None"]
    else:
        for i, *_ in servos:
            lines += [f"    if not {constant(static_lower[i])} <= sent[{i}] <= {constant(static_upper[i])}:",
                      "        return goals, None"]
    lines.append("    return goals, sent")
    return "\n".join(lines) + "\n"
