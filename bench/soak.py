"""Soak: the knee played motion after motion on the virtual rig for minutes, with replies dropped.

    python bench/soak.py --minutes M [--rate HZ] [--drop P] [--seed N] [--timeout-ms MS] [--retries N]
                         [--every S] [--json FILE] [--trace-memory [FRAMES]]

The bundled knee (body, knee_calibration, knee_flexion_cycle: 4 s) is played over and over by
``Rig.open`` + ``rig.play`` on the bundled virtual knee rig (sim/rigs/knee.toml) moved to 1 Mbps
with ``wire_timing = true``, as bench/play_loop.py's target run: every byte takes its wire
time, on the real clock, so the loop, the SDK's reply waits and its retries run as they would
on a cable (the factory 57600 baud would take 16 ms of wire a cycle: no 200 Hz there).

A fraction ``--drop`` of the servos' replies is dropped through the sim's own fault
injection: just before the sim sends a reply, with that probability (``random.Random(seed)``)
the servo's ``Faults.drop_replies`` is set to 1, and the sim drops the reply. Dropping starts
after a warm-up run (which also settles the bus's Fast Sync Read probe, a single try).

A line at the start (after the warm-up), about every ``--every`` seconds (default 60) and at
the end: runs, ticks, missed ticks, overruns and the latest tick start (the player's RunStats,
summed), replies the sim sent and dropped, the drops the bus retried and the ones it gave up on
that were reported (the run stopped by a fault, or a note of the rig), runs stopped by a fault,
"late" failures (no drop, but the reply came after the wait or cut short: the host stalled
longer than the wait; retried like a drop), the resident memory (VmRSS from /proc/self/status)
and Python's live memory blocks (``sys.getallocatedblocks()``) since the start. A fault that
stops a run is reported and the soak goes on with the next run (ten in a row stop it); any
other exception is a crash and ends it.

Verdict (exit status 1 if not met): every dropped reply was retried or reported (``injected ==
retried + reported``; a failure the bus gave up on counts as reported when its run was stopped
by a fault or left a note), no late failure went unreported either, and the RSS grew by less
than 5 MB from the start line to the end. ``--trace-memory`` also runs tracemalloc from the
start line on and prints at the end how much the live allocations grew from the start and from
the first periodic line (the steady state), with the allocation sites that grew most (per tick
and per minute). Tracing makes every allocation slow: ticks take several times their period,
so the timing numbers of a traced run are not the real ones (nor are the faults they cause).
"""

from __future__ import annotations

import argparse
import gc
import json
import math
import random
import sys
import tempfile
import time
import traceback
import tracemalloc
from collections import Counter
from dataclasses import asdict, dataclass, field
from pathlib import Path

from play_loop import FAST, knee_rig, knee_sweep

from rigbridge import data, load_body, load_motion
from rigbridge.errors import RigFault
from rigbridge.formats.calibration_xml import load_calibration
from rigbridge.motion import Motion
from rigbridge.rig.rig import Rig, RunStats
from rigbridge.servo.bus import open_bus

RATE_HZ = 200.0
DROP = 0.01
RETRIES = 2  # the bus's default: a transaction is tried up to 3 times
# The reply wait beyond the reply's own wire time (bus timeout_ms). The SDK's default allows
# 2 x 16 ms (an FTDI adapter's factory latency timer) + 2 ms = 34 ms: one lost reply would stall
# a 5 ms tick for seven periods. A real rig runs its adapter's latency timer at 1 ms (rigbridge
# warns when it is not), so a reply is in within ~1 ms of its last byte; the request's own bytes
# (with the Sync Write before it, 0.46 ms at 1 Mbps) are not in the SDK's allowance either: a
# good reply needs ~1.5 ms. 3 ms leaves 1.5 ms for a late wake-up of the host, and is the most
# that keeps a lost reply from costing an overrun at 200 Hz: a tick (1.4 ms, docs/benchmarks.md)
# + the wait (0.45 + 3 ms) + the retry (~1 ms) is ~6 ms, so the next tick starts ~1 ms late,
# under the half period (2.5 ms) that makes an overrun; with 5 ms every lost reply is one.
# Shorter, and host stalls of a millisecond or two fail replies that did come ("late" below).
TIMEOUT_MS = 3.0
RSS_LIMIT_MB = 5.0
EVERY_S = 60.0
FAULTS_IN_A_ROW = 10  # a rig that fails this many runs in a row is broken: the soak stops
TOP = 12  # tracemalloc: allocation sites shown
TRACE_FRAMES = 4  # tracemalloc: frames kept per allocation (the site and its callers)


