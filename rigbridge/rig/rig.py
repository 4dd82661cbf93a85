"""Rig = Body + Calibration + ServoBus + Guard: command a posture, read one back, play a motion.

Every Goal Position a rig sends has come through its guard (rigbridge.guard); there is no
other path to the servos. ``Rig.open`` checks the servos against the calibration and sets them
up; torque goes on only when asked (``torque=True`` or ``rig.torque(True)``).

The Bus Watchdog is the dead-man stop: armed while the rig commands (``command``, ``play``, a
stream of ``tick`` calls), disarmed while it idles, so an idle rig never trips it. A tick that
comes after a pause longer than half the watchdog's time first asks the servos whether it
tripped; a tripped one is cleared and armed again, with a warning, and the guard restarts from
where the joints stopped (``watchdog_policy="resume"``), or the rig raises a RigFault that names
the servo and the pause (``"fault"``, and always when torque is off or a servo reports an alarm).
"""

from __future__ import annotations

import logging
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from rigbridge.calibration import Calibration, check_calibration
from rigbridge.errors import BusError, RigbridgeError, RigFault, ServoTimeout
from rigbridge.guard import Command, Flags, Guard, Requests
from rigbridge.guard.guard import checked_rate_hz
from rigbridge.model import Body, Posture
from rigbridge.rig.clock import Clock, SystemClock
from rigbridge.rig.connect import arm_watchdogs, check_servos, configure, disarm_watchdogs, wire_note
from rigbridge.rig.measured import compile_measure
from rigbridge.rig.ticker import Ticker, collector_paused
from rigbridge.servo.bus import ServoBus
from rigbridge.servo.setup import WATCHDOG_TRIPPED

if TYPE_CHECKING:
    from rigbridge.motion import Motion

LOG = logging.getLogger("rigbridge.rig")
DEFAULT_RATE_HZ = 100.0
STOP_POLICIES = ("hold", "torque_off")
WATCHDOG_POLICIES = ("resume", "fault")
SETTLE_TICKS = 0.5  # a posture is reached when every servo is this close to its goal
# ... or blocked when no servo has moved, and the command not changed, for this many control ticks
# and at least STILL_S (5 ticks at 200 Hz; at kHz rates a servo needs longer than 5 ticks to start)
STILL_TICKS, STILL_S = 5, 0.025


@dataclass
class Tick:
    """One control tick: the time, and every Dof as asked, as sent and as measured."""

    t_s: float
    asked: np.ndarray
    sent: np.ndarray
    measured: np.ndarray


@dataclass(frozen=True)
class Upcoming:
    """The request of the tick after this one, for the rig to plan while the wire works."""

    requests: Requests
    by_param: Flags
    t_s: float

    def same_as(self, requests: Requests, by_param: Flags, t_s: float) -> bool:
        if t_s != self.t_s:
            return False
        if isinstance(requests, list) and isinstance(self.requests, list):  # the play loop's plain floats
            same_flags = by_param is self.by_param or (
                isinstance(by_param, list) and isinstance(self.by_param, list) and by_param == self.by_param)
            return same_flags and requests == self.requests
        if by_param is None or self.by_param is None:
            if by_param is not self.by_param:
                return False
        elif not np.array_equal(by_param, self.by_param):
            return False
        return bool(np.array_equal(requests, self.requests, equal_nan=True))


@dataclass(frozen=True)
class _Planned:
    request: Upcoming
    outcome: Command | BaseException
    version: int  # the guard's state it was planned from


