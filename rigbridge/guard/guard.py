"""The guard: the only gate between a wanted posture and the servos' Goal Positions.

Every command passes, in this order:

1. Couplings fill the driven Dofs; the Modifiers give the effective limits at the commanded
   posture; each Dof is clamped into them (``strict=False``) or the command is refused with a
   LimitError (``strict=True``).
2. Per-Dof velocity and acceleration limits: a command that would move faster is spread over
   several control ticks (each call to ``step`` is one tick).
3. The path: servos on the time-based profile all reach their goals together, so between two
   commands the joints move along the straight segment. Where Modifiers make the envelope
   non-convex that segment may leave it; the guard then goes only as far as a segment that
   stays inside, sliding along the envelope's edge over the following ticks.
4. Calibration: values become ticks, clamped to the calibrated tick range (second clamp) and
   to the servo's own Min/Max Position Limit (third clamp), rounded towards the inside so the
   goal, read back, lies inside the effective limits too.

Every intervention is counted (``counts``), logged on ``rigbridge.guard`` and kept for the
run's summary (``summary()``).
"""

from __future__ import annotations

import logging
import math
from collections import Counter
from collections.abc import Callable, Mapping

import numpy as np

from rigbridge.calibration import Calibration, ServoMap
from rigbridge.errors import GuardError, LimitError
from rigbridge.guard.audit import ACCELERATION, CALIBRATED, INFEASIBLE, LIMIT, PATH, SERVO_LIMIT, VELOCITY, Intervention
from rigbridge.guard.command import Command
from rigbridge.guard.one_posture import Flags, OnePostureLane, Requests
from rigbridge.guard.tolerances import CHANGED, MAX_PATH_SAMPLES, MAX_ROUNDING_STEPS, PATH_SAMPLE_STEP, PATH_TOLERANCE
from rigbridge.model import Body, CurveInput, Resolved
from rigbridge.model.causes import bound_cause

LOG = logging.getLogger("rigbridge.guard")




def checked_rate_hz(rate_hz: float) -> float:
    """A control rate, or ValueError: above 0 and finite (an infinite rate has no period)."""
    if not (rate_hz > 0 and math.isfinite(rate_hz)):
        raise ValueError(f"rate_hz must be a positive finite number, not {rate_hz}")
    return rate_hz

