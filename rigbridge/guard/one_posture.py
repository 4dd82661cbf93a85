"""The guard's four stages for one posture, in plain Python floats.

A rig plans one posture per control tick. On rows of six or seven numbers numpy's fixed cost
per call is most of the work, so this lane runs the guard's stages (rigbridge.guard.guard) Dof
by Dof on lists, with the same IEEE operations in the same order, and resolves postures
through the body's compiled plan (``Body.plan``). It shares the guard's state, its audit and
its messages, and leaves to the batch path only what is rare and long: walking a segment that
leaves the envelope. tests/guard/test_one_posture.py holds the two paths to the same goals,
values and interventions, tick for tick.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from functools import partial
from typing import TYPE_CHECKING

import numpy as np

from rigbridge.errors import GuardError, LimitError
from rigbridge.generated import compile_function
from rigbridge.guard.audit import ACCELERATION, CALIBRATED, INFEASIBLE, LIMIT, SERVO_LIMIT, VELOCITY
from rigbridge.guard.command import Command
from rigbridge.guard.tick_source import Paced, QuietPace, QuietTicks, pace_source, paced_source, ticks_source
from rigbridge.guard.tolerances import (
    MAX_PATH_SAMPLES,
    MAX_ROUNDING_STEPS,
    PATH_SAMPLE_STEP,
    PATH_TOLERANCE,
    PLAN_SAMPLES,
)
from rigbridge.model import CurveInput
from rigbridge.model.plan import OnePosture

if TYPE_CHECKING:
    from rigbridge.guard.guard import Guard

Requests = Sequence[float] | np.ndarray
Flags = Sequence[bool] | np.ndarray | None


class OnePostureLane:
    """``Guard.plan`` for one posture: what the guard compiled, as tuples of floats."""

    def __init__(self, guard: Guard):
        body = guard.body
        self.guard = guard
        self.postures = body.plan
        self.names = body.dof_names
        self.independent: list[bool] = guard._independent.tolist()
        self.tolerance: list[float] = guard._noticeable.tolist()
        self.v_max, self.a_max = guard._v_max_list, guard._a_max_list
        self.static_lower: list[float] = guard._static_lower.tolist()
        self.static_upper: list[float] = guard._static_upper.tolist()
        self.has_modifiers = guard._has_modifiers
        # Per servo: its Dof, its map, the calibrated and own tick bounds, the ticks allowed.
        self.servos = [(i, servo, servo.servo_id, *servo.scalar, *guard._tick_bounds[servo.servo_id],
                        *guard._allowed_ticks[servo.servo_id]) for i, servo in guard._maps]
        # A driven Dof's driver and its Coupling's curve, where the Coupling reads the value.
        self.follows = {i: (source, coupling.curve.at) for i, (source, coupling) in guard._coupling_of.items()
                        if coupling.input is CurveInput.VALUE}
        self.driven = frozenset(guard._coupling_of)
        # A quiet tick (nothing paced, clamped or rounded inwards) runs these instead of the
        # stages' loops (rigbridge.guard.tick_source); they give up where a stage would note.
        self.paced: Paced = compile_function(paced_source(self.v_max, self.a_max), "paced", {}, "guard: pacing")
        self.quiet_pace: QuietPace = compile_function(
            pace_source(self.v_max, self.a_max, self.independent, self.tolerance), "pace", {}, "guard: quiet pace")
        names: dict[str, object] = {"within": self.postures.within([i for i, *_ in self.servos])}
        source = ticks_source([(i, servo, low, high, own, lowest, highest)
                               for i, servo, _, _, _, low, high, own, lowest, highest in self.servos],
                              self.static_lower, self.static_upper, self.has_modifiers, names)
        self.quiet_ticks: QuietTicks = compile_function(source, "ticks", names, "guard: quiet ticks")
        self.segment = self.postures.segment(PATH_SAMPLE_STEP, MAX_PATH_SAMPLES, PLAN_SAMPLES)

    def plan(self, requests: Requests, by_param: Flags, t_s: float) -> Command:
        guard = self.guard
        guard._pending = []
        last = guard._last
        if last is None:
            raise RuntimeError("Guard.start(values) must be called before the first step")
        wanted = requests.tolist() if isinstance(requests, np.ndarray) else list(requests)
        flags = by_param.tolist() if isinstance(by_param, np.ndarray) else by_param
        asked = self.postures.resolve(wanted, flags)
        target = self._limit(asked, wanted, flags, t_s, last)
        if target is None:  # no feasible range: stay where we are
            return self._command(last, t_s, asked.values, None, last)
        paced = self.quiet_pace(target, last, guard._last_target, guard._velocity, guard.dt_s)
        if paced is None:
            paced = self._pace(target, t_s, last)
        safe = self._path(paced, t_s, last)
        return self._command(safe, t_s, asked.values, target, last)

    # ---- stage 1: Couplings, Modifiers, clamp or refuse ---------------------------------------

    def _limit(self, asked: OnePosture, requests: list[float], flags: Sequence[bool] | None, t_s: float,
               last: list[float]) -> list[float] | None:
        values, lower, upper = asked.values, asked.lower, asked.upper
        if asked.inside:
            return values
        outside = [i for i, (v, lo, hi) in enumerate(zip(values, lower, upper)) if not lo <= v <= hi]
        guard, names = self.guard, self.names
        for i in outside:
            lo, hi, v = lower[i], upper[i], values[i]
            if v != v:  # NaN is outside every range, and every clamp and pace would keep it
                raise GuardError(guard._not_a_number(names[i]))
            if lo > hi:
                message = f"{names[i]} has no feasible range at this posture (effective min {lo:g} > max {hi:g})"
                if guard.strict:
                    raise LimitError(message)
                guard._note(t_s, names[i], v, last[i], INFEASIBLE, message)
                return None
            if guard.strict:
                which, limit = ("maximum", hi) if v > hi else ("minimum", lo)
                why = guard._why(i, v > hi, values, asked.params, limit)
                raise LimitError(f"{names[i]} = {v:g} {guard.body.dofs[i].unit} is outside its effective range: "
                                 f"{which} {limit:g}{why}")
        clamped = self.postures.resolve(requests, flags, clamp=True)
        given = clamped.values
        for i, (lo, hi) in enumerate(zip(clamped.lower, clamped.upper)) if not clamped.inside else ():
            if not lo <= hi:  # (every clamped value inside: every range is feasible)
                guard._note(t_s, names[i], values[i], last[i], INFEASIBLE,
                            "no feasible range once the Dofs it depends on were clamped")
                return None
        changed = [abs(g - a) > tol for g, a, tol in zip(given, values, self.tolerance)]
        for i, moved in enumerate(changed):
            if not moved or (i in self.driven and self._follows_clamped_driver(i, given, changed)):
                continue
            guard._note(t_s, names[i], values[i], given[i], LIMIT,
                        partial(self._limit_detail, i, values[i] > given[i], given, clamped.params))
        return given

    def _limit_detail(self, i: int, high: bool, given: list[float], params: list[float]) -> str:
        """The words of a clamp, written when they are read (the batch path's ``_limit``'s)."""
        return f"{'max' if high else 'min'} {given[i]:g}{self.guard._why(i, high, given, params, given[i])}"

    def _follows_clamped_driver(self, i: int, given: list[float], changed: list[bool]) -> bool:
        """A driven Dof moved only because its driver was clamped (noted there)."""
        follow = self.follows.get(i)
        if follow is None or not changed[follow[0]]:
            return False
        source, curve_at = follow
        return abs(curve_at(given[source]) - given[i]) <= self.tolerance[i]

    # ---- stage 2: velocity and acceleration -------------------------------------------------

    def _pace(self, target: list[float], t_s: float, last: list[float]) -> list[float]:
        """Independent Dofs first, then the driven ones after their paced drivers (as the
        batch path's ``Guard._pace``)."""
        independent, tolerance, asked = self.independent, self.tolerance, target
        paced, reason = self._paced(target, last)
        moved = [own and abs(p - t) > tol for own, p, t, tol in zip(independent, paced, target, tolerance)]
        if any(moved):
            mixed = [p if own else t for own, p, t in zip(independent, paced, target)]
            target = self.postures.resolve(mixed, None, clamp=True).values
            driven, driven_reason = self._paced(target, last)
            paced = [p if own else d for own, p, d in zip(independent, paced, driven)]
            reason = [r if own else d for r, d, own in zip(reason, driven_reason, independent)]
        held = [not own and abs(p - t) > tol for own, p, t, tol in zip(independent, paced, target, tolerance)]
        guard, names = self.guard, self.names
        for i, (m, h) in enumerate(zip(moved, held)):
            if m or h:
                guard._note(t_s, names[i], asked[i], paced[i], reason[i])
        return [p if own or h else t for own, h, p, t in zip(independent, held, paced, target)]

    def _paced(self, target: list[float], last: list[float]) -> tuple[list[float], list[str]]:
        """Every Dof one tick from ``last`` towards ``target`` within its limits, and which
        limit held it back: ``Guard._paced``'s operations in its order, ``min``/``max`` spelt
        out as the comparisons they make (NaN stays where they keep it), as generated code
        (rigbridge.guard.tick_source.paced_source)."""
        guard = self.guard
        out, by_acceleration = self.paced(target, last, guard._last_target, guard._velocity, guard.dt_s)
        return out, [ACCELERATION if a else VELOCITY for a in by_acceleration]

    # ---- stage 3: the path ------------------------------------------------------------------

    def _path(self, goal: list[float], t_s: float, last: list[float]) -> list[float]:
        if not self.has_modifiers:  # a box of static ranges is convex: every segment stays in
            return goal
        inside = self._short_segment_inside(last, goal)
        if inside:
            return goal
        guard = self.guard
        start, end = np.array(last), np.array(goal)
        if inside is None and guard._segment_inside(start, end):  # a long segment: as a batch
            return goal
        return guard._furthest_inside(start, end, t_s).tolist()

    def _short_segment_inside(self, start: list[float], end: list[float]) -> bool | None:
        """``Guard._segment_inside`` of a short segment, sample by sample (``Guard._samples``'
        fractions and arithmetic); None: too many samples for one posture at a time, or a move
        that is not finite (both go the batch path)."""
        answer = self.segment(start, end, PATH_TOLERANCE)  # the Modifiers' and Couplings' Dofs alone
        if answer is not None:
            return answer
        span = 0.0  # np.max of the moves, initial 0
        moves = [e - s for s, e in zip(start, end)]
        for move in moves:
            move = abs(move)
            if move > span or move != move:
                span = move
        if not span < math.inf:  # numpy's samples of a move that is not finite: the batch path's
            return None
        count = int(min(MAX_PATH_SAMPLES, max(2, math.ceil(span / PATH_SAMPLE_STEP) + 1)))
        if count > PLAN_SAMPLES:
            return None
        inside, final = self.postures.inside, count - 1
        step = 1.0 / final  # np.linspace's fractions: k * step, the last exactly 1
        for k in range(count):
            f = k * step if k < final else 1.0
            if not inside([s + f * m for s, m in zip(start, moves)], PATH_TOLERANCE):
                return False
        return True

    # ---- stage 4: ticks ---------------------------------------------------------------------

    def _command(self, values: list[float], t_s: float, asked: list[float], target: list[float] | None,
                 last: list[float]) -> Command:
        """Ticks, the calibrated and the servo's own clamps, rounding inwards."""
        guard = self.guard
        quiet = self.quiet_ticks(values)
        if quiet is None:  # a clamp to note
            goals, sent = self._ticks(values, t_s)
        else:
            goals, read_back = quiet
            sent = read_back if read_back is not None else self._round_inwards(goals, values)
        dt = guard.dt_s
        velocity = [(v - p) / dt for v, p in zip(values, last)]
        return Command(t_s, goals, np.array(sent), np.array(asked), tuple(guard._pending), guard._version,
                       values, velocity, target)

    def _ticks(self, values: list[float], t_s: float) -> tuple[dict[int, int], list[float]]:
        """The goals, each clamp noted, rounded inwards; and the posture they read back as."""
        guard, names = self.guard, self.names
        goals: dict[int, int] = {}
        for i, _, sid, to_ticks, to_value, low, high, own, lowest, highest in self.servos:
            ticks = to_ticks(values[i])
            bounded = low if low > ticks else ticks  # min(max(ticks, low), high)
            if high < bounded:
                bounded = high
            if abs(bounded - ticks) > 0.5:
                guard._note(t_s, names[i], values[i], to_value(bounded), CALIBRATED,
                            f"ticks {ticks:.1f} outside {low:g}..{high:g}")
            if own is not None:
                owned = min(max(bounded, own[0]), own[1])
                if owned != bounded:
                    guard._note(t_s, names[i], values[i], to_value(owned), SERVO_LIMIT,
                                f"servo {sid}'s limits {own[0]}..{own[1]}")
                bounded = owned
            goal = round(bounded)
            goals[sid] = lowest if goal < lowest else highest if goal > highest else goal
        return goals, self._round_inwards(goals, values)

    def _round_inwards(self, goals: dict[int, int], values: list[float]) -> list[float]:
        """``Guard._round_inwards`` on floats: every goal read back inside, or GuardError."""
        guard = self.guard
        rounds = 0
        while True:
            sent = list(values)
            for i, _, sid, _, to_value, *_ in self.servos:
                sent[i] = to_value(goals[sid])
            lower, upper = self._limits_at(sent, values)
            outside = [(i, servo, sid, lowest, highest) for i, servo, sid, _, _, _, _, _, lowest, highest
                       in self.servos if not lower[i] <= sent[i] <= upper[i]]
            if not outside:
                return sent
            for i, servo, sid, lowest, highest in outside:
                step = guard._inward_tick(servo, goals[sid], 1.0 if sent[i] < lower[i] else -1.0)
                if rounds == MAX_ROUNDING_STEPS or not lowest <= goals[sid] + step <= highest:
                    raise GuardError(guard._unroundable(i, servo, sent[i], lower[i], upper[i], goals[sid]))
                goals[sid] += step
            rounds += 1

    def _limits_at(self, sent: list[float], values: list[float]) -> tuple[list[float], list[float]]:
        if not self.has_modifiers:
            return self.static_lower, self.static_upper
        return self.postures.limits([s if own else v for own, s, v in zip(self.independent, sent, values)])
