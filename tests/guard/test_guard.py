"""The guard's stages, one by one, on the bundled knee and arm (no servos needed)."""

from __future__ import annotations

import numpy as np
import pytest

from rigbridge.errors import GuardError, LimitError
from rigbridge.guard import ACCELERATION, CALIBRATED, LIMIT, PATH, SERVO_LIMIT, VELOCITY, Guard

RATE_HZ = 100.0


def values(body, **named):
    """Rest values with some Dofs set ("wrist__flexion" stands for "wrist.flexion")."""
    v = body.rest_values.copy()
    for key, value in named.items():
        v[body.dof_index(key.replace("__", "."))] = value
    return v


def run(guard, requests, ticks):
    return [guard.step(requests, t_s=k / RATE_HZ) for k in range(ticks)]


def inside(body, sent, tolerance=1e-9):
    r = body.resolve(sent[None, :])
    return bool(np.all((sent >= r.lower[0] - tolerance) & (sent <= r.upper[0] + tolerance)))


@pytest.fixture
def arm_guard(arm, arm_calibration):
    guard = Guard(arm, arm_calibration, rate_hz=RATE_HZ)
    guard.start(arm.rest_values)
    return guard


def test_clamps_into_the_static_range_and_counts_it(knee, knee_calibration):
    guard = Guard(knee, knee_calibration, rate_hz=RATE_HZ, velocity_limits={"femur_tibia.flexion": 1e6},
                  acceleration_limits={"femur_tibia.flexion": 1e9})
    guard.start(knee.rest_values)
    command = run(guard, values(knee, femur_tibia__flexion=150), 3)[-1]
    flexion = command.values[knee.dof_index("femur_tibia.flexion")]
    assert 119.9 < flexion <= 120
    assert guard.counts[("femur_tibia.flexion", LIMIT)] == 3
    assert command.goals[1] <= 3413  # the calibrated range's top


def test_a_driven_dof_following_a_clamped_driver_is_not_an_intervention_of_its_own(knee, knee_calibration):
    """Flexion asked at 150 is clamped to 120; the patella and the tibial rotation follow the
    clamped flexion through their Couplings. Only the clamp is reported, once a tick."""
    guard = Guard(knee, knee_calibration, rate_hz=RATE_HZ, velocity_limits={"femur_tibia.flexion": 1e6},
                  acceleration_limits={"femur_tibia.flexion": 1e9})
    guard.start(knee.rest_values)
    command = run(guard, values(knee, femur_tibia__flexion=150), 3)[-1]
    assert knee.dof("femur_patella.flexion").max_velocity_per_s is not None  # it follows, paced
    limited = {name for (name, stage) in guard.counts if stage == LIMIT}
    assert limited == {"femur_tibia.flexion"}
    assert guard.counts[("femur_tibia.flexion", LIMIT)] == 3
    assert inside(knee, command.values)


def test_strict_refuses_with_the_dof_the_value_and_the_limit(knee, knee_calibration):
    guard = Guard(knee, knee_calibration, rate_hz=RATE_HZ, strict=True)
    guard.start(knee.rest_values)
    with pytest.raises(LimitError, match=r"femur_tibia\.flexion = 150 deg is outside its effective range: maximum 120"):
        guard.step(values(knee, femur_tibia__flexion=150))


def test_strict_names_the_modifier_that_set_the_limit(arm, arm_calibration):
    guard = Guard(arm, arm_calibration, rate_hz=RATE_HZ, strict=True)
    guard.start(arm.rest_values)
    with pytest.raises(LimitError, match=r"wrist\.abduction = -30 deg .* minimum -0\.15\d+ \(set by the Modifier of "
                                         r"wrist\.flexion \(p 0\.467 = 0\.0 deg\)\)"):
        guard.step(values(arm, wrist__abduction=-30))


def test_couplings_fill_the_driven_dofs(knee, knee_calibration):
    guard = Guard(knee, knee_calibration, rate_hz=RATE_HZ)
    guard.start(values(knee, femur_tibia__rotation=8))  # the servo already where the Coupling wants it
    command = guard.step(values(knee, femur_tibia__rotation=-9))  # a driven Dof's request is ignored
    rotation = command.values[knee.dof_index("femur_tibia.rotation")]
    assert rotation == pytest.approx(8, abs=0.1)  # screw-home: 8 degrees external at extension


