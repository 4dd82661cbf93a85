"""The play loop: a motion at the rig's fixed rate, recording as it goes.

Tick k plays the motion at its own time k / rate_hz on the rig's one schedule (rigbridge.rig.
ticker: overruns counted, missed ticks skipped), so a late tick never slows the motion down.
Any fault ends the loop; the rig's stop policy is applied and the recording keeps every sample
up to the last tick.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Callable
from pathlib import Path

from rigbridge.errors import BusError, LimitError, RigFault
from rigbridge.motion import Motion, Trajectory
from rigbridge.rig.recorder import Recorder
from rigbridge.rig.rig import Rig, RunStats, Tick, Upcoming
from rigbridge.rig.ticker import Ticker, collector_paused

LOG = logging.getLogger("rigbridge.rig")
Progress = Callable[[int, int], None]  # (ticks done, ticks in all)


@collector_paused()  # no garbage collection stalls a tick (rigbridge.rig.ticker)
def play(rig: Rig, motion: Motion, *, record: str | Path | None = None, speed: float = 1.0,
         progress: Progress | None = None, on_tick: Callable[[Tick], None] | None = None,
         lead_in: bool = True) -> RunStats:
    """Play ``motion`` on ``rig`` at ``rig.rate_hz``; ``speed`` < 1 plays it slower.

    With ``lead_in`` the rig first moves, through the guard and unrecorded, to the motion's
    first posture, so the run does not begin with a jump or a chase.
    ``on_tick`` sees every tick (asked, sent, measured) as it happens, e.g. for a live view.
    Raises RigFault (with ``.stats``) when the run stops on a fault or an interrupt.
    """
    if not speed > 0:
        raise ValueError(f"speed must be positive, not {speed}")
    trajectory = Trajectory(motion, rig.body)
    for name in rig.unmoved(motion):
        LOG.warning("motion %r sets %s, which is passive (no servo): nothing moves it", motion.name, name)
    total = math.floor(motion.duration_s / speed * rig.rate_hz + 1e-9) + 1
    stats = RunStats()
    recorder = Recorder(record, rig.body.dof_names) if record is not None else None
    trips_before = rig.watchdog_trips
    ticker: Ticker | None = None
    try:
        if lead_in:  # from wherever the joints are to where the motion starts, through the guard
            rig.command(trajectory.posture(trajectory.start_s))
            rig.guard.clear_audit()  # the summary is the motion's; the first tick clamps again if need be
        rig.start_commanding()
        ticker = Ticker(rig.clock, rig.rate_hz, last=total - 1)
        def time_of(index: int) -> float:
            return trajectory.start_s + index * ticker.period_s * speed

        def request_at(index: int) -> Upcoming:
            t_s = time_of(index)
            requests, by_param = trajectory.request_at(t_s)  # plain floats: the guard's one-posture lane
            return Upcoming(requests, by_param, t_s)

        upcoming: Upcoming | None = None
        while not ticker.done:
            slot = ticker.wait()
            if upcoming is None or upcoming.t_s != time_of(slot.index):  # the first tick, or one after a skip
                upcoming = request_at(slot.index)
            now = upcoming
            # The next tick's request, so that the rig plans it while this tick's replies arrive.
            upcoming = request_at(slot.index + 1) if slot.index < total - 1 else None
            t_s = now.t_s
            tick = rig.tick(now.requests, now.by_param, t_s, upcoming=upcoming)
            stats.ticks += 1
            stats.track(rig.body.dof_names, tick.sent, tick.measured)
            if recorder is not None:
                recorder.row(t_s, tick.asked, tick.sent, tick.measured)
            if on_tick is not None:
                on_tick(tick)
            if progress is not None:
                progress(slot.index + 1, total)
    except (BusError, RigFault, KeyboardInterrupt) as cause:
        fault = rig.stop_for(cause)
        stats.stopped_by = fault.reason
        fault.stats = stats
        raise fault from None
    except LimitError as refusal:  # strict mode: stop the servos, then say why, with the run so far
        rig.stop()
        stats.stopped_by = "refused"
        refusal.stats = stats
        raise
    except BaseException:
        rig.stop()
        raise
    finally:
        if ticker is not None:
            stats.overruns, stats.missed, stats.worst_late_s = ticker.overruns, ticker.missed, ticker.worst_late_s
        stats.watchdog_trips = rig.watchdog_trips - trips_before
        if recorder is not None:
            recorder.close()
    rig.stop()
    return stats