def rss_mb() -> float:
    """Resident memory now (VmRSS), in MB; where there is no /proc, the peak (ru_maxrss)."""
    try:
        for text in Path("/proc/self/status").read_text().splitlines():
            if text.startswith("VmRSS:"):
                return int(text.split()[1]) / 1024
    except OSError:
        pass
    import resource

    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return peak / (1024 * 1024 if sys.platform == "darwin" else 1024)


class Dropper:
    """Drops a fraction of the virtual servos' replies through the sim's fault injection, and
    tells what became of each drop.

    The sim decides each reply in ``VirtualBus._send``; this wraps that call on the one bus (an
    instance attribute) and, before a reply, with probability ``fraction``, sets the servo's
    ``Faults.drop_replies`` to 1; a drop counts as injected once the sim has used it up. It also
    wraps ``VirtualBus.handle``, one call per request on the wire, to see what the bus counted
    (``bus.counters``: timeouts, corrupt replies, retries) after each request: a request tried
    once has one outcome, counted before the next request goes out (a retry is a new request).
    A failure after a request whose reply was dropped is the drop's (retried, or given up: the
    bus raised); any other failure is a reply that came but too late or cut short (the host
    stalled for longer than the reply wait), counted apart.
    """

    FAILURES = ("timeouts", "corrupt", "failed")

    def __init__(self, bus, fraction: float, seed: int):
        virtual = bus.virtual
        if not hasattr(virtual, "_send"):
            raise RuntimeError("the sim's VirtualBus has no _send any more: bench/soak.py's Dropper needs a new hook")
        self.virtual, self.counters = virtual, bus.counters
        self.fraction, self.random = fraction, random.Random(seed)
        self.on = False
        self.replies = 0  # replies the sim was about to send while dropping was on
        self.injected = 0  # of them, dropped
        self.outcomes: Counter[str] = Counter()  # "drop retried", "drop given up", "late retried", ...
        self._dropped = False  # the request in flight had a reply dropped
        self._seen = self._failures()
        send, handle = virtual._send, virtual.handle

        def dropping(servo, *args, **kwargs):
            if not self.on:
                return send(servo, *args, **kwargs)
            self.replies += 1
            faults = virtual.faults_of(servo.id)
            armed = not faults.drop_replies and self.random.random() < self.fraction
            if armed:
                faults.drop_replies = 1
            out = send(servo, *args, **kwargs)
            if armed:
                if faults.drop_replies:  # not used up (the sim changed?): take it back
                    faults.drop_replies = 0
                else:
                    self.injected += 1
                    self._dropped = True
            return out

        def handling(*args, **kwargs):
            self.settle()
            return handle(*args, **kwargs)

        virtual._send, virtual.handle = dropping, handling

    def _failures(self) -> tuple[int, int]:
        counters = self.counters
        return sum(counters[k] for k in self.FAILURES), counters["retries"]

    def settle(self) -> None:
        """Book what the bus counted since the last request went out against that request."""
        failures, retries = self._failures()
        failed, retried = failures - self._seen[0], retries - self._seen[1]
        self._seen = (failures, retries)
        dropped, self._dropped = self._dropped, False
        if not self.on and not dropped:
            return
        cause = "drop" if dropped else "late"
        if failed or dropped:
            self.outcomes[f"{cause} retried"] += min(retried, failed)
            self.outcomes[f"{cause} given up"] += failed - min(retried, failed)
            if dropped and not failed:
                self.outcomes["drop unnoticed"] += 1  # the bus took a dropped reply for an answer?

    def close(self) -> None:
        self.on = False
        del self.virtual._send, self.virtual.handle