class Guard:
    """Gate for one body driven through one calibration at ``rate_hz`` control ticks.

    ``velocity_limits``/``acceleration_limits`` override the body file's per-Dof limits
    (units per second, per second squared). ``servo_limits`` maps a servo id to its own
    (Min, Max) Position Limit, as read from the servo.
    """

    def __init__(self, body: Body, calibration: Calibration, *, rate_hz: float, strict: bool = False,
                 velocity_limits: Mapping[str, float] | None = None,
                 acceleration_limits: Mapping[str, float] | None = None,
                 servo_limits: Mapping[int, tuple[int, int]] | None = None, keep: int = 10_000,
                 one_posture: bool = True):
        self.body = body
        self.calibration = calibration
        # One posture at a time in plain floats (rigbridge.guard.one_posture); False: on numpy rows
        # through the batch path, as the property test that holds the two to one semantics does.
        self._plan = body.plan if one_posture else None
        self.dt_s = 0.0
        self._version = 0  # changes with every start, commit and rate: a plan holds for one state
        self.set_rate(rate_hz)
        self.strict = strict
        self.counts: Counter[tuple[str, str]] = Counter()
        self.interventions: list[Intervention] = []
        self._keep = keep  # interventions kept in memory; the counts are complete
        names = body.dof_names
        self._maps = [(body.dof_index(s.dof), s) for s in calibration.servos]
        self._independent = np.array([not body.is_driven(n) for n in names])
        # driven Dof -> its driver: a driven Dof that moves only because its driver was clamped
        # is a consequence of that clamp, not an intervention of its own
        self._coupling_of = {body.dof_index(c.driven): (body.dof_index(c.driver), c) for c in body.couplings}
        self._v_max = self._per_dof("max_velocity_per_s", velocity_limits)
        self._a_max = self._per_dof("max_acceleration_per_s2", acceleration_limits)
        self._v_max_list, self._a_max_list = self._v_max.tolist(), self._a_max.tolist()
        self._tick_bounds: dict[int, tuple[float, float, tuple[int, int] | None]] = {}
        self._allowed_ticks: dict[int, tuple[int, int]] = {}
        for _, servo in self._maps:
            low, high = servo.range_ticks
            own = (servo_limits or {}).get(servo.servo_id)
            self._tick_bounds[servo.servo_id] = (low, high, own)
            self._allowed_ticks[servo.servo_id] = self._allowed_range(servo, own)
        self._has_modifiers = bool(body.modifiers)
        self._static_lower = np.array([d.min for d in body.dofs])
        self._static_upper = np.array([d.max for d in body.dofs])
        # A change smaller than half a tick is rounding, not an intervention worth counting.
        self._noticeable = np.full(len(names), CHANGED)
        for i, servo in self._maps:
            middle = sum(servo.range_ticks) / 2
            self._noticeable[i] = abs(float(servo.to_value(middle + 0.5) - servo.to_value(middle)))
        # The state a tick is planned from, as plain floats per Dof (both paths read it).
        self._last: list[float] | None = None  # values last sent, before rounding
        self._last_target: list[float] | None = None  # the previous tick's limited target
        self._velocity: list[float] = [0.0] * len(names)
        self._pending: list[Intervention] = []  # the interventions of the command being planned
        self._lane = OnePostureLane(self) if one_posture else None

    def set_rate(self, rate_hz: float) -> None:
        """Another control rate: every later ``step`` is one tick of ``1 / rate_hz`` seconds."""
        self.dt_s = 1.0 / checked_rate_hz(rate_hz)
        self._version += 1

    def reached(self, requests: Requests, by_param: Flags = None) -> bool:
        """Whether what was last sent is what the guard will keep sending for this request:
        the command has gone out whole (to within the inward rounding of one tick)."""
        last = self.last
        if last is None:
            return False
        flags = None if by_param is None else np.asarray(by_param, dtype=bool)
        target = self._resolve(np.asarray(requests, dtype=float), clamp=True, by_param=flags).values[0]
        # Rounding inwards may leave a goal up to one tick (twice the step tolerance) short.
        return bool(np.all(~np.isfinite(target) | (np.abs(target - last) <= 2 * self._noticeable + 1e-9)))

    @property
    def last(self) -> np.ndarray | None:
        """Every Dof's value last sent (before rounding to ticks), None before ``start``."""
        return None if self._last is None else np.array(self._last)

    @property
    def _sent_last(self) -> np.ndarray:
        """The values last sent: where the next tick starts from."""
        if self._last is None:
            raise RuntimeError("Guard.start(values) must be called before the first step")
        return np.array(self._last)

    @property
    def step_tolerance(self) -> np.ndarray:
        """Per Dof, the change below which the guard counts a value as unchanged (half a tick)."""
        return self._noticeable

    def _per_dof(self, attribute: str, override: Mapping[str, float] | None) -> np.ndarray:
        limits = np.array([getattr(d, attribute) or np.inf for d in self.body.dofs], dtype=float)
        for name, limit in (override or {}).items():
            if not limit > 0:
                raise LimitError(f"the {attribute} of {name!r} must be positive, not {limit:g}")
            limits[self.body.dof_index(name)] = limit
        return limits

    # ---- the tick ---------------------------------------------------------------------------

    def start(self, values: np.ndarray) -> None:
        """Where the rig is now (every Dof's value), at rest: the first segment starts here."""
        values = np.asarray(values, dtype=float)
        values = np.where(np.isfinite(values), values, self.body.rest_values)  # unmeasured: at rest
        last = self._resolve(values, clamp=True).values[0]
        # A driven Dof's servo may stand away from where its Coupling puts it: start from there.
        measured_driven = ~self._independent & np.isfinite(values)
        self._last = np.where(measured_driven, values, last).tolist()
        self._last_target = None
        self._velocity = [0.0] * len(self._last)
        self._version += 1

    def step(self, requests: Requests, by_param: Flags = None, t_s: float = 0.0) -> Command:
        """One control tick towards the requested posture (values or parameters per Dof):
        planned and committed at once."""
        return self.commit(self.plan(requests, by_param, t_s))

    def plan(self, requests: Requests, by_param: Flags = None, t_s: float = 0.0) -> Command:
        """The next tick's command from the guard's present state, which it leaves as it is; it
        holds only for that state (``is_current``) and takes effect with ``commit``."""
        if self._lane is not None:
            return self._lane.plan(requests, by_param, t_s)
        self._pending = []
        last = self._sent_last
        rows = np.asarray(requests, dtype=float)
        flags = None if by_param is None else np.asarray(by_param, dtype=bool)
        asked = self._resolve(rows, by_param=flags)
        target = self._limit(asked, rows, flags, t_s)
        if target is None:  # no feasible range: stay where we are
            return self._command(last, t_s, asked.values[0], None)
        paced = self._pace(target, t_s)
        safe = self._path(paced, t_s)
        return self._command(safe, t_s, asked.values[0], target)

    @property
    def version(self) -> int:
        """Changes whenever the state a tick is planned from changes (start, commit, rate)."""
        return self._version

    def is_current(self, command: Command) -> bool:
        """Whether ``command`` was planned from the guard's present state."""
        return command.planned_from == self._version

    def commit(self, command: Command) -> Command:
        """The command is being sent: it becomes the state the next tick starts from, and its
        interventions are counted. Refuses a command planned from another state."""
        if not self.is_current(command) or command.next_last is None or command.next_velocity is None:
            raise RuntimeError("this command was not planned from the guard's present state: plan it again")
        self._last, self._velocity = command.next_last, command.next_velocity
        if command.next_target is not None:  # None: no feasible range, the previous target stays
            self._last_target = command.next_target
        self._version += 1
        for event in command.notes:
            self._count(event)
        return command

    def _resolve(self, values: np.ndarray, clamp: bool = False, by_param: np.ndarray | None = None) -> Resolved:
        if self._plan is None or (values.ndim == 2 and values.shape[0] != 1):
            return self.body.resolve(np.atleast_2d(values), by_param, clamp=clamp)
        one = self._plan.resolve(values.ravel().tolist(), None if by_param is None else by_param.tolist(), clamp)
        return Resolved(np.array((one.values,)), np.array((one.params,)), np.array((one.lower,)),
                        np.array((one.upper,)))

    def _limit(self, asked: Resolved, requests: np.ndarray, by_param: np.ndarray | None,
               t_s: float) -> np.ndarray | None:
        """Stage 1: Couplings and the Modifiers' effective limits, clamp or refuse."""
        if bool(asked.within_limits[0].all()):
            return asked.values[0]
        names = self.body.dof_names
        for i in np.flatnonzero(~asked.within_limits[0]).tolist():
            lo, hi, v = asked.lower[0, i], asked.upper[0, i], asked.values[0, i]
            if v != v:  # NaN is outside every range, and every clamp and pace would keep it
                raise GuardError(self._not_a_number(names[i]))
            if lo > hi:
                message = f"{names[i]} has no feasible range at this posture (effective min {lo:g} > max {hi:g})"
                if self.strict:
                    raise LimitError(message)
                self._note(t_s, names[i], v, self._sent_last[i], INFEASIBLE, message)
                return None
            if self.strict:
                which, limit = ("maximum", hi) if v > hi else ("minimum", lo)
                why = self._why(i, v > hi, asked.values[0].tolist(), asked.params[0].tolist(), limit)
                raise LimitError(f"{names[i]} = {v:g} {self.body.dofs[i].unit} is outside its effective range: "
                                 f"{which} {limit:g}{why}")
        clamped = self._resolve(requests, clamp=True, by_param=by_param)
        if not bool(clamped.feasible[0].all()):
            i = int(np.flatnonzero(~clamped.feasible[0])[0])
            self._note(t_s, names[i], asked.values[0, i], self._sent_last[i], INFEASIBLE,
                       "no feasible range once the Dofs it depends on were clamped")
            return None
        changed = np.abs(clamped.values[0] - asked.values[0]) > self._noticeable
        for i in np.flatnonzero(changed).tolist():
            if i in self._coupling_of and self._follows_clamped_driver(i, clamped, changed):
                continue
            high = asked.values[0, i] > clamped.values[0, i]
            why = self._why(i, high, clamped.values[0].tolist(), clamped.params[0].tolist(), clamped.values[0, i])
            self._note(t_s, names[i], asked.values[0, i], clamped.values[0, i], LIMIT,
                       f"{'max' if high else 'min'} {clamped.values[0, i]:g}{why}")
        return clamped.values[0]

    def _follows_clamped_driver(self, i: int, clamped: Resolved, changed: np.ndarray) -> bool:
        """A driven Dof that moved only because its driver was clamped (noted there), its own
        Coupling's value at the clamped driver inside its limits."""
        source, coupling = self._coupling_of[i]
        if not changed[source] or coupling.input is not CurveInput.VALUE:
            return False
        return abs(float(coupling.curve(clamped.values[0, source])) - clamped.values[0, i]) <= self._noticeable[i]

    def _why(self, i: int, upper: bool, values: list[float], params: list[float], limit: float) -> str:
        """What set this end of Dof i's range, at the posture of ``values`` and ``params``, when
        a Modifier did (for messages): which, and what it read (rigbridge.model.causes)."""
        cause = bound_cause(self.body, i, upper, values, params, float(limit))
        return f" ({cause.phrase()})" if cause.is_modifier else ""

    def _pace(self, target: np.ndarray, t_s: float) -> np.ndarray:
        """Stage 2: velocity and acceleration limits, per Dof and per tick.

        Independent Dofs first; then the driven Dofs follow their paced drivers through the
        Couplings, each held to its own limits too (which matters when a run starts with a
        servo away from where its Coupling puts it).
        """
        independent, asked = self._independent, target
        paced, reason = self._paced(target)
        moved = independent & (np.abs(paced - target) > self._noticeable)
        if moved.any():
            target = self._resolve(np.where(independent, paced, target), clamp=True).values[0]
            driven, driven_reason = self._paced(target)
            paced = np.where(independent, paced, driven)
            reason = [r if own else d for r, d, own in zip(reason, driven_reason, independent)]
        held = ~independent & (np.abs(paced - target) > self._noticeable)
        names = self.body.dof_names
        for i in np.flatnonzero(moved | held).tolist():
            self._note(t_s, names[i], asked[i], paced[i], reason[i])
        return np.where(independent | held, paced, target)

    def _paced(self, target: np.ndarray) -> tuple[np.ndarray, list[str]]:
        """Every Dof one tick from ``last`` towards ``target`` within its limits, and, per Dof,
        which limit held it back."""
        dt, last = self.dt_s, self._sent_last
        v_max, a_max = self._v_max, self._a_max
        wanted = (target - last) / dt
        # Braking: no faster than a speed from which the Dof can still stop at the target, when
        # the target stands still; a moving target may be followed at its own speed on top.
        target_speed = np.abs(target - np.array(self._last_target)) / dt if self._last_target is not None else 0.0
        with np.errstate(invalid="ignore"):  # inf * 0 where a Dof has no acceleration limit
            # v dt / 2 + v^2 / 2a <= distance: the stopping distance when speed falls by a dt a tick.
            half = a_max * dt / 2
            stoppable = np.where(np.isfinite(a_max), np.sqrt(half**2 + 2.0 * a_max * np.abs(target - last)) - half,
                                 np.inf)
        cap = np.minimum(v_max, stoppable + target_speed)
        capped = np.clip(wanted, -cap, cap)
        speed = np.array(self._velocity)
        velocity = np.clip(capped, speed - a_max * dt, speed + a_max * dt)  # inf stays inf
        step = np.where(np.abs(velocity * dt) > np.abs(target - last), target - last, velocity * dt)
        reason = [VELOCITY if abs(c - v) <= CHANGED else ACCELERATION for c, v in zip(capped, velocity)]
        return last + step, reason

    def _path(self, goal: np.ndarray, t_s: float) -> np.ndarray:
        """Stage 3: go only as far along last -> goal as a straight segment stays inside."""
        if not self._has_modifiers:  # a box of static ranges is convex: every segment stays in
            return goal
        last = self._sent_last
        if self._segment_inside(last, goal):
            return goal
        return self._furthest_inside(last, goal, t_s)

    def _furthest_inside(self, last: np.ndarray, goal: np.ndarray, t_s: float) -> np.ndarray:
        """The furthest point towards ``goal`` that a straight move from ``last`` reaches
        inside the envelope (both paths: a segment that leaves is rare, and long)."""
        # Walk the segment's samples, each clamped into the envelope, and take the furthest one
        # that a straight move from ``last`` reaches without leaving.
        samples = self._samples(last, goal)
        clamped = self._resolve(samples, clamp=True).values
        lo, hi, best = 0, len(clamped) - 1, None
        while lo <= hi:
            mid = (lo + hi) // 2
            if np.all(np.isfinite(clamped[mid])) and self._segment_inside(last, clamped[mid]):
                best, lo = mid, mid + 1
            else:
                hi = mid - 1
        safe = last if best is None else clamped[best]
        names = self.body.dof_names
        for i in np.flatnonzero(np.abs(safe - goal) > self._noticeable).tolist():
            self._note(t_s, names[i], goal[i], safe[i], PATH, "the straight move would leave the envelope")
        return safe

    def _samples(self, start: np.ndarray, end: np.ndarray) -> np.ndarray:
        span = float(np.max(np.abs(end - start), initial=0.0))
        count = int(min(MAX_PATH_SAMPLES, max(2, np.ceil(span / PATH_SAMPLE_STEP) + 1)))
        fractions = np.linspace(0.0, 1.0, count)[:, None]
        return start + fractions * (end - start)

    def _segment_inside(self, start: np.ndarray, end: np.ndarray) -> bool:
        samples = self._samples(start, end)
        resolved = self._resolve(samples)
        values = resolved.values
        return bool(np.all((values >= resolved.lower - PATH_TOLERANCE) & (values <= resolved.upper + PATH_TOLERANCE)))


    # ---- ticks ------------------------------------------------------------------------------

    def _command(self, values: np.ndarray, t_s: float, asked: np.ndarray, target: np.ndarray | None) -> Command:
        """Stage 4: ticks, the calibrated and the servo's own clamps, rounding inwards."""
        goals: dict[int, int] = {}
        names = self.body.dof_names
        for i, servo in self._maps:
            ticks = float(servo.to_ticks(values[i]))
            low, high, own = self._tick_bounds[servo.servo_id]
            bounded = min(max(ticks, low), high)
            if abs(bounded - ticks) > 0.5:
                self._note(t_s, names[i], values[i], float(servo.to_value(bounded)), CALIBRATED,
                           f"ticks {ticks:.1f} outside {low:g}..{high:g}")
            if own is not None:
                owned = min(max(bounded, own[0]), own[1])
                if owned != bounded:
                    self._note(t_s, names[i], values[i], float(servo.to_value(owned)), SERVO_LIMIT,
                               f"servo {servo.servo_id}'s limits {own[0]}..{own[1]}")
                bounded = owned
            lowest, highest = self._allowed_ticks[servo.servo_id]
            goals[servo.servo_id] = min(max(round(bounded), lowest), highest)
        sent = self._round_inwards(goals, values)
        # The next tick starts from the value before rounding: starting from the rounded one
        # would lose a fraction of a tick every tick and run slow.
        previous = self.last
        velocity = (values - previous) / self.dt_s if previous is not None else np.zeros_like(values)
        return Command(t_s, goals, sent, asked, tuple(self._pending), self._version, values.tolist(),
                       velocity.tolist(), None if target is None else target.tolist())

    @staticmethod
    def _not_a_number(dof: str) -> str:
        return f"{dof}: the value asked for is not a number (NaN): nothing is sent"

    def _allowed_range(self, servo: ServoMap, own: tuple[int, int] | None) -> tuple[int, int]:
        """The whole ticks a goal of this servo may take: inside the calibrated range and the
        servo's own limits. None at all is a calibration that cannot be driven."""
        low, high = servo.range_ticks
        lowest, highest = math.ceil(low), math.floor(high)
        if own is not None:
            lowest, highest = max(lowest, own[0]), min(highest, own[1])
        if lowest > highest:
            raise GuardError(f"servo {servo.servo_id} ({servo.dof}): no whole tick lies inside both its calibrated "
                             f"range {low:g}..{high:g} and its own limits {own}: nothing can be sent to it")
        return lowest, highest

    def _round_inwards(self, goals: dict[int, int], values: np.ndarray) -> np.ndarray:
        """Move goals a tick at a time towards the inside until every goal, read back through
        the calibration, lies inside the effective limits at the posture they make; return that
        posture, computed from the final ticks. When no tick inside the allowed range does it,
        raise GuardError: nothing is sent that the guard has not read back inside."""
        for rounds in range(MAX_ROUNDING_STEPS + 1):
            sent = self._read_back(goals, values)
            lower, upper = self._limits_at(sent, values)
            outside = [(i, s) for i, s in self._maps if not lower[i] <= sent[i] <= upper[i]]
            if not outside:
                return sent
            for i, servo in outside:
                sid = servo.servo_id
                wanted = 1.0 if sent[i] < lower[i] else -1.0  # which way the Dof's value must go
                step = self._inward_tick(servo, goals[sid], wanted)
                lowest, highest = self._allowed_ticks[sid]
                if rounds == MAX_ROUNDING_STEPS or not lowest <= goals[sid] + step <= highest:
                    raise GuardError(self._unroundable(i, servo, sent[i], lower[i], upper[i], goals[sid]))
                goals[sid] += step
        raise AssertionError("unreachable: the last round returns or raises")

    def _read_back(self, goals: Mapping[int, int], values: np.ndarray) -> np.ndarray:
        """The posture the goals stand for: each servo's Dof as its ticks read back."""
        sent = values.copy()
        for i, servo in self._maps:
            sent[i] = float(servo.to_value(goals[servo.servo_id]))
        return sent

    def _limits_at(self, sent: np.ndarray, values: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Every Dof's effective (lower, upper) limit at the posture the goals make."""
        if not self._has_modifiers:  # no Modifier: every range is the static one
            return self._static_lower, self._static_upper
        resolved = self._resolve(np.where(self._independent, sent, values))
        return resolved.lower[0], resolved.upper[0]

    @staticmethod
    def _inward_tick(servo: ServoMap, goal: int, wanted: float) -> int:
        """+1 or -1: the tick step that moves the Dof's value the ``wanted`` way (a measured
        curve may fall where the declared direction says it rises)."""
        slope = float(servo.to_value(goal + 1)) - float(servo.to_value(goal))
        return 1 if slope * wanted > 0 else -1

    def _unroundable(self, i: int, servo: ServoMap, value: float, lower: float, upper: float, goal: int) -> str:
        name = self.body.dof_names[i]
        unit = self.body.dofs[i].unit
        lowest, highest = self._allowed_ticks[servo.servo_id]
        return (f"servo {servo.servo_id} ({name}): no Goal Position in ticks {lowest}..{highest} reads back inside "
                f"{name}'s effective range {lower:g}..{upper:g} {unit} (tick {goal} reads {value:g}): the "
                "calibration is too coarse or too narrow for this range; nothing was sent")

    # ---- audit ------------------------------------------------------------------------------

    def _note(self, t_s: float, dof: str, asked: float, given: float, reason: str,
              detail: str | Callable[[], str] = "") -> None:
        """An intervention of the command being planned (counted when it is committed)."""
        self._pending.append(Intervention(t_s, dof, float(asked), float(given), reason, detail))

    def _count(self, event: Intervention) -> None:
        self.counts[(event.dof, event.reason)] += 1
        if len(self.interventions) < self._keep:
            self.interventions.append(event)
        LOG.debug("%s", event)

    def clear_audit(self) -> None:
        """Forget the interventions so far (counts and kept events), e.g. after a lead-in."""
        self.counts.clear()
        self.interventions.clear()

    def summary(self) -> list[str]:
        """One line per Dof and reason: how often, and the largest change the guard made."""
        largest: dict[tuple[str, str], float] = {}
        for e in self.interventions:
            key = (e.dof, e.reason)
            largest[key] = max(largest.get(key, 0.0), abs(e.asked - e.given))
        lines = []
        for (dof, reason), count in sorted(self.counts.items()):
            unit = self.body.dof(dof).unit
            biggest = largest.get((dof, reason))
            most = f", by up to {biggest:.2f} {unit}" if biggest is not None else ""
            lines.append(f"{dof}: {reason}, {count} tick{'s' if count != 1 else ''}{most}")
        return lines
