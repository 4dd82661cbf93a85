"""The gate proves its goals, or refuses: inward rounding as a property.

Random calibrations (linear maps and measured curves, either direction, coarse and fine, ranges
from a few ticks wide to the whole Dof) and random postures near every edge of the knee (its
Couplings through splines) and the arm (the wrist's Figure 8 Modifier). For every tick the guard
either raises GuardError, or every goal it returns

- is a whole tick inside the calibrated range,
- reads back, through the calibration, to exactly the value reported as sent,
- and that posture lies inside the effective limits (the Modifiers evaluated at it).
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from rigbridge.calibration import Calibration, ServoMap
from rigbridge.errors import GuardError
from rigbridge.guard import Guard
from rigbridge.model import Body

FAST = 1e9  # velocity and acceleration limits out of the way: every tick goes where it is asked


@st.composite
def servo_maps(draw, servo: ServoMap, body: Body) -> ServoMap:
    """The bundled map of a servo, redrawn: another ratio, zero, direction, range or a curve."""
    dof = body.dof(servo.dof)
    low, high = dof.min, dof.max
    direction = draw(st.sampled_from([1, -1]))
    # servo degrees per Dof unit: from a coarse gearing (a tick is several degrees) to a fine one
    ratio = draw(st.sampled_from([0.02, 0.05, 0.3, 1.0, 2.7]))
    reference_ticks = draw(st.floats(1000, 3000))
    reference_value = draw(st.floats(low, high))
    linear = dataclasses.replace(servo, direction=direction, ratio=ratio, reference_ticks=reference_ticks,
                                 reference_value=reference_value, points=())
    ends = sorted(float(linear.to_ticks(v)) for v in (low, high))
    if draw(st.booleans()):  # a range of a few ticks somewhere in the Dof's travel
        start = draw(st.floats(ends[0] - 3, ends[1] + 3))
        range_ticks = (start, start + draw(st.floats(0.5, 6.0)))
    else:
        range_ticks = (ends[0] - 5, ends[1] + 5)
    mapped = dataclasses.replace(linear, range_ticks=range_ticks)
    if draw(st.booleans()):  # a measured, bent linkage through points of the same travel
        values = np.linspace(low - 5, high + 5, draw(st.integers(2, 5)))
        bends = draw(st.lists(st.floats(0.6, 1.6), min_size=len(values), max_size=len(values)))
        ticks = np.cumsum([0.0, *(np.diff(values) * np.array(bends[1:]) * ratio / servo.deg_per_tick)])
        ticks = reference_ticks + direction * (ticks - ticks[len(ticks) // 2])
        mapped = dataclasses.replace(mapped, points=tuple(zip(values.tolist(), ticks.tolist())))
    return mapped


@st.composite
def calibrations(draw, base: Calibration, body: Body) -> Calibration:
    return dataclasses.replace(base, servos=tuple(draw(servo_maps(s, body)) for s in base.servos))


def edges(body: Body) -> st.SearchStrategy[float]:
    """Values at and just around the static edges of the body's Dofs, and anywhere between."""
    near = [v + d for dof in body.dofs for v in (dof.min, dof.max) for d in (-1e-7, 0.0, 1e-7, 0.01, -0.01, 0.3)]
    return st.one_of(st.sampled_from(near), st.floats(-200, 200))


def check_ticks(body: Body, calibration: Calibration, guard: Guard, requests: np.ndarray) -> None:
    try:
        command = guard.step(requests)
    except GuardError as refusal:
        assert "nothing was sent" in str(refusal) or "nothing can be sent" in str(refusal)
        return
    independent = np.array([not body.is_driven(n) for n in body.dof_names])
    values = command.values
    for servo in calibration.servos:
        goal = command.goals[servo.servo_id]
        assert isinstance(goal, int)
        assert servo.range_ticks[0] <= goal <= servo.range_ticks[1]
        assert values[body.dof_index(servo.dof)] == float(servo.to_value(goal))  # reported = read back
    resolved = body.resolve(np.where(independent, values, requests)[None, :])
    for servo in calibration.servos:
        i = body.dof_index(servo.dof)
        assert resolved.lower[0, i] <= values[i] <= resolved.upper[0, i], (servo.dof, values[i])


def guard_for(body: Body, calibration: Calibration) -> Guard | None:
    fast = {name: FAST for name in body.dof_names}
    try:
        guard = Guard(body, calibration, rate_hz=100.0, velocity_limits=fast, acceleration_limits=fast)
    except GuardError:  # a calibrated range with no whole tick in it: refused before any tick
        return None
    try:
        guard.start(body.rest_values)
    except GuardError:
        return None
    return guard


def check_random_calibration(body: Body, base: Calibration, moved: tuple[str, ...], data: st.DataObject) -> None:
    calibration = data.draw(calibrations(base, body))
    guard = guard_for(body, calibration)
    if guard is None:
        return
    for _ in range(4):
        requests = body.rest_values.copy()
        for name in moved:
            requests[body.dof_index(name)] = data.draw(edges(body))
        check_ticks(body, calibration, guard, requests)


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=st.data())
def test_knee_goals_read_back_inside_or_are_refused(knee, knee_calibration, data):
    check_random_calibration(knee, knee_calibration, ("femur_tibia.flexion",), data)


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=st.data())
def test_arm_goals_read_back_inside_the_figure_8_or_are_refused(arm, arm_calibration, data):
    check_random_calibration(arm, arm_calibration, ("wrist.flexion", "wrist.abduction", "elbow.flexion"), data)


def test_a_calibration_too_coarse_for_the_range_raises_instead_of_sending(knee, knee_calibration):
    """A gearing where one tick is 200 degrees of flexion, its ticks at -40 and 160: none lies
    inside 0..120, so rounding inwards cannot succeed, and the guard says so rather than send."""
    flexion = knee_calibration.servo_of("femur_tibia.flexion")
    coarse = dataclasses.replace(flexion, ratio=flexion.deg_per_tick / 200.0, reference_value=60.0,
                                 reference_ticks=2048.5, range_ticks=(2040.0, 2060.0))
    calibration = dataclasses.replace(knee_calibration, servos=tuple(
        coarse if s.dof == flexion.dof else s for s in knee_calibration.servos))
    guard = Guard(knee, calibration, rate_hz=100.0)
    guard.start(knee.rest_values)
    requests = knee.rest_values.copy()
    requests[knee.dof_index("femur_tibia.flexion")] = 60.0
    with pytest.raises(GuardError, match=r"servo 1 \(femur_tibia\.flexion\): no Goal Position in ticks 2040\.\.2060 "
                                         r"reads back inside"):
        guard.step(requests)