@dataclass
class Totals:
    """The soak's numbers so far (since the start line)."""

    seconds: float = 0.0
    runs: int = 0
    ticks: int = 0
    missed: int = 0
    overruns: int = 0
    worst_late_ms: float = 0.0
    replies: int = 0  # replies the sim was about to send
    injected: int = 0  # of them, dropped
    retried: int = 0  # drops the bus retried
    reported: int = 0  # drops it gave up on (raised) in runs that a fault stopped or that left a note
    unreported: int = 0  # drops it gave up on in runs that ended as if nothing had happened
    unnoticed: int = 0  # drops after which the bus counted no failure
    late: int = 0  # failures without a drop: replies that came too late or cut short (the host stalled)
    late_retried: int = 0
    late_reported: int = 0
    late_unreported: int = 0
    timeouts: int = 0  # the bus's own counters, whatever the cause
    corrupt: int = 0
    retries: int = 0
    faults: int = 0  # runs stopped by a fault
    notes: int = 0  # notes the rig added (e.g. a stop policy it could not apply)
    reasons: dict[str, int] = field(default_factory=dict)  # faults by reason
    rss_start_mb: float = 0.0
    rss_mb: float = 0.0
    blocks_start: int = 0  # sys.getallocatedblocks(): Python's live memory blocks, at the start line
    blocks: int = 0  # ... and now: what grows per tick shows here first, without tracemalloc's cost
    traced_mb: float | None = None  # tracemalloc's current total, when tracing

    @property
    def rss_growth_mb(self) -> float:
        return self.rss_mb - self.rss_start_mb

    def book(self, stats, fault: RigFault | None, new_notes: list[str], given_up: Counter) -> None:
        """One run: its RunStats, the fault that stopped it (if any), the notes it left and the
        transactions the bus gave up on during it (by cause)."""
        self.runs += 1
        self.ticks += stats.ticks
        self.missed += stats.missed
        self.overruns += stats.overruns
        self.worst_late_ms = max(self.worst_late_ms, stats.worst_late_s * 1e3)
        self.notes += len(new_notes)
        said = fault is not None or bool(new_notes)
        for cause, reported, unreported in (("drop", "reported", "unreported"),
                                            ("late", "late_reported", "late_unreported")):
            name = reported if said else unreported
            setattr(self, name, getattr(self, name) + given_up[f"{cause} given up"])
        if fault is not None:
            self.faults += 1
            self.reasons[fault.reason] = self.reasons.get(fault.reason, 0) + 1

    def update(self, seconds: float, dropper: Dropper, counters: Counter, base: Counter) -> None:
        self.seconds = seconds
        self.replies, self.injected = dropper.replies, dropper.injected
        outcomes = dropper.outcomes
        self.retried, self.unnoticed = outcomes["drop retried"], outcomes["drop unnoticed"]
        self.late_retried = outcomes["late retried"]
        self.late = self.late_retried + outcomes["late given up"]
        for key in ("timeouts", "corrupt", "retries"):
            setattr(self, key, counters[key] - base[key])
        self.rss_mb = rss_mb()
        self.blocks = sys.getallocatedblocks()
        if tracemalloc.is_tracing():
            self.traced_mb = tracemalloc.get_traced_memory()[0] / 2**20


HEADER = (f"{'':5} {'min':>6} {'runs':>5} {'ticks':>8} {'missed':>6} {'overruns':>8} {'late ms':>7} {'replies':>8} "
          f"{'dropped':>7} {'retried':>7} {'reported':>8} {'faults':>6} {'late':>5} {'RSS MB':>7} {'blocks':>8}")


def line(label: str, t: Totals) -> str:
    traced = "" if t.traced_mb is None else f"  (traced {t.traced_mb:.2f} MB)"
    return (f"{label:5} {t.seconds / 60:>6.2f} {t.runs:>5} {t.ticks:>8} {t.missed:>6} {t.overruns:>8} "
            f"{t.worst_late_ms:>7.2f} {t.replies:>8} {t.injected:>7} {t.retried:>7} {t.reported:>8} {t.faults:>6} "
            f"{t.late:>5} {t.rss_mb:>7.1f} {t.blocks - t.blocks_start:>+8}{traced}")


