"""The guard's promise, as a property over random motions on the virtual arm.

Motions aim anywhere, far outside the limits too, and through the Figure 8 notch (full ulnar
deviation carried across neutral wrist flexion). They play on the virtual arm rig through the
whole path: guard, calibration, dynamixel-sdk, Protocol 2.0 bytes, virtual servos. Then:

- every Goal Position the virtual bus received, read back through the calibration, is a
  posture inside the effective limits (the Modifiers evaluated at that very posture);
- every present posture the servos report lies inside the effective limits to within the
  tracking tolerance docs/guard.md states: one control tick of motion at the Dof's velocity
  limit, plus two encoder ticks.
"""

from __future__ import annotations

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from rigbridge import data
from rigbridge.formats.calibration_xml import load_calibration
from rigbridge.motion import Keyframe, Motion
from rigbridge.rig import Rig
from rigbridge.servo.virtual import open_virtual
from rigbridge.sim import ManualClock, load_rig
from rigbridge.testing.clock import SteppedClock

RATE_HZ = 100.0
GOAL_POSITION = 116  # X series (e-Manual): where the Sync Writes of Goal Position go
SYNC_WRITE = 0x83
MOVED = ("shoulder.flexion", "elbow.flexion", "wrist.flexion", "wrist.abduction")

anywhere = st.floats(-250, 250, allow_nan=False)
# Postures that press against the Figure 8 notch: the ends of wrist flexion, full ulnar deviation.
notch = st.fixed_dictionaries({"wrist.flexion": st.sampled_from([-70.0, 80.0, -120.0, 150.0, 0.0]),
                               "wrist.abduction": st.sampled_from([-35.0, -90.0, 20.0])})
wild = st.fixed_dictionaries({name: anywhere for name in MOVED})
postures = st.one_of(notch, wild, st.fixed_dictionaries({"wrist.flexion": anywhere, "wrist.abduction": anywhere}))


@st.composite
def motions(draw) -> Motion:
    frames = draw(st.lists(postures, min_size=2, max_size=5))
    gaps = draw(st.lists(st.floats(0.05, 0.8), min_size=len(frames) - 1, max_size=len(frames) - 1))
    times = np.concatenate([[0.0], np.cumsum(gaps)])
    return Motion("random", "arm", tuple(Keyframe(float(t), dict(f)) for t, f in zip(times, frames)))


def sync_write_goals(request: bytes) -> dict[int, int] | None:
    """The goals of a Protocol 2.0 Sync Write of Goal Position (4 bytes each), else None."""
    if len(request) < 14 or request[7] != SYNC_WRITE or request[8] | request[9] << 8 != GOAL_POSITION:
        return None
    size = request[10] | request[11] << 8
    body = request[12:-2]
    return {body[k]: int.from_bytes(body[k + 1:k + 1 + size], "little", signed=True)
            for k in range(0, len(body), size + 1)}


def posture_of_goals(arm, calibration, goals: dict[int, int]) -> np.ndarray:
    values = arm.rest_values.copy()  # the passive shoulder rotation stays at rest
    for servo in calibration.servos:
        values[arm.dof_index(servo.dof)] = float(servo.to_value(goals[servo.servo_id]))
    return values


def tolerance(arm, calibration) -> np.ndarray:
    """One tick of motion at each Dof's velocity limit, plus two encoder ticks."""
    per_tick = np.array([d.max_velocity_per_s or 0.0 for d in arm.dofs]) / RATE_HZ
    encoder = np.zeros(len(arm.dof_names))
    for servo in calibration.servos:
        encoder[arm.dof_index(servo.dof)] = 2 * servo.deg_per_tick / servo.ratio
    return per_tick + encoder


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(motion=motions())
def test_no_goal_leaves_the_envelope_and_the_servos_follow_inside(arm, motion):
    calibration = load_calibration(data.path("arm_calibration"), arm)
    clock = ManualClock()
    virtual = load_rig("arm").build(clock=clock, record=True)
    with open_virtual(virtual, baud=57600) as bus:
        rig = Rig.open(arm, calibration, bus, rate_hz=RATE_HZ, torque=True, clock=SteppedClock(clock))
        measured = []
        rig.play(motion, on_tick=lambda tick: measured.append(tick.measured))
        rig.close()

    goals = [g for g in (sync_write_goals(e.request) for e in virtual.log) if g is not None]
    assert len(goals) >= len(measured)  # one Sync Write a tick, and those of the lead-in to the start
    sent = np.array([posture_of_goals(arm, calibration, g) for g in goals])
    limits = arm.resolve(sent)
    outside = (sent < limits.lower - 1e-9) | (sent > limits.upper + 1e-9)
    assert not outside.any(), f"goal outside the envelope at tick {np.argwhere(outside)[0]}"

    present = np.array(measured)
    present = np.where(np.isnan(present), arm.rest_values, present)
    limits = arm.resolve(present)
    slack = tolerance(arm, calibration)
    beyond = np.maximum(limits.lower - present, present - limits.upper)
    assert np.all(beyond <= slack), f"present posture {np.max(beyond - slack):.3f} beyond the tolerance"
