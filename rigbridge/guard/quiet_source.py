"""The guard's quiet tick, written out once per guard as straight-line Python.

Most ticks of a rig are quiet: the guard paces no Dof, clamps no tick and rounds no goal
inwards. For those the one-posture lane (rigbridge.guard.one_posture) runs two generated
functions instead of its loops over Dofs and servos: every limit, tick bound and linear map is a
constant in the source and every branch a limit makes impossible is left out, while the
operations that remain are the lane's own, in its order, so the results are its results to the
last bit. Each function gives up (returns None) the moment the tick would not be quiet; the
lane then runs its general stage, which notes the intervention. tests/guard/test_quiet.py holds
the two to the same answers.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING

from rigbridge.generated import constant

if TYPE_CHECKING:
    from rigbridge.calibration import ServoMap

# (target, last, last_target or None, speed, dt) -> the paced posture, or None: a Dof is paced
QuietPace = Callable[[list[float], list[float], "list[float] | None", list[float], float], "list[float] | None"]
# (values) -> (goals by servo id, the posture they read back as, or None where one must be rounded
# inwards), or None: a tick is clamped
QuietTicks = Callable[[list[float]], "tuple[dict[int, int], list[float] | None] | None"]


def pace_source(v_max: Sequence[float], a_max: Sequence[float], independent: Sequence[bool],
                tolerance: Sequence[float]) -> str:
    """``OnePostureLane._pace`` for a tick where no independent Dof is held back and no driven
    Dof lags its Coupling: each Dof's step from ``_paced``, then the lane's two checks."""
    lines = ["def pace(target, last, last_target, speed, dt):", "    out = list(target)"]
    for i, (v, a, own, tol) in enumerate(zip(v_max, a_max, independent, tolerance)):
        lines += [f"    g = target[{i}]", f"    s = last[{i}]", "    d = g - s"]
        step: list[str] = []  # _paced's step for this Dof
        if v == math.inf and a == math.inf:  # no limit: _paced's shortcut
            step.append("c = d / dt")
        else:
            step.append("w = d / dt")
            if a == math.inf:  # no braking term: the cap is v_max whatever the target's speed (NaN too)
                step.append(f"cap = {constant(v)}")
            else:
                step += [f"h = {constant(a)} * dt / 2",
                         f"cap = (math.sqrt(h * h + 2.0 * {constant(a)} * abs(d)) - h) + "
                         f"(abs(g - last_target[{i}]) / dt if last_target is not None else 0.0)",
                         f"if not cap < {constant(v)}:", f"    cap = {constant(v)}"]
            step += ["c = -cap if -cap > w else w", "if cap < c:", "    c = cap"]
            if a != math.inf:  # the acceleration clip around the last speed (with a = inf it keeps c)
                step += [f"a_dt = {constant(a)} * dt", f"low = speed[{i}] - a_dt",
                         f"high = speed[{i}] + a_dt", "c = low if low > c else c",
                         "if high < c:", "    c = high"]
        step += ["m = c * dt", "p = s + (d if abs(m) > abs(d) else m)",
                 f"if abs(p - g) > {tol!r}:", "    return None"]
        if a != math.inf:
            # A Dof at rest that stays: with no distance and no speed every cap and clip leaves
            # a zero step (or one of a few ulps, which d = 0 discards), so p = s + 0 = s.
            lines += [f"    if d == 0.0 and speed[{i}] == 0.0:", "        p = s", "    else:"]
            lines += ["        " + line for line in step]
        else:
            lines += ["    " + line for line in step]
        if own:  # an independent Dof keeps its paced value; a driven one its Coupling's
            lines.append(f"    out[{i}] = p")
    lines.append("    return out")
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