def soak(seconds: float, rate_hz: float = RATE_HZ, drop: float = DROP, *, seed: int = 1,
         timeout_ms: float | None = TIMEOUT_MS, retries: int = RETRIES, motion: Motion | None = None,
         every_s: float = EVERY_S, trace: int = 0, out=print) -> tuple[Totals, list[str]]:
    """Play the knee's motion (or ``motion``) over and over for ``seconds`` after a warm-up
    run; returns the totals and, with ``trace`` (frames kept per allocation), the tracemalloc
    report (lines)."""
    body = load_body(data.path("knee"))
    calibration = load_calibration(data.path("knee_calibration"), body)
    motion = motion or load_motion(data.path("knee_flexion_cycle"), body)
    with tempfile.TemporaryDirectory(prefix="soak_") as tmp:
        rig_path = knee_rig(Path(tmp), FAST)
        with open_bus(f"sim:{rig_path}", baud=FAST, timeout_ms=timeout_ms, retries=retries) as bus:
            with Rig.open(body, calibration, bus, rate_hz=rate_hz, torque=True) as rig:
                for note in rig.notes:
                    out(f"rig: {note}")
                dropper = Dropper(bus, drop, seed)
                try:
                    try:  # warm-up: caches, the Fast Sync Read probe, the first posture
                        rig.play(motion)
                    except RigFault as fault:
                        if fault.reason == "interrupted":
                            raise KeyboardInterrupt from None
                        out(f"warm-up: stopped by a fault: {fault.reason}: {fault}")
                    return _soak(rig, motion, dropper, seconds, every_s, trace, out)
                finally:
                    dropper.close()
    raise AssertionError("unreachable")


def _soak(rig: Rig, motion: Motion, dropper: Dropper, seconds: float, every_s: float, trace: int,
          out) -> tuple[Totals, list[str]]:
    totals, counters = Totals(), rig.bus.counters
    gc.collect()
    if trace:
        tracemalloc.start(trace)
    first = Marked(tracemalloc.take_snapshot(), 0, 0.0) if trace else None
    middle = None
    base = Counter(counters)
    totals.update(0.0, dropper, counters, base)
    totals.rss_start_mb, totals.blocks_start = totals.rss_mb, totals.blocks
    out(HEADER)
    out(line("start", totals))
    notes = len(rig.notes)
    dropper.settle()
    dropper.on = True
    started = time.monotonic()
    end, next_line = started + seconds, started + every_s
    most = max(1, math.ceil(seconds * rig.rate_hz))  # bounded by the clock, and by runs of one tick each
    in_a_row = 0
    while time.monotonic() < end and totals.runs < most:
        before = Counter(dropper.outcomes)
        fault = None
        try:
            stats = rig.play(motion)
        except RigFault as stop:
            if stop.reason == "interrupted":
                raise KeyboardInterrupt from None
            fault, stats = stop, stop.stats or RunStats()
        dropper.settle()  # the run's last request
        new_notes = rig.notes[notes:]
        notes = len(rig.notes)
        totals.book(stats, fault, new_notes, dropper.outcomes - before)
        for note in new_notes:
            out(f"  note, run {totals.runs}: {note}")
        in_a_row = in_a_row + 1 if fault is not None else 0
        if fault is not None:
            out(f"  fault, run {totals.runs} (tick {stats.ticks}): {fault.reason}: {fault}; the soak goes on")
            if in_a_row >= FAULTS_IN_A_ROW:
                out(f"  {in_a_row} runs in a row stopped by a fault: the soak stops")
                break
        now = time.monotonic()
        if next_line <= now < end:
            gc.collect()  # between runs: what is left is live
            totals.update(now - started, dropper, counters, base)
            out(line("", totals))
            if trace and middle is None:
                middle = Marked(tracemalloc.take_snapshot(), totals.ticks, time.monotonic() - started)
            next_line += every_s * math.ceil((now - next_line) / every_s + 1e-9)
    dropper.on = False
    gc.collect()
    totals.update(time.monotonic() - started, dropper, counters, base)
    report: list[str] = []
    if first is not None:
        report = memory_report(first, middle, Marked(tracemalloc.take_snapshot(), totals.ticks, totals.seconds))
        tracemalloc.stop()
    out(line("end", totals))
    return totals, report


