"""PosturePlan: one posture in plain Python, agreeing with Body.resolve's row everywhere.

The batch path is the reference. Postures are drawn far outside the limits, exactly at and one
float beside every static edge, every curve knot and every effective edge the Modifiers make,
by value and by parameter, with and without clamping; on the bundled knee (spline and linear
Couplings), arm (the Figure 8 Modifier), skeleton, and on random bodies whose Modifiers and
Couplings chain in a random order. And every curve's scalar ``at`` equals its numpy call.
"""

from __future__ import annotations

import math
from functools import cache

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from rigbridge import data
from rigbridge.errors import PostureError
from rigbridge.formats import load_body
from rigbridge.generated import compile_function
from rigbridge.model import (
    Body,
    Constant,
    Coupling,
    Curve,
    Curve3,
    Dof,
    Joint,
    Linear,
    Modifier,
    PiecewiseLinear,
    Polynomial,
    PosturePlan,
    SimmSpline,
)
from rigbridge.model.curves import _KnotCurve

BUNDLED = ("knee", "arm", "skeleton")
TOLERANCE = 1e-9


@cache
def bundled(name: str) -> Body:
    return load_body(data.path(name))


# ---- curves -------------------------------------------------------------------------------

finite = st.floats(-1e3, 1e3, allow_nan=False)
knots = (st.lists(finite, min_size=2, max_size=9, unique=True).map(sorted)
         .filter(lambda xs: min(np.diff(xs)) > 1e-3))


@st.composite
def knot_curves(draw: st.DrawFn, kind: type[_KnotCurve]) -> _KnotCurve:
    xs = draw(knots)
    ys = draw(st.lists(finite, min_size=len(xs), max_size=len(xs)))
    return kind(tuple(xs), tuple(ys))


curves: st.SearchStrategy[Curve] = st.one_of(
    st.builds(Constant, finite),
    st.builds(Linear, finite, finite),
    st.builds(Polynomial, st.lists(st.floats(-10, 10), min_size=1, max_size=6).map(tuple)),
    knot_curves(PiecewiseLinear),
    knot_curves(SimmSpline),
)


def probes(curve: Curve) -> list[float]:
    """Inputs where a scalar evaluation could part from the vector one: every knot and the
    floats beside it, far outside on both sides, and the non-finite inputs."""
    points = [0.0, -1e6, 1e6, math.inf, -math.inf, math.nan]
    for x in getattr(curve, "x", ()):
        points += [x, math.nextafter(x, -math.inf), math.nextafter(x, math.inf), x - 1e-9, x + 1e-9]
    return points


def assert_same(scalar: list[float], vector: np.ndarray, rtol: float) -> None:
    np.testing.assert_allclose(np.array(scalar, dtype=float), vector, rtol=rtol, atol=0, equal_nan=True)


@settings(max_examples=300)
@given(curves, st.lists(st.floats(allow_nan=False, allow_infinity=False, width=64), max_size=20))
def test_at_equals_call_for_every_curve_kind(curve, inputs):
    xs = probes(curve) + inputs
    with np.errstate(all="ignore"):  # NaN and infinity are probed on purpose
        vector = np.asarray(curve(np.array(xs)), dtype=float)
    scalar = [curve.at(x) for x in xs]
    assert all(type(y) is float for y in scalar)
    assert_same(scalar, vector, rtol=1e-12)


@settings(max_examples=300)
@given(curves, st.lists(st.floats(allow_nan=False, allow_infinity=False, width=64), max_size=20))
def test_a_curves_written_out_lines_are_its_at(curve, inputs):
    """Generated code evaluates a curve through ``at_source`` where the curve writes one: the
    same floats as ``at``, bit for bit (NaN for NaN)."""
    names: dict[str, object] = {}
    lines = curve.at_source("x", "y", names, "c")
    if lines is None:
        return  # generated code calls ``at``
    at = compile_function("def at(x):\n" + "".join(f"    {line}\n" for line in lines) + "    return y\n",
                          "at", names, "a curve's lines")
    for x in probes(curve) + inputs:
        mine, theirs = at(x), curve.at(x)
        assert mine == theirs or (mine != mine and theirs != theirs), (x, mine, theirs)


