"""ServoMap: Dof value <-> servo ticks, as properties over random linear maps and measured curves.

What a rig relies on: a value sent as ticks (rounded to the integer a servo takes) reads back
within one tick's worth of itself, every tick a servo reports reads back as the same tick,
both maps are monotonic in the sense of the direction, and a curve goes on straight beyond its
measured ends along its end segments.

"One tick's worth" of a Dof value is 1 / |ticks per Dof unit|: for a linear map that is the
same everywhere; for a curve it depends on the segment, and the bound used is the largest, that
of the flattest segment. Rounding moves a tick by at most half a tick, so the value read back
is within half a tick's worth; the tests check that, which is within one tick's worth.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from rigbridge.calibration import ServoMap, check_map
from rigbridge.errors import CalibrationError

X_SERIES = 360 / 4096  # degrees per tick of the X series
AX_SERIES = 300 / 1024  # of the AX-12A and XL-320
REL = 1e-9  # floating-point slack, relative to the size of the numbers involved

PROPERTY = settings(deadline=None, max_examples=150)


# ---- strategies -----------------------------------------------------------------------------


def finite(low: float, high: float) -> st.SearchStrategy[float]:
    return st.floats(low, high, allow_nan=False, allow_infinity=False)


@st.composite
def linear_maps(draw) -> ServoMap:
    return ServoMap(
        dof="j.d", servo_id=1, model="XL430-W250-T",
        deg_per_tick=draw(st.sampled_from([X_SERIES, AX_SERIES])),
        range_ticks=(0.0, 4095.0),
        direction=draw(st.sampled_from([1, -1])),
        ratio=draw(finite(0.05, 20.0)),
        reference_value=draw(finite(-180.0, 180.0)),
        reference_ticks=draw(finite(0.0, 4095.0)),
    )


@st.composite
def curve_maps(draw, max_points: int = 8) -> ServoMap:
    """A measured curve: increasing values, ticks strictly rising (direction 1) or falling (-1),
    listed in any order (a file may list its points in any order)."""
    n = draw(st.integers(2, max_points))
    direction = draw(st.sampled_from([1, -1]))
    value_steps = draw(st.lists(finite(0.5, 60.0), min_size=n - 1, max_size=n - 1))
    tick_steps = draw(st.lists(finite(1.0, 600.0), min_size=n - 1, max_size=n - 1))
    values = np.cumsum([draw(finite(-150.0, 150.0)), *value_steps])
    ticks = np.cumsum([draw(finite(0.0, 4095.0)), *(direction * s for s in tick_steps)])
    points = [(float(v), float(t)) for v, t in zip(values, ticks)]
    points = draw(st.permutations(points))
    return ServoMap(dof="j.d", servo_id=1, model="XL430-W250-T", deg_per_tick=X_SERIES,
                    range_ticks=(0.0, 4095.0), direction=direction, points=tuple(points))


def ordered(servo: ServoMap) -> tuple[np.ndarray, np.ndarray]:
    points = np.array(sorted(servo.points))
    return points[:, 0], points[:, 1]


def tick_worth(servo: ServoMap) -> float:
    """Dof units per tick where the map is flattest in ticks (the largest value step per tick)."""
    if not servo.is_curve:
        return 1.0 / abs(servo.ticks_per_unit)
    values, ticks = ordered(servo)
    return float(np.max(np.abs(np.diff(values) / np.diff(ticks))))


def curve_span(servo: ServoMap) -> tuple[float, float]:
    values, _ = ordered(servo)
    return float(values[0]), float(values[-1])


# ---- round trips ----------------------------------------------------------------------------


@PROPERTY
@given(linear_maps(), finite(-360.0, 360.0))
def test_linear_value_to_rounded_ticks_reads_back_within_a_tick(servo, value):
    ticks = float(servo.to_ticks(value))
    sent = round(ticks)
    back = float(servo.to_value(sent))
    assert abs(back - value) <= 0.5 * tick_worth(servo) * (1 + REL) + REL * abs(value)
    assert abs(float(servo.to_ticks(back)) - ticks) <= 0.5 + REL * abs(ticks)


@PROPERTY
@given(linear_maps(), st.integers(0, 4095))
def test_linear_ticks_to_value_to_ticks_is_the_same_tick(servo, tick):
    value = float(servo.to_value(tick))
    again = float(servo.to_ticks(value))
    assert abs(again - tick) < 1e-6
    assert round(again) == tick


@PROPERTY
@given(curve_maps(), st.data())
def test_curve_value_to_rounded_ticks_reads_back_within_a_tick(servo, data):
    low, high = curve_span(servo)
    value = data.draw(finite(low - 50.0, high + 50.0), label="value")  # beyond the ends too
    ticks = float(servo.to_ticks(value))
    sent = round(ticks)
    back = float(servo.to_value(sent))
    assert abs(back - value) <= 0.5 * tick_worth(servo) * (1 + REL) + 1e-9 * max(1.0, abs(value))
    assert abs(float(servo.to_ticks(back)) - ticks) <= 0.5 + 1e-9 * max(1.0, abs(ticks))


@PROPERTY
@given(curve_maps(), st.data())
def test_curve_ticks_to_value_to_ticks_is_the_same_tick(servo, data):
    _, ticks = ordered(servo)
    low, high = int(ticks.min()) - 200, int(ticks.max()) + 200
    tick = data.draw(st.integers(low, high), label="tick")
    again = float(servo.to_ticks(servo.to_value(tick)))
    assert abs(again - tick) < 1e-6
    assert round(again) == tick


@PROPERTY
@given(curve_maps())
def test_curve_is_exact_at_every_measured_point(servo):
    for value, ticks in servo.points:
        assert float(servo.to_ticks(value)) == pytest.approx(ticks, abs=1e-9)
        assert float(servo.to_value(ticks)) == pytest.approx(value, abs=1e-9)


@PROPERTY
@given(curve_maps())
def test_curve_is_straight_between_its_points(servo):
    values, ticks = ordered(servo)
    middles = (values[:-1] + values[1:]) / 2
    assert servo.to_ticks(middles) == pytest.approx((ticks[:-1] + ticks[1:]) / 2, abs=1e-9)


# ---- monotonicity -----------------------------------------------------------------------------


@PROPERTY
@given(linear_maps())
def test_linear_maps_are_monotonic_in_the_direction(servo):
    values = np.linspace(-360.0, 360.0, 241)
    assert np.all(servo.direction * np.diff(servo.to_ticks(values)) > 0)
    ticks = np.linspace(-100.0, 4200.0, 241)
    assert np.all(servo.direction * np.diff(servo.to_value(ticks)) > 0)


@PROPERTY
@given(curve_maps())
def test_curve_maps_are_monotonic_in_the_direction(servo):
    low, high = curve_span(servo)
    values = np.linspace(low - 50.0, high + 50.0, 301)
    assert np.all(servo.direction * np.diff(servo.to_ticks(values)) > 0)
    _, ticks = ordered(servo)
    ticks = np.linspace(ticks.min() - 200.0, ticks.max() + 200.0, 301)
    assert np.all(servo.direction * np.diff(servo.to_value(ticks)) > 0)


@PROPERTY
@given(linear_maps() | curve_maps())
def test_maps_take_arrays_and_numbers_alike(servo):
    values = np.array([-10.0, 0.0, 25.0])
    assert servo.to_ticks(values) == pytest.approx([float(servo.to_ticks(v)) for v in values])
    ticks = np.array([100.0, 2048.0, 3000.0])
    assert servo.to_value(ticks) == pytest.approx([float(servo.to_value(t)) for t in ticks])


@PROPERTY
@given(linear_maps() | curve_maps(), finite(-500.0, 500.0))
def test_a_number_maps_to_a_float(servo, number):
    # A curve once gave a 0-d array beyond its ends, which round() refuses.
    assert type(servo.to_ticks(number)) is float and type(servo.to_value(number + 2048.0)) is float
    assert isinstance(round(servo.to_ticks(number)), int)


@PROPERTY
@given(curve_maps(), finite(-1000.0, 1000.0))
def test_one_number_maps_as_an_array_of_them_does(servo, offset):
    """The per-tick path (plain floats) and the array path agree, inside the curve and beyond it."""
    values, ticks = ordered(servo)
    for value in (values[0] + offset, *values, (values[0] + values[-1]) / 2):
        assert servo.to_ticks(value) == pytest.approx(float(servo.to_ticks(np.array([value]))[0]), rel=1e-12,
                                                        abs=1e-9)
    for tick in (ticks[0] + offset, *ticks, (ticks[0] + ticks[-1]) / 2):
        assert servo.to_value(tick) == pytest.approx(float(servo.to_value(np.array([tick]))[0]), rel=1e-12,
                                                       abs=1e-9)


# ---- extrapolation ----------------------------------------------------------------------------


@PROPERTY
@given(curve_maps(), finite(1e-3, 500.0))
def test_curve_goes_on_along_its_end_segments(servo, beyond):
    values, ticks = ordered(servo)
    first = (ticks[1] - ticks[0]) / (values[1] - values[0])
    last = (ticks[-1] - ticks[-2]) / (values[-1] - values[-2])
    below, above = values[0] - beyond, values[-1] + beyond
    assert float(servo.to_ticks(below)) == pytest.approx(ticks[0] - beyond * first, rel=1e-9, abs=1e-9)
    assert float(servo.to_ticks(above)) == pytest.approx(ticks[-1] + beyond * last, rel=1e-9, abs=1e-9)
    # and the inverse goes on along the same segments
    assert float(servo.to_value(ticks[0] - beyond * first)) == pytest.approx(below, rel=1e-9, abs=1e-9)
    assert float(servo.to_value(ticks[-1] + beyond * last)) == pytest.approx(above, rel=1e-9, abs=1e-9)


def test_extrapolation_by_hand():
    # The elbow curve of docs/calibration-format.md: 10 ticks a degree over its first segment,
    # 160 ticks over 30 degrees over its last.
    servo = ServoMap(dof="elbow.flexion", servo_id=3, model="XM430-W350", deg_per_tick=X_SERIES,
                     range_ticks=(1400.0, 2480.0), direction=1,
                     points=((0.0, 1400.0), (30.0, 1700.0), (60.0, 1950.0), (90.0, 2150.0), (120.0, 2320.0),
                             (150.0, 2480.0)))
    assert float(servo.to_ticks(45.0)) == pytest.approx(1825.0)
    assert float(servo.to_ticks(-6.0)) == pytest.approx(1340.0)
    assert float(servo.to_ticks(160.0)) == pytest.approx(2480.0 + 10 * 160 / 30)
    assert float(servo.to_value(1340.0)) == pytest.approx(-6.0)
    assert float(servo.to_value(2480.0 + 160 / 3)) == pytest.approx(160.0)


# ---- the linear formula -------------------------------------------------------------------------


@PROPERTY
@given(linear_maps(), finite(-360.0, 360.0))
def test_linear_map_is_the_formula(servo, value):
    expected = servo.reference_ticks + servo.direction * servo.ratio * (value - servo.reference_value) \
        / servo.deg_per_tick
    assert float(servo.to_ticks(value)) == pytest.approx(expected, rel=1e-12, abs=1e-9)
    assert float(servo.to_ticks(servo.reference_value)) == pytest.approx(servo.reference_ticks)


def test_linear_map_by_hand():
    # A 2:1 belt turning the servo the other way: 90 degrees of flexion is 180 servo degrees,
    # 2048 ticks below the reference.
    servo = ServoMap(dof="femur_tibia.flexion", servo_id=1, model="XL430-W250-T", deg_per_tick=X_SERIES,
                     range_ticks=(769.0, 3500.0), direction=-1, reference_value=0.0, reference_ticks=3500.0,
                     ratio=2.0)
    assert float(servo.to_ticks(90.0)) == pytest.approx(1452.0)
    assert float(servo.to_value(1452)) == pytest.approx(90.0)
    assert servo.ticks_per_unit == pytest.approx(-2 / X_SERIES)


# ---- what check_map makes of random curves --------------------------------------------------------


def inside_positions(servo: ServoMap) -> ServoMap:
    _, ticks = ordered(servo)
    low, high = float(ticks.min()), float(ticks.max())
    assume(0 <= low and high <= 4095)
    return replace(servo, range_ticks=(low, high))


@PROPERTY
@given(curve_maps())
def test_check_map_accepts_every_monotonic_curve_of_the_right_direction(servo):
    servo = inside_positions(servo)
    check_map(servo)
    flipped = replace(servo, direction=-servo.direction)
    with pytest.raises(CalibrationError, match="disagrees with the curve"):
        check_map(flipped)


@PROPERTY
@given(curve_maps(max_points=8), st.data())
def test_check_map_refuses_a_curve_with_a_point_out_of_line(servo, data):
    assume(len(servo.points) >= 3)
    servo = inside_positions(servo)
    values, ticks = ordered(servo)
    k = data.draw(st.integers(1, len(ticks) - 1), label="point moved back")
    ticks = ticks.copy()
    ticks[k] = ticks[k - 1]  # this point no longer moves on from the one before
    broken = replace(servo, points=tuple(zip(values.tolist(), ticks.tolist())))
    with pytest.raises(CalibrationError, match="not monotonic") as excinfo:
        check_map(broken)
    assert excinfo.value.attribute == "points"
