"""The guard's quiet tick (rigbridge.guard.tick_source) is its general stages when they have
nothing to note: where the generated pacing or ticks answer, they give the general stage's
floats and goals exactly, and the general stage notes nothing; where they give up, it notes an
intervention. Drawn around the limits, the calibrated ranges and the servos' own limits, with
speeds and targets that pace some Dofs and not others."""

from __future__ import annotations

import math

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from rigbridge.errors import GuardError
from rigbridge.guard import Guard

RATES_HZ = st.sampled_from([50.0, 100.0, 200.0, 1000.0])
CASES = ("knee", "arm")


def guard_for(request, name: str, rate_hz: float, narrow: bool) -> Guard:
    body, calibration = request.getfixturevalue(name), request.getfixturevalue(f"{name}_calibration")
    # ``narrow``: the first servo's own Min/Max Position Limit inside its calibrated range.
    first = calibration.servos[0]
    low, high = first.range_ticks
    own = {first.servo_id: (math.ceil(low) + 40, math.floor(high) - 40)} if narrow else None
    return Guard(body, calibration, rate_hz=rate_hz, servo_limits=own)


def near(value: float, spread: float) -> st.SearchStrategy[float]:
    return st.floats(value - spread, value + spread, allow_nan=False)


@pytest.mark.parametrize("name", CASES)
@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(data=st.data(), rate_hz=RATES_HZ)
def test_the_quiet_pace_is_the_pace_that_notes_nothing(request, name, data, rate_hz):
    guard = guard_for(request, name, rate_hz, narrow=False)
    lane, body = guard._lane, guard.body
    n = len(body.dof_names)
    last = [data.draw(near(float(d.rest), 30.0)) for d in body.dofs]
    step = data.draw(st.sampled_from([0.01, 0.5, 5.0]))  # per Dof: within a tick's reach, or not
    target = [x + data.draw(near(0.0, step)) for x in last]
    speed = [data.draw(near(0.0, 200.0)) for _ in range(n)]
    for i in range(n):  # some Dofs at rest where they stay (the quiet pace's shortcut)
        if data.draw(st.booleans()):
            target[i], speed[i] = last[i], 0.0
    last_target = data.draw(st.one_of(st.none(), st.just([t + data.draw(near(0.0, step)) for t in target])))
    guard._last, guard._velocity, guard._last_target = last, speed, last_target
    guard._pending = []

    quiet = lane.quiet_pace(target, last, last_target, speed, guard.dt_s)
    paced = lane._pace(target, 0.0, last)
    if quiet is None:
        assert guard._pending, "the quiet pace gave up where the general one notes nothing"
    else:
        assert quiet == paced and type(quiet[0]) is float
        assert guard._pending == []


@pytest.mark.parametrize("name", CASES)
@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(data=st.data(), narrow=st.booleans())
def test_the_quiet_ticks_are_the_ticks_that_note_nothing(request, name, data, narrow):
    guard = guard_for(request, name, 100.0, narrow)
    lane, body = guard._lane, guard.body
    values = [data.draw(near(float(d.rest), 10.0)) for d in body.dofs]
    for i, servo in guard._maps:  # a servo's Dof at, beside or past an end of its calibrated range
        if data.draw(st.booleans()):
            end = float(servo.to_value(data.draw(st.sampled_from(servo.range_ticks))))
            values[i] = data.draw(near(end, 0.5))
    # As the lane's ticks stage gets them: inside the effective limits (driven Dofs by their Couplings).
    values = body.plan.resolve(values, clamp=True).values
    guard._pending = []

    quiet = lane.quiet_ticks(list(values))
    try:
        goals, sent = lane._ticks(list(values), 0.0)
    except GuardError as refusal:  # no goal reads back inside: the quiet goals cannot either
        assert quiet is None or quiet[1] is None
        if quiet is not None:
            with pytest.raises(GuardError) as quiet_refusal:
                lane._round_inwards(quiet[0], list(values))
            assert str(quiet_refusal.value) == str(refusal)
        return
    if quiet is None:
        assert guard._pending, "the quiet ticks gave up where the general ones clamp nothing"
        return
    assert guard._pending == []
    quiet_goals, read_back = quiet
    if read_back is None:  # a goal to round inwards: the lane rounds the quiet goals (in place)
        read_back = lane._round_inwards(quiet_goals, list(values))
    assert quiet_goals == goals
    assert read_back == sent