@dataclass
class RunStats:
    """What a run did: ticks, overruns (ticks that finished after their deadline), the guard's
    interventions and the tracking error (measured - sent) of every measured Dof."""

    ticks: int = 0
    overruns: int = 0
    missed: int = 0  # ticks skipped because the loop fell more than a period behind
    worst_late_s: float = 0.0
    watchdog_trips: int = 0  # pauses that tripped a Bus Watchdog, cleared and resumed from
    stopped_by: str | None = None
    # per measured Dof: [samples, sum of squared errors, largest absolute error]; running sums,
    # so an hour-long run takes no more memory than a short one
    errors: dict[str, list[float]] = field(default_factory=dict)

    def track(self, names: tuple[str, ...], sent: np.ndarray, measured: np.ndarray) -> None:
        for name, s, m in zip(names, sent.tolist(), measured.tolist()):
            if m == m:  # not NaN: this Dof is measured
                error = abs(m - s)
                running = self.errors.get(name)
                if running is None:
                    self.errors[name] = [1.0, error * error, error]
                else:
                    running[0] += 1.0
                    running[1] += error * error
                    running[2] = max(running[2], error)

    def tracking(self) -> dict[str, tuple[float, float]]:
        """Per measured Dof: (RMS, largest absolute) tracking error."""
        return {n: (math.sqrt(total / count), largest) for n, (count, total, largest) in self.errors.items()}

    def __repr__(self) -> str:
        """One line: the counts, and the worst tracking error of each Dof (not the running sums)."""
        worst = ", ".join(f"{name} {largest:.3g}" for name, (_, largest) in self.tracking().items())
        stopped = f", stopped_by={self.stopped_by!r}" if self.stopped_by else ""
        return (f"RunStats(ticks={self.ticks}, overruns={self.overruns}, missed={self.missed}, worst_late_ms="
                f"{self.worst_late_s * 1000:.3g}, watchdog_trips={self.watchdog_trips}{stopped}, "
                f"worst_error={{{worst}}})")


