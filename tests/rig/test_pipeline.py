"""Planning while the wire works: the next tick's command is planned while this tick's status
packets arrive, and what goes out is exactly what planning it on time would send."""

from __future__ import annotations

import numpy as np
import pytest

from rigbridge.motion import Trajectory
from rigbridge.rig.rig import Upcoming

TICKS = 250


def stream_motion(rig, motion, *, ahead: bool, stall_at: int | None = None):
    """Tick through a motion as the player does, with or without the next request given."""
    trajectory = Trajectory(motion, rig.body)
    period = 1.0 / rig.rate_hz

    def request(k: int) -> Upcoming:
        requests, by_param = trajectory.requests(np.array((k * period,)))
        return Upcoming(requests[0], by_param, k * period)

    sent = []
    for k in range(TICKS):
        now = request(k)
        tick = rig.tick(now.requests, now.by_param, now.t_s, upcoming=request(k + 1) if ahead else None)
        sent.append(tick.sent)
        rig.clock.sleep(period)
        if k == stall_at:
            rig.clock.sleep(0.6)  # a stall that trips the watchdog: the guard restarts, the plan is stale
    return np.array(sent), dict(rig.guard.counts)


@pytest.mark.parametrize("stall_at", [None, 120])
def test_planning_ahead_sends_what_planning_on_time_sends(open_knee, knee_cycle, stall_at):
    rig, _ = open_knee(torque=True)
    on_time, on_time_counts = stream_motion(rig, knee_cycle, ahead=False, stall_at=stall_at)
    rig, _ = open_knee(torque=True)
    ahead, ahead_counts = stream_motion(rig, knee_cycle, ahead=True, stall_at=stall_at)
    np.testing.assert_array_equal(ahead, on_time)
    assert ahead_counts == on_time_counts  # every intervention counted once, as sent


def test_the_next_tick_is_planned_while_the_replies_are_on_the_wire(open_knee, knee_cycle):
    rig, _ = open_knee(torque=True)
    reading = False
    planned_while_reading = 0
    sync_read, plan = rig.bus.sync_read, rig.guard.plan

    def watched_read(*args, **kwargs):
        nonlocal reading
        reading = True
        try:
            return sync_read(*args, **kwargs)
        finally:
            reading = False

    def watched_plan(*args, **kwargs):
        nonlocal planned_while_reading
        planned_while_reading += reading
        return plan(*args, **kwargs)

    rig.bus.sync_read = watched_read  # type: ignore[method-assign]
    rig.guard.plan = watched_plan  # type: ignore[method-assign]
    stats = rig.play(knee_cycle, lead_in=False)
    assert planned_while_reading >= stats.ticks - 1  # every tick but the first was planned on the wire


def test_a_refusal_planned_ahead_is_raised_at_its_own_tick(open_knee, knee):
    from rigbridge.errors import LimitError

    rig, _ = open_knee(torque=True, strict=True)
    fine, _ = knee.posture().update(values={"femur_tibia.flexion": 10}).requests()
    too_far, _ = knee.posture().update(values={"femur_tibia.flexion": 10}).requests()
    too_far = too_far.copy()
    too_far[knee.dof_index("femur_tibia.flexion")] = 150.0
    rig.tick(fine, None, 0.0, upcoming=Upcoming(too_far, None, 0.01))  # the refusal is planned, not raised
    with pytest.raises(LimitError, match="femur_tibia.flexion = 150"):
        rig.tick(too_far, None, 0.01)