def test_a_fast_command_is_spread_over_ticks_at_the_velocity_limit(arm, arm_guard):
    # elbow: 180 deg/s, 2000 deg/s^2 in arm.xml; 90 degrees takes about 0.5 s + the ramps
    commands = run(arm_guard, values(arm, elbow__flexion=90), 100)
    elbow = np.array([c.values[arm.dof_index("elbow.flexion")] for c in commands])
    steps = np.diff(np.concatenate([[0.0], elbow]))
    assert np.max(np.abs(steps)) <= 180 / RATE_HZ + 0.1  # never faster (0.1: one tick of rounding)
    assert np.max(np.abs(np.diff(steps))) <= 2000 / RATE_HZ**2 + 0.2  # nor a faster change of speed
    assert elbow[-1] == pytest.approx(90, abs=0.1)
    first_arrival = int(np.argmax(np.abs(elbow - 90) < 0.1))
    assert 50 <= first_arrival <= 70  # 0.5 s at 180 deg/s plus 0.09 s of ramps, at 100 Hz
    assert arm_guard.counts[("elbow.flexion", VELOCITY)] > 20
    assert arm_guard.counts[("elbow.flexion", ACCELERATION)] > 5


def test_the_velocity_limit_can_be_overridden(arm, arm_calibration):
    slow = Guard(arm, arm_calibration, rate_hz=RATE_HZ, velocity_limits={"elbow.flexion": 30})
    slow.start(arm.rest_values)
    commands = run(slow, values(arm, elbow__flexion=90), 100)
    assert commands[-1].values[arm.dof_index("elbow.flexion")] == pytest.approx(30, abs=1.0)  # 1 s at 30 deg/s


def test_the_path_through_the_figure_8_notch_stays_inside(arm, arm_guard):
    """From full extension to full flexion with the wrist at full ulnar deviation: the straight
    line passes the neutral flexion where ulnar deviation is not allowed (Figure 8), so the
    guard slides along the edge of the envelope instead."""
    run(arm_guard, values(arm, wrist__flexion=-70, wrist__abduction=-35), 150)
    commands = run(arm_guard, values(arm, wrist__flexion=80, wrist__abduction=-35), 200)
    flexion = [c.values[arm.dof_index("wrist.flexion")] for c in commands]
    abduction = [c.values[arm.dof_index("wrist.abduction")] for c in commands]
    assert flexion[-1] == pytest.approx(80, abs=0.1) and abduction[-1] == pytest.approx(-35, abs=0.2)
    assert all(inside(arm, c.values) for c in commands)
    near_neutral = [a for f, a in zip(flexion, abduction) if abs(f) < 2]
    assert near_neutral and max(near_neutral) > -1  # it went over the notch, not through it
    assert arm_guard.counts[("wrist.abduction", PATH)] > 0


def test_the_segment_between_two_commands_stays_inside(arm, arm_guard):
    run(arm_guard, values(arm, wrist__flexion=-70, wrist__abduction=-35), 150)
    previous = arm_guard.last
    for command in run(arm_guard, values(arm, wrist__flexion=80, wrist__abduction=-35), 200):
        for fraction in np.linspace(0, 1, 11):
            point = previous + fraction * (command.values - previous)
            r = arm.resolve(point[None, :])
            assert np.all(point >= r.lower[0] - 0.05) and np.all(point <= r.upper[0] + 0.05)
        previous = command.values


def test_goals_read_back_inside_the_limits(arm, arm_calibration, arm_guard):
    """Ticks are rounded towards the inside: the goal itself, mapped back, is within limits."""
    for command in run(arm_guard, values(arm, wrist__flexion=10, wrist__abduction=-35), 60):
        back = command.values.copy()
        for servo in arm_calibration.servos:
            back[arm.dof_index(servo.dof)] = float(servo.to_value(command.goals[servo.servo_id]))
        assert inside(arm, back)


def test_the_calibrated_range_is_a_second_clamp(knee, knee_calibration):
    # The knee's flexion max (120) maps to 3413.3 ticks; the calibrated range ends at 3413.
    guard = Guard(knee, knee_calibration, rate_hz=RATE_HZ, velocity_limits={"femur_tibia.flexion": 1e6},
                  acceleration_limits={"femur_tibia.flexion": 1e9})
    guard.start(values(knee, femur_tibia__flexion=120))
    command = guard.step(values(knee, femur_tibia__flexion=120))
    assert command.goals[1] == 3413


def test_the_servos_own_limit_is_a_third_clamp(knee, knee_calibration):
    guard = Guard(knee, knee_calibration, rate_hz=RATE_HZ, servo_limits={1: (2048, 3000)},
                  velocity_limits={"femur_tibia.flexion": 1e6}, acceleration_limits={"femur_tibia.flexion": 1e9})
    guard.start(knee.rest_values)
    command = guard.step(values(knee, femur_tibia__flexion=100))
    assert command.goals[1] == 3000
    assert guard.counts[("femur_tibia.flexion", SERVO_LIMIT)] == 1
    assert command.values[knee.dof_index("femur_tibia.flexion")] == pytest.approx((3000 - 2048) * 360 / 4096)