def test_at_covers_every_curve_class_of_the_model():
    kinds = {Constant, Linear, Polynomial, PiecewiseLinear, SimmSpline}
    concrete = {c for c in _subclasses(Curve) if not c.__name__.startswith("_")}
    assert concrete == kinds
    assert all("at" in vars(kind) for kind in kinds)  # each its own, not the numpy fallback


def _subclasses(cls: type) -> set[type]:
    direct = set(cls.__subclasses__())
    return direct.union(*(_subclasses(c) for c in direct))


@given(curves, curves, curves, st.floats(-1e4, 1e4))
def test_curve3_at_is_its_call(x, y, z, s):
    path = Curve3(x, y, z)
    assert_same(list(path.at(s)), path(s), rtol=1e-12)


# ---- postures -----------------------------------------------------------------------------


def edges_of(body: Body, i: int) -> list[float]:
    """The static edges and rest of Dof i, and the knots of every curve that reads it."""
    dof = body.dofs[i]
    points = [dof.min, dof.max, dof.rest, 0.0, 1.0]
    name = body.dof_names[i]
    readers = [c.curve for c in body.couplings if c.driver == name]
    for m in body.modifiers:
        if m.influencer == name:
            readers += [curve for curve in (m.min_curve, m.max_curve) if curve is not None]
    for curve in readers:
        points += list(getattr(curve, "x", ()))  # knots, where a curve has them
    return points


def near(points: list[float]) -> st.SearchStrategy[float]:
    """At one of ``points``, the next float either side of it, or 1e-9 either side."""
    beside = [
        lambda p: p,
        lambda p: math.nextafter(p, -math.inf),
        lambda p: math.nextafter(p, math.inf),
        lambda p: p - 1e-9,
        lambda p: p + 1e-9,
    ]
    return st.builds(lambda point, move: move(point), st.sampled_from(points), st.sampled_from(beside))


def request_for(body: Body, i: int) -> st.SearchStrategy[float]:
    return st.one_of(
        st.floats(-1e4, 1e4),  # far outside the limits, by value and by parameter alike
        st.floats(-0.5, 1.5),  # parameters around 0..1
        near(edges_of(body, i)),
        st.sampled_from([math.nan, math.inf, -math.inf]),
    )


@st.composite
def postures(draw: st.DrawFn, body: Body) -> tuple[list[float], list[bool], bool]:
    n = len(body.dof_names)
    requests = [draw(request_for(body, i)) for i in range(n)]
    by_param = draw(st.lists(st.booleans(), min_size=n, max_size=n))
    clamp = draw(st.booleans())
    # Half the time, move some requests onto (or beside) the effective edges that this very
    # posture's Modifiers give: the edges a guard clamps against.
    if draw(st.booleans()):
        with np.errstate(all="ignore"):
            resolved = body.resolve(np.array([requests]), np.array(by_param), clamp=clamp)
        for i in draw(st.sets(st.integers(0, n - 1), max_size=n)):
            edges = [float(resolved.lower[0, i]), float(resolved.upper[0, i])]
            requests[i] = draw(near([e for e in edges if math.isfinite(e)] or [0.0]))
            by_param[i] = False
    return requests, by_param, clamp


def assert_plan_agrees(body: Body, requests: list[float], by_param: list[bool], clamp: bool) -> None:
    with np.errstate(all="ignore"):
        batch = body.resolve(np.array([requests]), np.array(by_param), clamp=clamp)
    one = body.plan.resolve(requests, by_param, clamp=clamp)
    for field in ("values", "params", "lower", "upper"):
        mine = getattr(one, field)
        assert type(mine) is list and all(type(v) is float for v in mine)
        np.testing.assert_allclose(mine, getattr(batch, field)[0], rtol=TOLERANCE, atol=TOLERANCE,
                                   equal_nan=True, err_msg=field)
    n = len(body.dof_names)
    assert [one.feasible(i) for i in range(n)] == batch.feasible[0].tolist()
    assert [one.within_limits(i) for i in range(n)] == batch.within_limits[0].tolist()
    assert one.all_feasible() == bool(batch.feasible.all())
    assert one.all_within() == one.inside == bool(batch.within_limits.all())
    # The guard's shortcuts on values: the limits alone, and inside-by-a-tolerance with an early stop.
    with np.errstate(all="ignore"):
        by_value = body.resolve(np.array([requests]))
    lower, upper = body.plan.limits(requests)
    np.testing.assert_array_equal(lower, by_value.lower[0])
    np.testing.assert_array_equal(upper, by_value.upper[0])
    np.testing.assert_array_equal(body.plan.values(requests), by_value.values[0])  # the rig's measured posture
    for dofs in (range(n), range(0, n, 2)):  # the guard's check of rounded goals: these Dofs' own numbers
        expected = all(lower[i] <= requests[i] <= upper[i] for i in dofs)
        assert body.plan.within(dofs)(requests) == expected
    for tolerance in (0.0, 0.05):
        values, lower, upper = by_value.values, by_value.lower - tolerance, by_value.upper + tolerance
        assert body.plan.inside(requests, tolerance) == bool(np.all((values >= lower) & (values <= upper)))