def memory_report(first: Marked, middle: Marked | None, last: Marked) -> list[str]:
    """How much the live allocations grew from the start line, and from the first periodic line
    on (caches filled: the steady state), each with the allocation sites (and their callers)
    that grew most: per tick, per minute, and in blocks."""
    ignore = [tracemalloc.Filter(False, tracemalloc.__file__), tracemalloc.Filter(False, "<unknown>"),
              tracemalloc.Filter(False, "<frozen importlib._bootstrap*")]
    end = last.snapshot.filter_traces(ignore)
    lines = []
    for since, label in ((first, "from the start line"), (middle, "from the first periodic line (steady state)")):
        if since is None:
            continue
        stats = end.compare_to(since.snapshot.filter_traces(ignore), "traceback")
        growth = sum(s.size_diff for s in stats)
        ticks, minutes = max(last.ticks - since.ticks, 1), max((last.seconds - since.seconds) / 60, 1e-9)
        lines.append(f"tracemalloc {label}: {minutes:.2f} min, {ticks} ticks: live allocations {growth / 1e3:+.1f} kB "
                     f"({growth / ticks:+.2f} B a tick, {growth / minutes / 1e3:+.2f} kB a minute, "
                     f"{growth / minutes * 60 / 2**20:+.3f} MB in 60 min); grew most:")
        lines.append(f"  {'kB':>9} {'B/tick':>8} {'kB/min':>8} {'blocks':>7}  where (most recent call first)")
        for s in [s for s in stats if s.size_diff > 0][:TOP]:
            frames = list(s.traceback)[-4:]
            where = " <- ".join(f"{_short(f.filename)}:{f.lineno}" for f in reversed(frames))
            lines.append(f"  {s.size_diff / 1e3:>+9.1f} {s.size_diff / ticks:>+8.2f} "
                         f"{s.size_diff / minutes / 1e3:>+8.2f} {s.count_diff:>+7}  {where}")
    return lines


@dataclass
class Marked:
    """A tracemalloc snapshot, and how far the soak was when it was taken."""

    snapshot: tracemalloc.Snapshot
    ticks: int
    seconds: float


def _short(filename: str) -> str:
    for marker in ("/site-packages/", "/work/main/", "/lib/python"):
        if marker in filename:
            return filename.split(marker, 1)[1]
    return filename


