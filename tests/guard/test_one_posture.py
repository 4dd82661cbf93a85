"""One model, one semantics: the guard on the one-posture path (``Body.plan``, plain floats) and
on the batch path (numpy rows of ``Body.resolve``) send the same goals, report the same values
and make the same interventions for the same reasons, tick for tick, over random motions that
aim far outside the limits and through the Figure 8 notch."""

from __future__ import annotations

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from rigbridge.errors import RigbridgeError
from rigbridge.guard import Guard

anywhere = st.floats(-250, 250, allow_nan=False)


def requests_of(body, moved: tuple[str, ...]):
    @st.composite
    def draw(draw_from):
        requests = body.rest_values.copy()
        for name in moved:
            requests[body.dof_index(name)] = draw_from(st.one_of(anywhere, st.sampled_from(
                [body.dof(name).min, body.dof(name).max, 0.0])))
        return requests
    return draw()


def same_ticks(body, calibration, steps: list[np.ndarray], rate_hz: float, strict: bool) -> None:
    guards = [Guard(body, calibration, rate_hz=rate_hz, strict=strict, one_posture=fast) for fast in (True, False)]
    for guard in guards:
        guard.start(body.rest_values)
    for k, requests in enumerate(steps):
        outcomes = []
        for guard in guards:
            try:
                outcomes.append(guard.step(requests, None, k / rate_hz))
            except RigbridgeError as refusal:
                outcomes.append(str(refusal))
        fast, batch = outcomes
        if isinstance(fast, str) or isinstance(batch, str):
            assert fast == batch  # the same refusal, in the same words
            continue
        assert fast.goals == batch.goals
        np.testing.assert_allclose(fast.values, batch.values, rtol=0, atol=1e-9)
        assert [(e.dof, e.reason, e.detail) for e in fast.notes] == [(e.dof, e.reason, e.detail) for e in batch.notes]
        np.testing.assert_allclose([e.given for e in fast.notes], [e.given for e in batch.notes], atol=1e-9)
    assert guards[0].counts == guards[1].counts


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=st.data(), strict=st.booleans())
def test_the_knee_guard_is_the_same_on_both_paths(knee, knee_calibration, data, strict):
    steps = data.draw(st.lists(requests_of(knee, ("femur_tibia.flexion",)), min_size=1, max_size=25))
    same_ticks(knee, knee_calibration, steps, 100.0, strict)


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=st.data(), strict=st.booleans())
def test_the_arm_guard_is_the_same_on_both_paths(arm, arm_calibration, data, strict):
    moved = ("shoulder.flexion", "elbow.flexion", "wrist.flexion", "wrist.abduction")
    steps = data.draw(st.lists(requests_of(arm, moved), min_size=1, max_size=25))
    same_ticks(arm, arm_calibration, steps, 100.0, strict)