@pytest.mark.parametrize("name", BUNDLED)
@settings(max_examples=200, deadline=None)
@given(draw=st.data())
def test_plan_resolves_bundled_bodies_as_the_batch_does(name, draw):
    body = bundled(name)
    requests, by_param, clamp = draw.draw(postures(body))
    assert_plan_agrees(body, requests, by_param, clamp)


@pytest.mark.parametrize("name", BUNDLED)
@settings(deadline=None)
@given(draw=st.data())
def test_plan_by_value_default_is_the_batch_default(name, draw):
    body = bundled(name)
    requests, _by_param, clamp = draw.draw(postures(body))
    with np.errstate(all="ignore"):
        batch = body.resolve(np.array([requests]), clamp=clamp)
    one = body.plan.resolve(requests, clamp=clamp)
    np.testing.assert_allclose(one.values, batch.values[0], rtol=TOLERANCE, atol=TOLERANCE, equal_nan=True)
    np.testing.assert_allclose(one.params, batch.params[0], rtol=TOLERANCE, atol=TOLERANCE, equal_nan=True)


@st.composite
def random_bodies(draw: st.DrawFn) -> Body:
    """A chain of one-Dof joints whose Modifiers and Couplings follow a random order of the
    Dofs (so they never form a cycle), any Dof able to carry both, ranges a point sometimes."""
    n = draw(st.integers(1, 6))
    joints = [Joint("root", "fixed")]
    for k in range(n):
        low = draw(st.floats(-200, 200))
        high = low + draw(st.one_of(st.just(0.0), st.floats(0, 300)))
        joints.append(Joint(f"j{k}", "uniaxial", (Dof("d", "rotation", (0, 0, 1), low, high),),
                            parent=joints[-1].name))
    names = [f"j{k}.d" for k in range(n)]
    rank = draw(st.permutations(names))
    modifiers, couplings = [], []
    for later in range(1, n):
        for earlier in range(later):
            source, target = rank[earlier], rank[later]
            if draw(st.integers(0, 2)) == 0:
                bounds = draw(st.sampled_from([(True, False), (False, True), (True, True)]))
                min_curve, max_curve = (draw(curves) if wanted else None for wanted in bounds)
                modifiers.append(Modifier(target, source, draw(st.sampled_from(["param", "value"])),
                                          min_curve, max_curve))
        if draw(st.integers(0, 2)) == 0:
            source = rank[draw(st.integers(0, later - 1))]
            couplings.append(Coupling(rank[later], source, draw(curves), draw(st.sampled_from(["param", "value"]))))
    return Body("random", tuple(joints), tuple(modifiers), tuple(couplings))


@settings(max_examples=300, deadline=None)
@given(draw=st.data())
def test_plan_resolves_random_bodies_as_the_batch_does(draw):
    body = draw.draw(random_bodies())
    requests, by_param, clamp = draw.draw(postures(body))
    assert_plan_agrees(body, requests, by_param, clamp)


@st.composite
def segments(draw: st.DrawFn, body: Body) -> tuple[list[float], list[float]]:
    """Two postures, or half the time a posture and a move of up to 3 units a Dof from it (a
    guard's tick, often across an edge it was drawn next to, often short enough to answer)."""
    start, _, _ = draw(postures(body))
    if draw(st.booleans()):  # from inside the limits where there are any, by up to 3 units a Dof
        clamped = body.plan.resolve(start, clamp=True).values
        start = [c if math.isfinite(c) else s for c, s in zip(clamped, start)]
        return start, [s + draw(st.floats(-3.0, 3.0)) for s in start]
    end, _, _ = draw(postures(body))
    return start, end


