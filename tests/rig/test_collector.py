"""The garbage collector while a rig moves: off during a motion or a move (a collection would
stall a tick), on again afterwards whatever ended the loop, and safe to be off because a rig's
ticks make no reference cycles, so nothing they allocate waits for a collection."""

from __future__ import annotations

import gc

import pytest

from rigbridge import data
from rigbridge.errors import RigFault
from rigbridge.formats import load_motion
from rigbridge.formats.calibration_xml import load_calibration
from rigbridge.rig import Rig


@pytest.fixture
def collector_on():
    """The collector on at the start, and as the test found it at the end."""
    was = gc.isenabled()
    gc.enable()
    yield
    gc.enable() if was else gc.disable()


@pytest.mark.parametrize("name,motion_name", [("knee", "knee_flexion_cycle"), ("arm", "wrist_circumduction")])
def test_a_motion_makes_no_reference_cycles(name, motion_name, request, virtual_rig_bus, stepped_clock,
                                            collector_on):
    """Everything a motion's ticks allocate (guard, bus, virtual servos, the arm's Modifier at
    work) is freed by reference counting: with the collector off, nothing is left for it."""
    body = request.getfixturevalue(name)
    rig = Rig.open(body, load_calibration(data.path(f"{name}_calibration"), body), virtual_rig_bus(name),
                   clock=stepped_clock, torque=True)
    motion = load_motion(data.path(motion_name), body)
    rig.play(motion)  # once for what is built on first use
    gc.collect()
    gc.disable()  # until the count below: else a collection as play ends would take what it left
    stats = rig.play(motion)
    assert stats.ticks > 100
    assert gc.collect() == 0  # unreachable objects found: none came from the motion


def test_retried_replies_make_no_reference_cycles(open_knee, knee_cycle, collector_on):
    """Replies lost now and then (the soak's faults): the retries leave nothing for the collector either."""
    rig, virtual = open_knee(torque=True)
    ticks = [0]

    def drop_a_reply(tick):
        ticks[0] += 1
        if ticks[0] % 40 == 0:
            virtual.faults_of(1 + ticks[0] // 40 % 3).drop_replies = 1

    rig.play(knee_cycle, on_tick=drop_a_reply)
    gc.collect()
    gc.disable()
    timeouts = rig.bus.counters["timeouts"]
    rig.play(knee_cycle, on_tick=drop_a_reply)
    assert rig.bus.counters["timeouts"] - timeouts >= 5  # replies were lost and retried
    assert gc.collect() == 0


def test_the_collector_is_off_while_a_motion_plays_and_on_after(open_knee, knee_cycle, collector_on):
    rig, _ = open_knee(torque=True)
    seen = []
    rig.play(knee_cycle, on_tick=lambda tick: seen.append(gc.isenabled()))
    assert seen and not any(seen)
    assert gc.isenabled()
    rig.command({"femur_tibia.flexion": 30.0})
    assert gc.isenabled()


def test_a_run_that_stops_on_a_fault_turns_the_collector_back_on(open_knee, knee_cycle, collector_on):
    rig, _ = open_knee(torque=True)

    def interrupt(tick):
        if tick.t_s >= 0.5:
            raise KeyboardInterrupt

    with pytest.raises(RigFault):
        rig.play(knee_cycle, on_tick=interrupt)
    assert gc.isenabled()


def test_a_collector_the_caller_turned_off_stays_off(open_knee, knee_cycle, collector_on):
    rig, _ = open_knee(torque=True)
    gc.disable()
    rig.play(knee_cycle)
    assert not gc.isenabled()
