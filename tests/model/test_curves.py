"""Curves: OpenSim's SimmSpline reproduced to round-off, and every kind's basic promises."""

from __future__ import annotations

from collections import defaultdict

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from rigbridge.errors import ModelError
from rigbridge.model import Constant, Curve3, Linear, PiecewiseLinear, Polynomial, SimmSpline
from tests.conftest import read_csv


def opensim_splines() -> tuple[dict[tuple[str, str, str], SimmSpline], list[dict[str, str]]]:
    knots: dict[tuple[str, str, str], list[tuple[float, float]]] = defaultdict(list)
    kinds: dict[tuple[str, str, str], str] = {}
    for row in read_csv("opensim/knee_spline_knots.csv"):
        key = (row["model"], row["joint"], row["transform_axis"])
        knots[key].append((int(row["index"]), float(row["x_rad"]), float(row["y"])))
        kinds[key] = row["function"]
    splines = {}
    for key, rows in knots.items():
        if kinds[key] == "SimmSpline":
            _, x, y = zip(*sorted(rows))
            splines[key] = SimmSpline(x, y)
    dense = [r for r in read_csv("opensim/knee_functions_dense_1deg.csv")
             if (r["model"], r["joint"], r["transform_axis"]) in splines]
    return splines, dense


def test_simmspline_reproduces_opensim_dense_file_to_1e9():
    splines, rows = opensim_splines()
    assert len(splines) >= 10 and len(rows) > 2000
    worst = 0.0
    for row in rows:
        spline = splines[(row["model"], row["joint"], row["transform_axis"])]
        error = abs(spline(float(row["q_rad"])) - float(row["opensim_value"]))
        worst = max(worst, error)
    assert worst < 1e-9


def test_simmspline_vectorized_equals_scalar():
    splines, _rows = opensim_splines()
    spline = next(iter(splines.values()))
    q = np.linspace(-2.5, 2.5, 101)
    assert np.array_equal(spline(q), np.array([spline(float(v)) for v in q]))


def test_simmspline_passes_through_its_knots():
    x = (0.0, 1.0, 2.5, 3.0, 4.5)
    y = (1.0, -2.0, 0.5, 0.0, 3.0)
    assert np.allclose(SimmSpline(x, y)(np.array(x)), y, atol=1e-12)


def test_simmspline_two_knots_is_the_line():
    line = SimmSpline((1.0, 3.0), (2.0, 6.0))
    assert line(2.0) == pytest.approx(4.0)
    assert line(10.0) == pytest.approx(20.0)


def test_simmspline_reproduces_a_cubic_exactly():
    # The FMM end conditions are exact for cubics: a property of the method, and a sharp test.
    x = np.array([-2.0, -0.5, 0.0, 1.0, 2.2, 3.0])
    cubic = np.poly1d([0.3, -1.0, 2.0, 0.5])
    spline = SimmSpline(tuple(x), tuple(cubic(x)))
    inside = np.linspace(-2, 3, 57)
    assert np.allclose(spline(inside), cubic(inside), atol=1e-10)


def test_simmspline_extrapolates_linearly_along_end_slope():
    spline = SimmSpline((0.0, 1.0, 2.0, 3.0), (0.0, 1.0, 4.0, 9.0))
    slope_end = (spline(3.0) - spline(3.0 - 1e-6)) / 1e-6
    assert spline(5.0) == pytest.approx(9.0 + 2.0 * slope_end, rel=1e-5)
    assert spline(6.0) - spline(5.0) == pytest.approx(spline(5.0) - spline(4.0))


def test_piecewise_linear_interpolates_and_extends_end_segments():
    curve = PiecewiseLinear((0.0, 10.0, 20.0), (0.0, 5.0, 5.0))
    assert curve(5.0) == pytest.approx(2.5)
    assert curve(30.0) == pytest.approx(5.0)
    assert curve(-10.0) == pytest.approx(-5.0)