def test_every_intervention_is_kept_and_summarised(arm, arm_guard):
    run(arm_guard, values(arm, wrist__abduction=-30), 5)
    events = [e for e in arm_guard.interventions if e.reason == LIMIT]
    assert len(events) == 5 and events[0].dof == "wrist.abduction" and events[0].asked == -30
    assert events[0].given == pytest.approx(arm.posture().limits("wrist.abduction")[0])
    assert "Modifier of wrist.flexion" in events[0].detail
    assert any(line.startswith("wrist.abduction: effective limit, 5 ticks, by up to 29.8")
               for line in arm_guard.summary())


def test_interventions_are_logged(arm, arm_guard, caplog):
    with caplog.at_level("DEBUG", logger="rigbridge.guard"):
        arm_guard.step(values(arm, wrist__abduction=-30))
    assert any("wrist.abduction: asked -30.000" in r.getMessage() for r in caplog.records)


def test_nothing_moves_before_start(arm, arm_calibration):
    with pytest.raises(RuntimeError, match="start"):
        Guard(arm, arm_calibration, rate_hz=RATE_HZ).step(arm.rest_values)


@pytest.mark.parametrize("bad", [0, -5])
def test_a_velocity_override_must_be_positive(arm, arm_calibration, bad):
    with pytest.raises(LimitError, match="must be positive"):
        Guard(arm, arm_calibration, rate_hz=RATE_HZ, velocity_limits={"elbow.flexion": bad})


def test_calibrated_goals_stay_in_the_calibrated_range(arm, arm_calibration, arm_guard):
    for command in run(arm_guard, values(arm, shoulder__flexion=180, shoulder__abduction=180), 300):
        for servo in arm_calibration.servos:
            low, high = servo.range_ticks
            assert low <= command.goals[servo.servo_id] <= high
    assert arm_guard.counts[("shoulder.flexion", CALIBRATED)] == 0  # 180 maps inside the range


def test_a_whole_motion_is_checked_against_the_limits_in_one_pass(arm):
    from rigbridge import data
    from rigbridge.formats import load_motion
    from rigbridge.guard import check_motion
    from rigbridge.motion import Trajectory

    check = check_motion(Trajectory(load_motion(data.path("wrist_circumduction"), arm), arm), rate_hz=1000)
    assert len(check.times_s) == 4001  # 4 s at 1 kHz, both ends
    assert not check.clean  # the circumduction runs into the Figure 8 notch
    abduction = arm.dof_index("wrist.abduction")
    rows = np.flatnonzero(check.outside[:, abduction])
    assert rows.size and np.all(check.given[rows, abduction] > check.asked[rows, abduction])  # clamped up to the min
    assert check.first_problem(arm.dof_names).startswith("t = 2.342 s: wrist.abduction = -18.78")
    for k in rows[:: max(1, rows.size // 20)]:  # the same clamp the live guard's first stage makes
        posture = arm.posture()
        for name in ("wrist.flexion", "wrist.abduction"):
            posture.set_value(name, check.asked[k, arm.dof_index(name)])
        assert check.given[k, abduction] == pytest.approx(posture.limits("wrist.abduction")[0])


@pytest.mark.parametrize("lane", [True, False], ids=["one posture", "batch"])
@pytest.mark.parametrize("body_name, dof", [("arm", "elbow.flexion"), ("knee", "femur_tibia.flexion")])
@pytest.mark.parametrize("by_param", [False, True], ids=["value", "parameter"])
def test_a_request_of_nan_is_refused_naming_the_dof(request, lane, body_name, dof, by_param):
    """NaN passes every limit test (each comparison is False) and every clamp and pace keeps it:
    on the arm it became the posture before, without a word; on the knee (no Modifier) it
    reached the ticks, where it cannot be rounded. The guard refuses it instead."""
    body, calibration = request.getfixturevalue(body_name), request.getfixturevalue(f"{body_name}_calibration")
    guard = Guard(body, calibration, rate_hz=RATE_HZ)
    guard.start(body.rest_values)
    if not lane:
        guard._lane = None
    requests, flags = body.rest_values.copy(), np.zeros(len(body.dof_names), dtype=bool)
    requests[body.dof_index(dof)], flags[body.dof_index(dof)] = np.nan, by_param
    with pytest.raises(GuardError, match=rf"^{dof}: the value asked for is not a number \(NaN\): nothing is sent"):
        guard.step(requests, flags)
    requests[body.dof_index(dof)] = 0.5 if by_param else 30.0
    assert guard.step(requests, flags).goals  # the guard still works


@pytest.mark.parametrize("rate_hz", [0.0, -1.0, np.inf, np.nan])
def test_a_rate_must_be_positive_and_finite(arm, arm_calibration, rate_hz):
    with pytest.raises(ValueError, match="rate_hz must be a positive finite number"):
        Guard(arm, arm_calibration, rate_hz=rate_hz)