SAMPLE_STEP, MOST_SAMPLES, AT_ONCE = 0.25, 64, 8  # the guard's (rigbridge.guard.tolerances)


def assert_segment_agrees(body: Body, start: list[float], end: list[float]) -> bool:
    """``segment`` against every sample of the move resolved as a batch (the batch guard's
    ``_samples`` and ``_segment_inside``), where it answers; whether it answered."""
    with np.errstate(all="ignore"):
        moves = np.array(end) - np.array(start)
        span = float(np.max(np.abs(moves), initial=0.0))
        count = int(min(MOST_SAMPLES, max(2, np.ceil(span / SAMPLE_STEP) + 1)))
        samples = np.array(start) + np.linspace(0.0, 1.0, count)[:, None] * moves
        batch = body.resolve(samples)
    answered = False
    for tolerance in (0.0, 0.05):
        answer = body.plan.segment(SAMPLE_STEP, MOST_SAMPLES, AT_ONCE)(start, end, tolerance)
        if answer is None:
            continue
        assert count <= AT_ONCE and tolerance > 0
        expected = bool(np.all((batch.values >= batch.lower - tolerance) & (batch.values <= batch.upper + tolerance)))
        assert answer == expected
        answered = True
    return answered


@pytest.mark.parametrize("name", BUNDLED)
@settings(max_examples=100, deadline=None)
@given(draw=st.data())
def test_a_segment_is_inside_as_its_samples_are_in_a_batch(name, draw):
    body = bundled(name)
    start, end = draw.draw(segments(body))
    assert_segment_agrees(body, start, end)


@settings(max_examples=150, deadline=None)
@given(draw=st.data())
def test_a_segment_of_a_random_body_is_inside_as_its_samples_are(draw):
    body = draw.draw(random_bodies())
    start, end = draw.draw(segments(body))
    assert_segment_agrees(body, start, end)


def test_the_segment_shortcut_answers_short_moves_inside_the_boxes(arm, knee):
    """Where it answers is where the guard lives: a short move from inside the limits."""
    for body in (arm, knee):
        rest = body.plan.resolve(body.rest_values.tolist(), clamp=True).values
        assert assert_segment_agrees(body, rest, [v + 0.3 for v in rest])


# ---- the plan itself ----------------------------------------------------------------------


def test_body_plan_is_built_once(knee):
    assert isinstance(knee.plan, PosturePlan)
    assert knee.plan is knee.plan
    assert knee.plan.dof_names == knee.dof_names


def test_driven_dofs_ignore_their_request(knee):
    rest = knee.rest_values.tolist()
    driven = [i for i, name in enumerate(knee.dof_names) if knee.is_driven(name)]
    moved = [1e6 if i in driven else v for i, v in enumerate(rest)]
    assert knee.plan.resolve(moved).values == knee.plan.resolve(rest).values


def test_a_parameter_over_an_empty_range_is_nan_and_infeasible(arm):
    # Bounds that cross leave wrist abduction no range at all.
    wrist = arm.dof_index("wrist.abduction")
    body = Body("closed", arm.joints, (Modifier("wrist.abduction", "wrist.flexion", "param",
                                                Constant(10.0), Constant(-10.0)),))
    requests = body.rest_values.tolist()
    by_param = [i == wrist for i in range(len(requests))]
    one = body.plan.resolve(requests, by_param)
    assert math.isnan(one.values[wrist]) and one.params[wrist] == 0.0
    assert not one.feasible(wrist) and not one.all_feasible() and not one.all_within()
    assert (one.lower[wrist], one.upper[wrist]) == (10.0, -10.0)


def test_a_request_of_the_wrong_length_is_a_posture_error(arm):
    with pytest.raises(PostureError, match="7 Dofs; got 6 requests"):
        arm.plan.resolve([0.0] * 6)
    with pytest.raises(PostureError, match="2 by_param flags"):
        arm.plan.resolve([0.0] * 7, [True, False])
