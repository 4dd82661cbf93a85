"""Calibration: every actuated Dof of a body mapped to its servo, and the checks that make
that map safe to use (docs/calibration-format.md).

A Dof is actuated when the calibration gives it a servo. Every independent Dof needs a servo
or must be declared passive (moved by nothing, e.g. a free shoulder rotation); Dofs that a
Coupling drives need neither, but may have a servo that shows them (the knee's terminal
rotation on the demonstrator).
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from rigbridge.calibration.map import ServoMap
from rigbridge.errors import CalibrationError
from rigbridge.firmware_profiles import Profile, UnknownModelError, load_profile
from rigbridge.model import Body

COVER_TOLERANCE_TICKS = 0.5  # a range that covers the Dof's to within rounding covers it


@dataclass(frozen=True)
class Calibration:
    """The servo of every actuated Dof of the body named ``body_name``, as measured on bus ``bus``."""

    body_name: str
    servos: tuple[ServoMap, ...]
    passive: tuple[str, ...] = ()
    bus: str = ""
    created: str = ""  # ISO 8601, when the procedure wrote it
    description: str = ""

    def __post_init__(self) -> None:
        object.__setattr__(self, "servos", tuple(self.servos))
        object.__setattr__(self, "passive", tuple(self.passive))

    @property
    def dofs(self) -> tuple[str, ...]:
        return tuple(s.dof for s in self.servos)

    def servo_of(self, dof: str) -> ServoMap:
        for servo in self.servos:
            if servo.dof == dof:
                return servo
        raise CalibrationError(f"the calibration has no servo for Dof {dof!r}", dof=dof)

    @property
    def ids(self) -> tuple[int, ...]:
        return tuple(s.servo_id for s in self.servos)


def profile_of(model: str, *, dof: str | None = None) -> Profile:
    try:
        return load_profile(model)
    except UnknownModelError as e:
        raise CalibrationError(str(e), dof=dof, attribute="model") from None


def check_map(servo: ServoMap, body: Body | None = None) -> None:
    """One servo's map on its own, and against its Dof's range when the body is given."""
    dof, sid = servo.dof, servo.servo_id

    def fail(message: str, attribute: str | None = None) -> CalibrationError:
        return CalibrationError(f"Dof {dof!r} (servo {sid}): {message}", sid, dof, attribute)

    profile = profile_of(servo.model, dof=dof)
    position = profile.position
    if servo.direction not in (1, -1):
        raise fail(f"direction must be 1 or -1, not {servo.direction}", "direction")
    if not (np.isfinite(servo.ratio) and servo.ratio > 0):
        raise fail(f"ratio must be a positive number of servo degrees per Dof unit, not {servo.ratio:g}", "ratio")
    if servo.points:
        _check_curve(servo, fail)
    low, high = servo.range_ticks
    if low > high:
        raise fail(f"range_ticks {low:g} {high:g} runs backwards: a travel from {low:g} up through "
                   f"{position.max_tick} and on from {position.min_tick} crosses the encoder seam; "
                   "turn the horn on its spline so that the whole travel lies on one side of the seam",
                   "range_ticks")
    if low == high:
        raise fail(f"range_ticks {low:g} {high:g} is empty", "range_ticks")
    if low < position.min_tick or high > position.max_tick:
        raise fail(f"range_ticks {low:g}..{high:g} lies outside the {profile.name}'s positions "
                   f"{position.min_tick}..{position.max_tick}", "range_ticks")
    if body is None:
        return
    dof_model = body.dof(dof)
    ends = servo.to_ticks(np.array([dof_model.min, dof_model.max]))
    lo_end, hi_end = float(ends.min()), float(ends.max())
    unit = dof_model.unit
    if lo_end < position.min_tick - COVER_TOLERANCE_TICKS or hi_end > position.max_tick + COVER_TOLERANCE_TICKS:
        raise fail(f"its range {dof_model.min:g}..{dof_model.max:g} {unit} maps to ticks {lo_end:.0f}..{hi_end:.0f}, "
                   f"across the encoder seam ({position.max_tick} -> {position.min_tick}): move reference_ticks "
                   "or turn the horn so the travel lies inside one turn", "reference_ticks")
    if lo_end < low - COVER_TOLERANCE_TICKS or hi_end > high + COVER_TOLERANCE_TICKS:
        raise fail(f"range_ticks {low:g}..{high:g} does not cover its range {dof_model.min:g}..{dof_model.max:g} "
                   f"{unit}, which maps to ticks {lo_end:.1f}..{hi_end:.1f}", "range_ticks")


def curve_culprit(points: tuple[tuple[float, float], ...]) -> int | None:
    """Index (in file order) of the point that breaks a measured curve, None for a sound one.

    The curve is broken at the second of two points with the same value, else at the first
    point (taken in value order) whose ticks do not go on the way the first segment's went.
    A curve of fewer than two points is broken at its only point (None without any).
    """
    if len(points) < 2:
        return 0 if points else None
    seen: set[float] = set()
    for i, (value, _) in enumerate(points):
        if value in seen:
            return i
        seen.add(value)
    order = sorted(range(len(points)), key=lambda i: points[i][0])
    ticks = [points[i][1] for i in order]
    first = np.sign(ticks[1] - ticks[0])
    for k in range(len(ticks) - 1):
        step = np.sign(ticks[k + 1] - ticks[k])
        if step == 0 or step != first:
            return order[k + 1]
    return None


def _check_curve(servo: ServoMap, fail) -> None:
    points = servo.points
    if len(points) < 2:
        raise fail("a measured curve needs at least two points", "points")
    culprit = curve_culprit(points)
    if culprit is not None:
        value, ticks = points[culprit]
        if any(v == value for v, _ in points[:culprit]):
            raise fail(f"two points of the curve have the same value {value:g}", "points")
        ordered = sorted(points)
        k = ordered.index((value, ticks))
        (v0, t0), (v1, t1) = ordered[k - 1], ordered[k]
        before = "rise" if ordered[1][1] > ordered[0][1] else "fall"
        against = f", against the {before} before" if k > 1 else ""
        raise fail(f"the curve is not monotonic: from value {v0:g} to {v1:g} its ticks go {t0:g} -> {t1:g}"
                   f"{against}; ticks must rise (or fall) with the value at every point, or one tick would "
                   "stand for two positions", "points")
    ordered = sorted(points)
    rising = ordered[1][1] > ordered[0][1]
    if (1 if rising else -1) != servo.direction:
        raise fail(f"direction {servo.direction} disagrees with the curve, whose ticks "
                   f"{'rise' if rising else 'fall'} with the value", "direction")


class Problem(NamedTuple):
    """The first thing wrong with a calibration, and which entry of it is at fault."""

    error: CalibrationError
    servo: int | None = None  # index into Calibration.servos
    passive: int | None = None  # index into Calibration.passive


def check_calibration(calibration: Calibration, body: Body) -> None:
    """Everything a calibration must satisfy before a rig uses it; the first problem raises."""
    problem = first_problem(calibration, body)
    if problem is not None:
        raise problem.error


def first_problem(calibration: Calibration, body: Body) -> Problem | None:
    """What ``check_calibration`` raises, with the servo or passive entry it is about."""
    if calibration.body_name and calibration.body_name != body.name:
        return Problem(CalibrationError(f"the calibration is for body {calibration.body_name!r}, not {body.name!r}",
                                        attribute="body"))
    seen_dofs: set[str] = set()
    seen_servos: dict[tuple[str, int], str] = {}
    for i, servo in enumerate(calibration.servos):
        if servo.dof not in body.dof_names:
            return Problem(CalibrationError(f"body {body.name!r} has no Dof {servo.dof!r}; its Dofs are "
                                            + ", ".join(body.dof_names), servo.servo_id, servo.dof, "dof"), i)
        if servo.dof in seen_dofs:
            return Problem(CalibrationError(f"Dof {servo.dof!r} has a second servo ({servo.servo_id})",
                                            servo.servo_id, servo.dof, "dof"), i)
        key = (servo.bus or calibration.bus, servo.servo_id)
        if key in seen_servos:
            return Problem(CalibrationError(f"servo {servo.servo_id} drives two Dofs ({seen_servos[key]!r} and "
                                            f"{servo.dof!r})", servo.servo_id, servo.dof, "id"), i)
        seen_dofs.add(servo.dof)
        seen_servos[key] = servo.dof
        try:
            check_map(servo, body)
        except CalibrationError as e:
            return Problem(e, i)
    seen_passive: set[str] = set()
    for i, name in enumerate(calibration.passive):
        if name not in body.dof_names:
            return Problem(CalibrationError(f"body {body.name!r} has no Dof {name!r}; its Dofs are "
                                            + ", ".join(body.dof_names), dof=name, attribute="passive"), passive=i)
        if name in seen_dofs:
            return Problem(CalibrationError(f"Dof {name!r} has a servo and is declared passive", dof=name,
                                            attribute="passive"), passive=i)
        if name in seen_passive:
            return Problem(CalibrationError(f"Dof {name!r} is declared passive twice", dof=name,
                                            attribute="passive"), passive=i)
        if body.is_driven(name):
            return Problem(CalibrationError(f"Dof {name!r} is driven by a Coupling: it follows its driver and "
                                            "cannot be passive; remove the <passive>", dof=name,
                                            attribute="passive"), passive=i)
        seen_passive.add(name)
    missing = [n for n in independent_dofs(body) if n not in seen_dofs and n not in calibration.passive]
    if missing:
        return Problem(CalibrationError(
            f"Dof {missing[0]!r} of body {body.name!r} has no servo: give it a <servo> or declare it "
            "<passive> (moved by nothing)" + (f"; also missing: {', '.join(missing[1:])}" if missing[1:] else ""),
            dof=missing[0]))
    return None


def independent_dofs(body: Body) -> Iterable[str]:
    return (n for n in body.dof_names if not body.is_driven(n))