class Rig:
    def __init__(self, body: Body, calibration: Calibration, bus: ServoBus, guard: Guard, *,
                 rate_hz: float, stop_policy: str, watchdog_ms: float, clock: Clock,
                 watchdog_policy: str = "resume"):
        self.body = body
        self.calibration = calibration
        self.bus = bus
        self.guard = guard
        self.rate_hz = rate_hz
        self.stop_policy = stop_policy
        self.watchdog_ms = watchdog_ms
        self.watchdog_policy = watchdog_policy
        self.clock = clock
        self.notes: list[str] = []  # what opening, running and closing did (said each time)
        self.advice: list[str] = []  # lasting conditions of the rig (said once per rig by the CLI)
        self.ids = calibration.ids
        self._maps = [(body.dof_index(s.dof), s) for s in calibration.servos]
        # per Dof: an independent Dof that a servo measures
        self._measures_independent = [not body.is_driven(n) and n in calibration.dofs for n in body.dof_names]
        self._measured = compile_measure(body, calibration)
        self._watched = tuple(sid for sid in self.ids if bus.profile(sid).has("Bus Watchdog"))
        # A pause longer than this between two ticks may have tripped a watchdog: ask first.
        self._pause_s = watchdog_ms / 2000.0 if watchdog_ms > 0 and self._watched else math.inf
        self._armed = False
        self._last_packet_s: float | None = None  # clock time just before the last tick's packets
        self.watchdog_trips = 0
        self._planned: _Planned | None = None  # the next tick's command, planned ahead
        self.closed = False

    @classmethod
    def open(cls, body: Body, calibration: Calibration, bus: ServoBus, *, rate_hz: float = DEFAULT_RATE_HZ,
             strict: bool = False, stop_policy: str = "hold", torque: bool = False, watchdog_ms: float | None = None,
             watchdog_policy: str = "resume",
             velocity_limits: Mapping[str, float] | None = None,
             acceleration_limits: Mapping[str, float] | None = None, clock: Clock | None = None,
             calibration_source: str = "the calibration") -> Rig:
        """Check the calibration against the body and the servos, set the servos up, and start
        the guard from where the joints are now."""
        if stop_policy not in STOP_POLICIES:
            raise ValueError(f"stop_policy must be one of {STOP_POLICIES}, not {stop_policy!r}")
        if watchdog_policy not in WATCHDOG_POLICIES:
            raise ValueError(f"watchdog_policy must be one of {WATCHDOG_POLICIES}, not {watchdog_policy!r}")
        checked_rate_hz(rate_hz)
        check_calibration(calibration, body)
        clock = clock or SystemClock()
        if clock.steps_virtual_time and not bus.is_virtual:
            # Its sleeps do not wait: real servos would get ticks back to back, far too fast.
            raise ValueError("a stepped clock drives virtual servos only; on real servos use the real clock "
                             "(the rig_clock fixture gives the right one)")
        servo_limits = check_servos(calibration, bus, calibration_source)
        period_ms = max(1, round(1000.0 / rate_hz))
        # Long enough to ride out a slow tick, short enough that a dead host stops the rig.
        watchdog_ms = watchdog_ms if watchdog_ms is not None else max(100.0, 10 * period_ms)
        guard = Guard(body, calibration, rate_hz=rate_hz, strict=strict, velocity_limits=velocity_limits,
                      acceleration_limits=acceleration_limits, servo_limits=servo_limits)
        rig = cls(body, calibration, bus, guard, rate_hz=rate_hz, stop_policy=stop_policy,
                  watchdog_ms=watchdog_ms, watchdog_policy=watchdog_policy, clock=clock)
        rig.notes += configure(calibration, bus, period_ms=period_ms)
        too_slow = bus.wire_timing and wire_note(len(calibration.servos), bus.baud, rate_hz)
        if too_slow:
            rig.advice.append(too_slow)
        guard.start(rig._measure(rig._read_ticks(), body.rest_values))
        if torque:
            rig.torque(True)
        return rig

    # ---- servos -----------------------------------------------------------------------------

    def torque(self, on: bool) -> None:
        for sid in self.ids:
            self.bus.torque(sid, on)

    def _read_ticks(self) -> dict[int, int]:
        ticks = self.bus.sync_read("Present Position", self.ids)
        self._check_alerts()
        return ticks

    def _check_alerts(self) -> None:
        alerts = self.bus.alerts
        if alerts:
            troubled = [sid for sid in self.ids if alerts.get(sid)]
            if troubled:
                raise self._hardware_fault(troubled[0], list(alerts[troubled[0]]))

    def _dof_of(self, sid: int) -> str:
        return self.calibration.dofs[self.ids.index(sid)]

    def _hardware_fault(self, sid: int, errors: list[str]) -> RigFault:
        """The Alert bit: a shutdown (torque off), or an error the Shutdown mask lets pass."""
        try:
            shut_down = not self.bus.read("Torque Enable", sid)
        except BusError:
            shut_down = True
        if shut_down:
            what = f"it has shut down; find the cause, then rigbridge servo reboot {sid}"
        else:
            what = (f"its torque is still on, but the run stops to be safe; find the cause (rigbridge servo "
                    f"reboot {sid} clears the error)")
        return RigFault(f"servo {sid} ({self._dof_of(sid)}) reports {', '.join(errors)}: {what}", "hardware error",
                        sid)

    def _torque_fault(self, sid: int) -> RigFault:
        return RigFault(f"torque is off on servo {sid} ({self._dof_of(sid)}): it cannot move (Rig.open(..., "
                        f"torque=True), or `rigbridge servo torque {sid} on`)", "torque off", sid)

    def _measure(self, ticks: Mapping[int, int], sent: np.ndarray) -> np.ndarray:
        """Every Dof as measured: servos through the inverse calibration, driven Dofs without a
        servo from their measured drivers, passive Dofs unknown (NaN) (rigbridge.rig.measured)."""
        return np.array(self._measured(ticks, sent.tolist()))

    def read(self) -> dict[str, float]:
        """The measured posture: every Dof that a servo measures or that follows one."""
        measured = self._measure(self._read_ticks(), self._last_sent())
        return {n: float(v) for n, v in zip(self.body.dof_names, measured) if v == v}

    def _last_sent(self) -> np.ndarray:
        last = self.guard.last
        if last is None:
            raise RuntimeError("the guard has not started: open rigs with Rig.open")
        return last

    # ---- one tick ---------------------------------------------------------------------------

    def tick(self, requests: Requests, by_param: Flags, t_s: float, *,
             upcoming: Upcoming | None = None) -> Tick:
        """Guard, send, read back: the one path from a wanted posture to the servos.

        Call it at the control rate to stream a posture (a live window, a remote client). The
        first tick arms the Bus Watchdog; a tick after a pause first checks it (module doc).
        ``upcoming`` is the next tick's request, when the caller knows it (a motion does): its
        command is planned while this tick's status packets are on the wire, and sent by the
        next tick if nothing has changed the guard's state in between (else planned again).
        """
        if not self._armed:
            self._arm()
        command = self._planned_command(requests, by_param, t_s)
        # Checked after the guard's work, right before sending: the silence the servos count
        # runs from the last packet they got to the one about to go.
        now_s = self.clock.now_s()
        if self._last_packet_s is not None and now_s - self._last_packet_s > self._pause_s:
            if self._after_pause(now_s - self._last_packet_s):
                command = self.guard.plan(requests, by_param, t_s)  # from where the joints stopped
            now_s = self.clock.now_s()
        self.guard.commit(command)
        self._last_packet_s = now_s
        self.bus.sync_write("Goal Position", command.goals)
        self._planned = None
        plan_next = None if upcoming is None else (lambda: self._plan_ahead(upcoming))
        ticks = self.bus.sync_read("Present Position", self.ids, while_waiting=plan_next)
        self._check_alerts()
        measured = self._measure(ticks, command.values)
        return Tick(t_s, command.asked if command.asked is not None else command.values, command.values, measured)

    def _planned_command(self, requests: Requests, by_param: Flags, t_s: float) -> Command:
        """The command planned ahead for this very request, if the guard is still in the state
        it was planned from; else a new plan."""
        ahead, self._planned = self._planned, None
        if ahead is not None and ahead.version == self.guard.version and ahead.request.same_as(requests, by_param, t_s):
            if isinstance(ahead.outcome, BaseException):
                raise ahead.outcome  # e.g. a refusal in strict mode, met when its tick comes
            return ahead.outcome
        return self.guard.plan(requests, by_param, t_s)

    def _plan_ahead(self, upcoming: Upcoming) -> None:
        """While the status packets arrive: the next tick's command, from the state just sent."""
        outcome: Command | BaseException
        try:
            outcome = self.guard.plan(upcoming.requests, upcoming.by_param, upcoming.t_s)
        except RigbridgeError as refusal:
            outcome = refusal
        self._planned = _Planned(upcoming, outcome, self.guard.version)

    def _after_pause(self, pause_s: float) -> bool:
        """Ask the watchdogs whether the pause tripped them; if so, clear and re-arm them and
        restart the guard from where the joints stopped (True), or raise (module doc)."""
        tripped = [sid for sid in self._watched if int(self.bus.read("Bus Watchdog", sid)) == WATCHDOG_TRIPPED]
        if not tripped:
            return False
        sid = tripped[0]
        what = (f"the Bus Watchdog of servo {sid} ({self._dof_of(sid)}) stopped its motor: {pause_s * 1000:.0f} ms "
                f"passed between two ticks, more than its {self.watchdog_ms:g} ms")
        if self.watchdog_policy == "fault":
            raise RigFault(f"{what}; the rig stops (watchdog_policy 'fault')", "watchdog", sid)
        for other in tripped:
            if not self.bus.read("Torque Enable", other):
                raise RigFault(f"{what}, and torque is off on servo {other}: it cannot resume", "watchdog", other)
        for other in tripped:
            self.bus.set_watchdog(other, self.watchdog_ms)  # clears the trip (-1), then arms it again
        self.guard.start(self._measure(self._read_ticks(), self._last_sent()))  # no jump: from where it stopped
        self.watchdog_trips += 1
        note = f"{what}; cleared and armed again, resuming from where the joints stopped"
        LOG.warning(note)
        self.notes.append(note)
        return True

    @collector_paused()  # no garbage collection stalls a tick (rigbridge.rig.ticker)
    def command(self, posture: Posture | Mapping[str, float], *, timeout_s: float = 10.0) -> dict[str, float]:
        """Move to a posture through the guard, at the control rate, and wait until the servos
        are there; returns the measured posture. A Mapping gives values by Dof name. The
        watchdogs are armed while it moves and disarmed once it is there (the servos hold)."""
        requests, by_param = self._requests_of(posture)
        ticker = Ticker(self.clock, self.rate_hz)
        still_ticks = max(STILL_TICKS, math.ceil(STILL_S * self.rate_hz - 1e-9))
        self._arm()
        try:
            still, previous = 0, None  # the tick before: (measured, sent)
            while True:
                slot = ticker.wait()
                tick = self.tick(requests, by_param, t_s=slot.t_s)
                # Still: the servos stopped short (a load, a stop) and will not get closer. A
                # command that just changed (the last sub-tick steps of a fast rate) restarts it.
                same = (previous is not None and np.array_equal(previous[0], tick.measured, equal_nan=True)
                        and np.array_equal(previous[1], tick.sent))
                still, previous = (still + 1 if same else 0), (tick.measured, tick.sent)
                if self.guard.reached(requests, by_param) and self._settled(tick):
                    reached = self.read()
                    self._disarm()
                    return reached
                if self.guard.reached(requests, by_param) and still >= still_ticks:
                    raise self._blocked(tick)
                if slot.t_s > timeout_s:
                    raise RigFault(f"the rig did not reach the posture in {timeout_s:g} s; measured: "
                                   + ", ".join(f"{n} {v:.2f}" for n, v in self.read().items()), "timeout")
        except (BusError, KeyboardInterrupt) as e:
            raise self.stop_for(e) from None
        except BaseException:  # e.g. a LimitError in strict mode: stop the servos, then say why
            self.stop()
            raise

    def _requests_of(self, posture: Posture | Mapping[str, float]) -> tuple[np.ndarray, np.ndarray | None]:
        if not isinstance(posture, Posture):
            posture = self.body.posture().update(values=posture)
        return posture.requests()

    def _blocked(self, tick: Tick) -> RigFault:
        """The servos stopped short: stop pushing (the goal becomes where they are), then say
        why: torque off, a tripped watchdog, or, only when neither explains it, a blockage."""
        short = [(i, self.body.dof_names[i], tick.measured[i], tick.sent[i]) for i in self._off_goal(tick)]
        where = np.where(self._measures_independent, tick.measured, tick.sent)
        # The joints are already there: the guard starts again from them, and the goal follows.
        self.guard.start(np.where(np.isnan(tick.measured), tick.sent, tick.measured))
        self.tick(where, None, tick.t_s)
        servo_of = {i: servo.servo_id for i, servo in self._maps}
        for i, *_ in short:
            sid = servo_of[i]
            if not self.bus.read("Torque Enable", sid):
                return self._torque_fault(sid)
            if sid in self._watched and int(self.bus.read("Bus Watchdog", sid)) == WATCHDOG_TRIPPED:
                return RigFault(f"the Bus Watchdog of servo {sid} ({self._dof_of(sid)}) has stopped its motor",
                                "watchdog", sid)
        _, name, measured, sent = short[0]
        unit = self.body.dof(name).unit
        return RigFault(f"{name} stopped at {measured:.1f} {unit}, short of {sent:.1f}: something blocks the joint "
                        "(a stop, a load, a cable); it is held where it stopped", "blocked")

    def arrived(self, tick: Tick, requests: Requests, by_param: Flags) -> bool:
        """Whether a stream of ticks towards ``requests`` is done: the guard sends the request
        whole and the servos stand at what was sent (as ``command`` decides)."""
        return self.guard.reached(requests, by_param) and self._settled(tick)

    def _settled(self, tick: Tick) -> bool:
        return not self._off_goal(tick)

    def _off_goal(self, tick: Tick) -> list[int]:
        """The servo-driven Dofs measured further than SETTLE_TICKS from what was sent."""
        one_tick = 2 * self.guard.step_tolerance  # the guard's tolerance is half a tick
        return [i for i, _ in self._maps
                if abs(tick.measured[i] - tick.sent[i]) > SETTLE_TICKS * one_tick[i] + 1e-9]

    def unmoved(self, motion: Motion) -> list[str]:
        """The Dofs a motion sets that no servo moves (declared passive): it asks in vain."""
        return [name for name in motion.dof_names if name in self.calibration.passive]

    def play(self, motion: Motion, rate_hz: float | None = None, **options) -> RunStats:
        """Play a motion at ``rate_hz`` (default: the rig's); see rigbridge.rig.player.play."""
        from rigbridge.rig.player import play  # the player builds on this module

        if rate_hz is not None and rate_hz != self.rate_hz:
            self.set_rate(rate_hz)
        return play(self, motion, **options)

    def set_rate(self, rate_hz: float) -> None:
        """Another control rate: the guard's tick and the servos' profile time follow."""
        self.guard.set_rate(rate_hz)
        self.rate_hz = rate_hz
        period_ms = max(1, round(1000.0 / rate_hz))
        for sid in self.ids:
            if self.bus.profile(sid).has("Drive Mode"):
                self.bus.set_profile(sid, velocity=period_ms, acceleration=0)

    # ---- stopping ---------------------------------------------------------------------------

    def start_commanding(self) -> None:
        """Arm the watchdogs now (``command``, ``play`` and the first streamed ``tick`` do)."""
        self._arm()

    def _arm(self) -> None:
        self.notes += arm_watchdogs(self.calibration, self.bus, self.watchdog_ms)
        self._armed = True
        self._last_packet_s = None  # armed just now: no pause to account for

    def _disarm(self) -> None:
        self.notes += disarm_watchdogs(self.calibration, self.bus)
        self._armed = False

    def stop_for(self, cause: BaseException) -> RigFault:
        """Stop (see ``stop``) because of ``cause``; returns the RigFault it stands for."""
        self.stop()
        return _fault_of(cause, self.calibration)

    def stop(self) -> None:
        """Stop commanding and apply the stop policy to every servo that still answers."""
        self._armed = False
        for sid in self.ids:
            try:
                if self.stop_policy == "torque_off":
                    self.bus.torque(sid, False)
                elif sid in self._watched:
                    self.bus.set_watchdog(sid, 0)  # hold where it is, and accept the next command
            except BusError as e:
                self.notes.append(f"servo {sid}: could not apply the stop policy: {e}")

    def close(self) -> None:
        """Disarm the watchdogs (servos hold); the bus stays open, it belongs to the caller."""
        if not self.closed:
            self.closed = True
            try:
                self._disarm()
            except BusError as e:
                self.notes.append(f"could not disarm the bus watchdogs: {e}")

    def __enter__(self) -> Rig:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def _fault_of(cause: BaseException, calibration: Calibration) -> RigFault:
    if isinstance(cause, RigFault):
        return cause
    if isinstance(cause, KeyboardInterrupt):
        return RigFault("interrupted (Ctrl-C or SIGTERM): the rig stopped", "interrupted")
    if isinstance(cause, ServoTimeout) and cause.servo_id is not None:
        sid = cause.servo_id
        dof = calibration.dofs[calibration.ids.index(sid)] if sid in calibration.ids else "?"
        return RigFault(f"servo {sid} ({dof}) stopped answering: {cause}", "servo lost", sid)
    if isinstance(cause, BusError):
        return RigFault(f"the bus failed: {cause}", "bus error", cause.servo_id)
    return RigFault(str(cause), "error")