def verdict(totals: Totals) -> tuple[bool, str]:
    """Every dropped reply retried or reported, no failure swallowed, and the RSS grew by less
    than RSS_LIMIT_MB."""
    t = totals
    problems = []
    if t.injected != t.retried + t.reported:
        why = [f"{n} {what}" for n, what in ((t.unreported, "given up in runs that reported nothing"),
                                             (t.unnoticed, "that the bus never noticed")) if n]
        problems.append(f"injected {t.injected} != retried {t.retried} + reported {t.reported}"
                        + (f" ({', '.join(why)})" if why else ""))
    if t.late_unreported:
        problems.append(f"{t.late_unreported} late replies given up on in runs that reported nothing")
    if t.rss_growth_mb >= RSS_LIMIT_MB:
        problems.append(f"RSS grew {t.rss_growth_mb:.1f} MB (limit {RSS_LIMIT_MB:g} MB)")
    stopped = ", ".join(f"{n} {reason}" for reason, n in sorted(t.reasons.items()))
    summary = (f"injected {t.injected} (of {t.replies} replies) = retried {t.retried} + reported {t.reported}; "
               f"{t.faults} runs of {t.runs} stopped by a fault{f' ({stopped})' if stopped else ''}, the soak went on; "
               f"{t.late} failures without a drop (replies late past the wait: the host stalled), {t.late_retried} "
               f"retried, {t.late_reported} reported; bus counters: {t.timeouts} timeouts, {t.corrupt} corrupt, "
               f"{t.retries} retries; {t.notes} notes; {t.missed} missed ticks and {t.overruns} overruns in "
               f"{t.ticks} ticks; RSS {t.rss_start_mb:.1f} -> {t.rss_mb:.1f} MB ({t.rss_growth_mb:+.2f} MB, "
               f"limit {RSS_LIMIT_MB:g})")
    if problems:
        return False, "verdict: FAILED: " + "; ".join(problems) + f". {summary}"
    return True, "verdict: ok: " + summary


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--minutes", type=float, default=1.0, help="how long to soak after the warm-up (default 1)")
    parser.add_argument("--rate", type=float, default=RATE_HZ, help=f"control rate, Hz (default {RATE_HZ:g})")
    parser.add_argument("--drop", type=float, default=DROP,
                        help=f"fraction of the servos' replies dropped (default {DROP:g})")
    parser.add_argument("--seed", type=int, default=1, help="seed of the drops (default 1)")
    parser.add_argument("--timeout-ms", type=float, default=TIMEOUT_MS,
                        help=f"reply wait beyond its wire time, ms (default {TIMEOUT_MS:g}; see TIMEOUT_MS)")
    parser.add_argument("--retries", type=int, default=RETRIES, help=f"bus retries (default {RETRIES})")
    parser.add_argument("--every", type=float, default=EVERY_S, help=f"seconds between lines (default {EVERY_S:g})")
    parser.add_argument("--json", metavar="FILE", default=None, help="write the numbers and the verdict as JSON")
    parser.add_argument("--trace-memory", nargs="?", type=int, const=TRACE_FRAMES, default=0, metavar="FRAMES",
                        help="tracemalloc from the start line on, FRAMES calls deep (default "
                        f"{TRACE_FRAMES}): where memory grows; ticks get several times slower")
    parser.add_argument("--smoke", action="store_true", help="a 0.25 s motion instead of the 4 s cycle (tests)")
    args = parser.parse_args(argv)
    if not (args.minutes > 0 and args.rate > 0 and args.every > 0 and 0 <= args.drop < 1 and args.retries >= 0
            and args.timeout_ms > 0 and args.trace_memory >= 0):
        parser.error("--minutes, --rate, --every and --timeout-ms must be positive, --drop in [0, 1), "
                     "--retries >= 0")

    motion = knee_sweep(0.25) if args.smoke else None
    name = "knee_sweep (0.25 s)" if args.smoke else "knee_flexion_cycle (4 s)"
    print(f"soak: {name} over and over for {args.minutes:g} min at {args.rate:g} Hz on the virtual knee rig at "
          f"{FAST / 1e6:g} Mbps with wire timing (real clock); {args.drop:.2%} of replies dropped (seed {args.seed}); "
          f"reply wait {args.timeout_ms:g} ms beyond the wire time, {args.retries} retries")
    try:
        totals, report = soak(args.minutes * 60, args.rate, args.drop, seed=args.seed, timeout_ms=args.timeout_ms,
                              retries=args.retries, motion=motion, every_s=args.every, trace=args.trace_memory)
    except KeyboardInterrupt:
        print("verdict: interrupted")
        return 130
    except Exception as crash:  # not a fault that stops a run: a crash (the traceback says where)
        traceback.print_exc()
        print(f"verdict: FAILED: crashed: {type(crash).__name__}: {crash}")
        return 2
    for text in report:
        print(text)
    ok, text = verdict(totals)
    print(text)
    if args.json:
        numbers = {**asdict(totals), "rss_growth_mb": totals.rss_growth_mb, "ok": ok, "verdict": text,
                   "options": {k: v for k, v in vars(args).items() if k != "json"}}
        Path(args.json).write_text(json.dumps(numbers, indent=2) + "\n")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