def test_polynomial_is_highest_order_first_like_opensim():
    assert Polynomial((2.0, 0.0, 1.0))(3.0) == pytest.approx(19.0)


def test_constant_and_linear_keep_shape():
    q = np.zeros((2, 3))
    assert Constant(4.0)(q).shape == (2, 3)
    assert Linear(2.0, 1.0)(3.0) == pytest.approx(7.0)


@pytest.mark.parametrize("kind", [PiecewiseLinear, SimmSpline])
def test_unsorted_knots_are_a_model_error(kind):
    with pytest.raises(ModelError, match="strictly increasing"):
        kind((0.0, 2.0, 1.0), (0.0, 1.0, 2.0))


def test_mismatched_knot_counts_are_a_model_error():
    with pytest.raises(ModelError, match="as many x as y"):
        SimmSpline((0.0, 1.0, 2.0), (0.0, 1.0))


knot_lists = st.lists(st.floats(-1e3, 1e3), min_size=2, max_size=12, unique=True).map(sorted)


@given(knot_lists, st.floats(0.01, 100), st.floats(-100, 100).filter(lambda v: abs(v) > 1e-3))
def test_rescaling_changes_units_only(xs, x_factor, y_factor):
    ys = [np.sin(v) for v in xs]
    if min(np.diff(xs)) < 1e-6:
        return
    spline = SimmSpline(tuple(xs), tuple(ys))
    rescaled = spline.rescaled(x_factor, y_factor)
    probe = np.linspace(xs[0] - 1, xs[-1] + 1, 9)
    assert np.allclose(rescaled(probe * x_factor), y_factor * spline(probe), rtol=1e-6, atol=1e-6 * abs(y_factor))


def test_polynomial_rescaled():
    p = Polynomial((1.0, -2.0, 3.0))
    q = p.rescaled(180 / np.pi, 1000.0)
    assert q(90.0) == pytest.approx(1000.0 * p(np.pi / 2))


EVERY_KIND = [
    Constant(0.7),
    Linear(-2.5, 0.3),
    Polynomial((0.5, -1.0, 2.0, 0.25)),
    PiecewiseLinear((-1.0, 0.2, 0.9, 2.0), (0.3, -0.4, 0.8, 0.1)),
    SimmSpline((-1.0, -0.3, 0.2, 0.9, 2.0), (0.3, -0.4, 0.1, 0.8, 0.1)),
]


@pytest.mark.parametrize("curve", EVERY_KIND, ids=lambda c: type(c).__name__)
@pytest.mark.parametrize(("x_factor", "x_offset", "y_factor", "y_offset"),
                         [(1.3, 0.05, 57.3, 0.0), (-0.6, 0.1, 1.0, 0.0), (-57.3, 2.0, -1000.0, 4.0),
                          (2.0, -3.0, 0.5, -1.0)])
def test_reparametrised_reads_the_same_curve_through_lines(curve, x_factor, x_offset, y_factor, y_offset):
    """What the OpenSim import relies on: a coordinate that moves an axis through a line, or a
    constraint that is one, changes the curve's reading, never its shape (inside and beyond the
    knots, a mirror included)."""
    moved = curve.reparametrised(x_factor, x_offset, y_factor, y_offset)
    assert type(moved) is type(curve)
    u = np.linspace(-3.0, 4.0, 57)
    assert np.allclose(moved(x_factor * u + x_offset), y_factor * curve(u) + y_offset, rtol=1e-12, atol=1e-9)


def test_reparametrised_refuses_a_flat_input():
    with pytest.raises(ModelError, match="cannot be scaled by 0"):
        Linear(1.0).reparametrised(0.0)


def test_curve3_stacks_three_curves():
    path = Curve3(Linear(1.0), Constant(2.0), PiecewiseLinear((0.0, 1.0), (0.0, -1.0)))
    assert np.allclose(path(0.5), [0.5, 2.0, -0.5])
    assert path(np.zeros(4)).shape == (4, 3)
