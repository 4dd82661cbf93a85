"""The compiled forward kinematics (model/kinematics.py) against the 4x4 products.

The reference is the implementation the plan replaced: every joint's LIM from ``joint_lims``
(placement . Dof LIMs, each a 4x4 product) composed from the root. Postures are drawn resolved
from random parameters (within every effective range) and far outside the static ranges, on
the bundled knee (its sliding curves read beyond their knots too), arm and skeleton, and on a
small body with what those lack: Dof placements, a sliding curve read by parameter, a fixed
joint between moving ones and a fixed chain at the root.
"""

from __future__ import annotations

from functools import cache

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from rigbridge import data
from rigbridge.formats import load_body
from rigbridge.model import Body, Curve3, Dof, Joint, Linear, Polynomial
from rigbridge.model.dof import CurveInput, SlidingCurve
from rigbridge.model.kinematics import CHUNK

TOLERANCE = 1e-9  # mm and rotation entries


def odd_body() -> Body:
    slide = SlidingCurve(Curve3(Linear(3.0, 1.0), Polynomial((-2.0, 0.5, 4.0)), Linear(-1.5)), CurveInput.PARAM)
    return Body("odd", (
        Joint("world", "fixed", translation_mm=(5.0, 900.0, -2.0), rotation_deg=(0.0, 30.0, 0.0)),
        Joint("base", "fixed", parent="world", translation_mm=(1.0, 2.0, 3.0), rotation_deg=(10.0, 0.0, 0.0)),
        Joint("hip", "polyaxial", parent="base", rotation_deg=(0.0, 0.0, 15.0), dofs=(
            Dof("flexion", "rotation", (0, 0, 1), -90, 120, sliding=slide),
            Dof("tilt", "rotation", (0.6, 0.0, 0.8), -40, 40, translation_mm=(0.0, -4.0, 2.0)),
            Dof("twist", "rotation", (0, -1, 0), -45, 45, rotation_deg=(20.0, -5.0, 0.0)),
        )),
        Joint("plate", "fixed", parent="hip", translation_mm=(0.0, -300.0, 0.0), rotation_deg=(0.0, 0.0, -7.0)),
        Joint("slider", "plane", parent="plate", dofs=(
            Dof("along", "translation", (1, 1, 0), -20, 20, translation_mm=(2.0, 0.0, 0.0)),
            Dof("spin", "rotation", (1, 0, 0), 0, 0),  # no range: a parameter of it reads 0
        )),
    ))


@cache
def body_named(name: str) -> Body:
    return odd_body() if name == "odd" else load_body(data.path(name))


BODIES = ("knee", "arm", "skeleton", "odd")


def reference_gims(body: Body, values: np.ndarray) -> np.ndarray:
    lims = body.joint_lims(values)
    composed: list[np.ndarray] = []
    for j, parent in enumerate(body._parent_index):
        lim = lims[..., j, :, :]
        composed.append(lim if parent < 0 else composed[parent] @ lim)
    return np.stack(composed, axis=-3)


def resolved(body: Body) -> st.SearchStrategy[np.ndarray]:
    """Values of a posture resolved from random parameters: within every effective range (a
    NaN, where a Modifier leaves a range empty, is the NaN test's business)."""
    params = st.lists(st.floats(0.0, 1.0), min_size=len(body.dof_names), max_size=len(body.dof_names))
    every = np.ones(len(body.dof_names), dtype=bool)
    values = params.map(lambda p: body.resolve(np.array([p]), every, clamp=True).values[0])
    return values.filter(lambda v: not np.isnan(v).any())


def outside(body: Body) -> st.SearchStrategy[np.ndarray]:
    """Values from the static range to two spans (and 100 more) beyond either end of it."""
    def around(dof: Dof) -> st.SearchStrategy[float]:
        span = dof.max - dof.min
        return st.floats(dof.min - 2 * span - 100.0, dof.max + 2 * span + 100.0)

    return st.tuples(*(around(d) for d in body.dofs)).map(np.array)


def postures(body: Body) -> st.SearchStrategy[np.ndarray]:
    return st.lists(resolved(body) | outside(body), min_size=1, max_size=12).map(np.array)


def assert_agree(got: np.ndarray, expected: np.ndarray) -> None:
    assert got.shape == expected.shape
    np.testing.assert_allclose(got, expected, rtol=0, atol=TOLERANCE)


@pytest.mark.parametrize("name", BODIES)
@settings(max_examples=40, deadline=None)
@given(st.data())
def test_one_posture_and_batch_agree_with_the_4x4_products(name, drawn):
    body = body_named(name)
    values = drawn.draw(postures(body))
    expected = reference_gims(body, values)
    assert_agree(body.gims(values), expected)
    for row, gims in zip(values, expected):
        assert_agree(body.gims_one(row.tolist()), gims)
        assert_agree(body.gims(row), gims)


@pytest.mark.parametrize("name", BODIES)
def test_batches_longer_than_a_chunk_and_of_any_leading_shape(name):
    body = body_named(name)
    rng = np.random.default_rng(14)
    lower, upper = (np.array([getattr(d, end) for d in body.dofs]) for end in ("min", "max"))
    values = rng.uniform(lower - 30, upper + 30, (CHUNK + 3, len(body.dofs)))
    assert_agree(body.gims(values), reference_gims(body, values))
    block = values[:12].reshape(3, 4, -1)
    assert_agree(body.gims(block), reference_gims(body, block))
    assert body.gims(values[:0]).shape == (0, len(body.joints), 4, 4)


def test_an_infinite_or_missing_value_gives_nan_where_the_frames_depend_on_it():
    # The 4x4 products spread a NaN into the bottom row too (0 * NaN); the closed forms leave
    # what the value cannot move (the bottom row, the turning axis) as it is.
    body = body_named("arm")
    wrist = body.joint_index("wrist")
    for bad in (np.inf, np.nan):
        values = body.rest_values.copy()
        values[body.dof_index("elbow.flexion")] = bad
        with np.errstate(invalid="ignore"):
            got, expected = body.gims(values), reference_gims(body, values)
        assert not (np.isnan(got) & ~np.isnan(expected)).any()
        assert np.isnan(got[wrist, :3]).all() and np.isnan(expected[wrist, :3]).all()
        both = ~np.isnan(expected)
        np.testing.assert_allclose(got[both], expected[both], rtol=0, atol=TOLERANCE)


def test_a_posture_of_the_wrong_length_is_refused():
    from rigbridge.errors import PostureError

    body = body_named("knee")
    with pytest.raises(PostureError, match="6 Dofs, got 5"):
        body.gims_one([0.0] * 5)
    with pytest.raises(PostureError, match="6 Dofs, got 7"):
        body.gims(np.zeros((2, 7)))
