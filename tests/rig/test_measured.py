"""The rig's measured posture, as one generated function per rig, is the inverse calibration
and the body's resolution done step by step on the batch path: the same floats, for linear maps
and measured curves, independent and driven servo Dofs, and passive Dofs."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from rigbridge.calibration import Calibration
from rigbridge.rig.measured import compile_measure


def by_the_steps(body, calibration: Calibration, ticks: dict[int, int], sent: list[float]) -> list[float]:
    """What the measured posture means, written plainly: each servo's reading through its map's
    array function, the body resolved as a batch, servo readings kept, passive Dofs NaN."""
    requests = np.array(sent)
    own = {body.dof_index(s.dof): float(s.to_value(np.array([ticks[s.servo_id]]))[0]) for s in calibration.servos}
    for i, value in own.items():
        if not body.is_driven(body.dof_names[i]):
            requests[i] = value
    measured = body.resolve(requests[None, :]).values[0]
    for i, value in own.items():
        measured[i] = value
    for name in calibration.passive:
        measured[body.dof_index(name)] = math.nan
    return measured.tolist()


def curved(calibration: Calibration, body) -> Calibration:
    """The same servos, the first one a measured curve through three points of its line, a Dof
    without a servo declared passive where the body has one."""
    first = calibration.servos[0]
    points = tuple((v, float(first.to_ticks(v))) for v in (-30.0, 10.0, 90.0))
    servos = (dataclasses.replace(first, points=points), *calibration.servos[1:])
    unserved = [n for n in body.dof_names if n not in calibration.dofs and not body.is_driven(n)]
    return dataclasses.replace(calibration, servos=servos, passive=tuple(unserved[:1]))


@settings(max_examples=100, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(data=st.data(), curve=st.booleans())
def test_the_measured_posture_is_the_steps_done_one_by_one(knee, knee_calibration, arm, arm_calibration, data,
                                                           curve):
    for body, calibration in ((knee, knee_calibration), (arm, arm_calibration)):
        if curve:
            calibration = curved(calibration, body)
        ticks = {sid: data.draw(st.integers(0, 4095)) for sid in calibration.ids}
        sent = [data.draw(st.floats(-200, 200)) for _ in body.dof_names]
        measured = compile_measure(body, calibration)(ticks, list(sent))
        assert type(measured) is list
        np.testing.assert_array_equal(measured, by_the_steps(body, calibration, ticks, sent))
