"""The rig's play loop on in-process virtual rigs with wire-time emulation, next to the bus's wire-time limit.

    python bench/play_loop.py [--seconds S] [--rates HZ,HZ,...] [--refine N] [--no-slow] [--profile]

Every run is ``Rig.open`` + ``rig.play`` on ``open_bus("sim:<rig.toml>")``, a virtual rig in this
process on the real clock, whose ``[bus] wire_timing = true`` makes every byte take 10/baud s
(Return Delay Time is 0: ``Rig.open`` sets it). The rig files, a 12-servo body, its calibration
and the motions are generated at run time into a temporary directory.

- target: the bundled knee (body, calibration, knee_flexion_cycle: 4 s) at 200 Hz on the bundled
  knee rig moved to 1 Mbps with wire timing. Columns: ticks, overruns (ticks that started more
  than half a period late), missed ticks (skipped by a loop more than a period behind), the worst
  lateness, and the cost of ``rig.tick`` (guard + Sync Write + Sync Read, mean and 99th
  percentile). Late starts are split into "woke late" (``time.sleep`` returned more than half a
  period late: the host's scheduler, not rigbridge) and "behind" (the previous tick and the
  loop's own work ran past the deadline); "cpu %" is the share of the time in ``rig.tick`` the
  process had the CPU (it never blocks there). A breakdown of the mean tick follows.
- sweep: the knee (3 servos) and a generated chain of 12 XL430-W250-T at 1 Mbps and at 4 Mbps
  (Baud Rate code 6; the XL430's 4.5 Mbps, code 7, is beyond what dynamixel-sdk's PortHandler
  sets), and the knee at 57600 baud (the factory rate), at rising rates, each a motion of
  ``--seconds`` (the rates given, and at 1 and 4 Mbps the rate the target asks: its share of the
  wire-time limit, rounded up), then ``--refine`` halvings of the gap between the highest rate
  held and the next one tried; a rate "holds" when the median of ``--tries`` runs at it (up to
  3; two clean or two not decide) has no overrun and no missed tick. Next to it, the wire-time
  limit of one cycle (Sync Write of Goal Position + the read the rig sends, Fast Sync Read where
  the servos have it, of Present Position; Protocol 2.0 packet sizes, 10 bits a byte, Return
  Delay Time 0) and the share of the period the wire takes. The sim charges every byte of the
  cycle, the Sync Write's included, as a half-duplex line does.

``--profile`` adds a cProfile of the 200 Hz knee run: where a tick's time goes, function by function.

Targets (issues): the play loop holds 200 Hz on the in-process virtual knee with wire-time
emulation at 1 Mbps (zero overruns, zero missed ticks); the highest rate held for 3 servos at
1 Mbps is at least 80 % of the wire-time limit. ``rows()`` gives both, and the highest rate held
for 3 and 12 servos at 1 and 4 Mbps next to the limit, for bench/run.py.
"""

from __future__ import annotations

import argparse
import cProfile
import dataclasses
import inspect
import math
import os
import pstats
import re
import tempfile
import time
from collections import defaultdict
from pathlib import Path

import numpy as np
from common import row, table

from rigbridge import data, load_body, load_motion
from rigbridge.calibration import Calibration, ServoMap
from rigbridge.errors import RigFault
from rigbridge.firmware_profiles import load_profile
from rigbridge.formats.calibration_xml import load_calibration, save_calibration
from rigbridge.motion import Keyframe, Motion, Trajectory
from rigbridge.rig import player
from rigbridge.rig.rig import Rig, RunStats
from rigbridge.servo.bus import open_bus
from rigbridge.sim import load_rig
from rigbridge.sim.rig import bundled_path

MODEL = "XL430-W250-T"
FAST, FASTEST, SLOW = 1_000_000, 4_000_000, 57_600
TARGET_HZ = 200.0
CHAIN = 12
BITS_PER_BYTE = 10
LEAD_IN = "lead_in" in inspect.signature(player.play).parameters
FAST_RATES = (100, 200, 300, 400, 500, 600, 750, 1000, 1500, 2000, 2500, 3000, 4000)
SLOW_RATES = (20, 30, 40, 50, 60, 75, 100, 150)
# Targets (issue 14): the share of the wire-time limit held with no overrun, per baud rate, for
# the knee (3 servos) and the 12-servo chain.
LIMIT_SHARES = {FAST: 0.8, FASTEST: 0.5}


# ---- wire time ------------------------------------------------------------------------------


def cycle_bytes(servos: int, fast_read: bool = False) -> tuple[int, int, int]:
    """Bytes of one cycle on the wire: (Sync Write, read instruction, status packets).

    Protocol 2.0: FF FF FD 00 ID LEN_L LEN_H INST (8) ... CRC (2). Sync Write of Goal Position:
    address 2, length 2, per servo id + 4 data. Sync Read of Present Position: address 2, length
    2, the ids; each servo answers 11 bytes of header, error and CRC + 4 data. A Fast Sync Read is
    answered by one packet: 8 bytes of header and instruction, per servo error, id, 4 data, CRC.
    """
    write = 8 + 4 + 5 * servos + 2
    read = 8 + 4 + servos + 2
    status = 8 + 8 * servos if fast_read else 15 * servos
    return write, read, status


def wire_s(servos: int, baud: int, fast_read: bool = False) -> float:
    return sum(cycle_bytes(servos, fast_read)) * BITS_PER_BYTE / baud


def read_name(fast_read: bool) -> str:
    return "Fast Sync Read" if fast_read else "Sync Read"


# ---- generated files ------------------------------------------------------------------------


def knee_rig(directory: Path, baud: int) -> Path:
    """sim/rigs/knee.toml with its [bus] at ``baud`` and wire timing on; everything else as it is."""
    text = bundled_path("knee").read_text()
    text, found = re.subn(r"(?ms)^\[bus\]\n.*?(?=^\[\[servo\]\])", f"[bus]\nbaud = {baud}\nwire_timing = true\n\n",
                          text, count=1)
    path = directory / f"knee_{baud}.toml"
    path.write_text(text)
    bundled, ours = load_rig("knee"), load_rig(path)
    same = [dataclasses.replace(s, baud=baud) for s in bundled.servos] == list(ours.servos)
    if not found or not same or not ours.wire_timing:
        raise RuntimeError(f"{path} is not the bundled knee rig at {baud} baud with wire timing")
    return path


def chain_files(directory: Path, baud: int) -> tuple[Path, Path, Path]:
    """A rig of 12 XL430s, a body of 12 uniaxial joints in a chain (each Dof -90..90 degrees) and
    its linear calibration (2048 = 0 degrees, 1:1, ticks 1024..3072)."""
    rig = [f'format_version = "1.0"\nname = "chain{CHAIN}"\ndescription = "{CHAIN} {MODEL} in a chain"\n\n'
           f"[bus]\nbaud = {baud}\nwire_timing = true\n"]
    for i in range(1, CHAIN + 1):
        rig.append(f'\n[[servo]]\nlabel = "j{i:02d}.flexion"\nmodel = "{MODEL}"\nid = {i}\nposition_ticks = 2048\n')
    rig_path = directory / f"chain{CHAIN}.toml"
    rig_path.write_text("".join(rig))

    inner = ""
    for i in range(CHAIN, 0, -1):
        inner = (f'<joint name="j{i:02d}" type="uniaxial"><placement translation_mm="0 -40 0"/>'
                 f'<dof name="flexion" kind="rotation" axis="0 0 1" min="-90" max="90" rest="0" '
                 f'max_velocity_per_s="3600"/>{inner}</joint>')
    body_path = directory / f"chain{CHAIN}.xml"
    body_path.write_text(f'<?xml version="1.0" encoding="UTF-8"?>\n<body name="chain{CHAIN}" version="1.0">'
                         f'<description>{CHAIN} independent hinges in a chain</description>'
                         f'<joint name="base" type="fixed">{inner}</joint></body>\n')

    profile = load_profile(MODEL)
    servos = [ServoMap(dof=f"j{i:02d}.flexion", servo_id=i, model=profile.name,
                       deg_per_tick=profile.position.deg_per_tick, range_ticks=(1024.0, 3072.0), direction=1,
                       reference_value=0.0, reference_ticks=2048.0, ratio=1.0) for i in range(1, CHAIN + 1)]
    calibration_path = directory / f"chain{CHAIN}_calibration.xml"
    save_calibration(Calibration(body_name=f"chain{CHAIN}", servos=tuple(servos), bus=f"sim:{rig_path}"),
                     calibration_path)
    return rig_path, body_path, calibration_path


def knee_sweep(seconds: float) -> Motion:
    """Flexion 0 -> A -> 0 in ``seconds`` (1 - cos), at most 120 degrees/s: within the knee's limits."""
    amplitude = min(60.0, 120.0 * seconds / math.pi)
    times = np.linspace(0.0, seconds, 21)
    return Motion("knee_sweep", "knee", [Keyframe(float(t), {"femur_tibia.flexion": float(
        amplitude / 2 * (1 - math.cos(2 * math.pi * t / seconds)))}) for t in times])


def chain_sweep(seconds: float) -> Motion:
    """Every Dof one sine period in ``seconds``, amplitudes 20 ... 75 degrees, from and back to 0."""
    times = np.linspace(0.0, seconds, 41)
    return Motion("chain_sweep", f"chain{CHAIN}", [Keyframe(float(t), {
        f"j{i:02d}.flexion": float((15 + 5 * i) * math.sin(2 * math.pi * t / seconds)) for i in range(1, CHAIN + 1)})
        for t in times])


# ---- measuring a run ------------------------------------------------------------------------


def host_stalls(seconds: float, threshold_s: float) -> tuple[int, float]:
    """Plain Python work in blocks of ~0.1 ms for ``seconds``: how many blocks took longer than
    ``threshold_s``, and the longest. Stalls here are the host's (other processes, the VM), not rigbridge's."""
    count, longest, end = 0, 0.0, time.perf_counter() + seconds
    while True:
        start = time.perf_counter()
        if start > end:
            return count, longest
        sum(i * i for i in range(1000))
        took = time.perf_counter() - start
        count += took > threshold_s
        longest = max(longest, took)


def sleep_lateness(seconds: float, sleep_s: float = 0.001, late_s: float = 0.001) -> tuple[int, int, float]:
    """``time.sleep(sleep_s)`` over and over for ``seconds``: how many sleeps, how many woke more
    than ``late_s`` late, and the latest. The play loop sleeps until each deadline: on a host whose
    sleeps wake late now and then, a run at a rate whose half period is shorter has overruns."""
    count, late, latest, end = 0, 0, 0.0, time.perf_counter() + seconds
    while time.perf_counter() < end:
        start = time.perf_counter()
        time.sleep(sleep_s)
        over = time.perf_counter() - start - sleep_s
        count, late, latest = count + 1, late + (over > late_s), max(latest, over)
    return count, late, latest


def _wrap(owner, name: str, into: list[float]) -> None:
    """Time every call of ``owner.name`` (an instance attribute shadowing the method) into ``into``."""
    method = getattr(owner, name)

    def timed(*args, **kwargs):
        start = time.perf_counter()
        try:
            return method(*args, **kwargs)
        finally:
            into.append(time.perf_counter() - start)

    setattr(owner, name, timed)


STAGES = (("guard", "guard", "step"), ("limits", "guard", "_limit"), ("pace", "guard", "_pace"),
          ("path", "guard", "_path"), ("ticks", "guard", "_command"), ("sync write", "bus", "sync_write"),
          ("sync read", "bus", "sync_read"), ("measure", "rig", "_measure"), ("sim", "virtual", "handle"))


@dataclasses.dataclass
class Run:
    name: str
    servos: int
    baud: int
    rate_hz: float
    stats: RunStats
    costs: np.ndarray  # seconds in rig.tick, per tick
    cpu_share: float  # CPU time / wall time inside rig.tick: it never blocks, so below 1 the host took the CPU
    between_s: float  # mean seconds per tick of the loop's own work outside rig.tick and time.sleep
    woke_late: int  # ticks whose sleep before them returned more than half a period late
    worst_oversleep_s: float
    fast_read: bool  # the rig's reads went out as Fast Sync Read
    failures: int  # bus timeouts and corrupt replies (each one retried)
    stages: dict[str, float]  # mean seconds per tick of each stage, when asked for
    tries: int = 1  # runs at this rate (see sweep), this one standing for them all
    clean: int | None = None  # how many of them had no overrun and no missed tick

    @property
    def clean_run(self) -> bool:
        """This run: no overrun, no missed tick, not stopped."""
        return self.stats.stopped_by is None and not self.stats.missed and not self.stats.overruns

    @property
    def holds(self) -> bool:
        """The rate holds: this run is clean, or the median of the runs at its rate was."""
        return self.clean_run if self.clean is None else 2 * self.clean > self.tries

    @property
    def wire_s(self) -> float:
        """The wire time of the cycle this run sent (its read Fast Sync Read or Sync Read)."""
        return wire_s(self.servos, self.baud, self.fast_read)


def play(rig: Rig, name: str, motion: Motion, rate_hz: float, *, stages: bool = False) -> Run:
    """Play ``motion`` at ``rate_hz`` with rig.tick and the clock's sleep timed (rigbridge unchanged)."""
    costs: list[float] = []
    cpu = [0.0]
    between: list[float] = []
    ended: list[float] = []  # when the last tick ended, until the loop's work after it is counted
    oversleeps: list[float] = []
    pending: list[float] = []  # the oversleep before the next tick, if it slept
    woke_late = 0
    half = 0.5 / rate_hz
    clock, tick = rig.clock, rig.tick

    def sleep(seconds: float, _sleep=clock.sleep, _now=clock.now_s) -> None:
        if ended:
            between.append(time.perf_counter() - ended.pop())
        start = _now()
        _sleep(seconds)
        pending.append(_now() - start - max(seconds, 0.0))

    def timed_tick(*args, **kwargs):
        nonlocal woke_late
        if pending:
            over = pending.pop()
            oversleeps.append(over)
            woke_late += over > half
            pending.clear()
        start, cpu_start = time.perf_counter(), time.process_time()
        if ended:
            between.append(start - ended.pop())
        try:
            return tick(*args, **kwargs)
        finally:
            ended.append(time.perf_counter())
            costs.append(ended[-1] - start)
            cpu[0] += time.process_time() - cpu_start

    if rate_hz != rig.rate_hz:
        rig.set_rate(rate_hz)
    options = {}
    if LEAD_IN:  # the player's lead-in to the first posture, done here, outside the timed ticks
        rig.command(Trajectory(motion, rig.body).posture(motion.keyframes[0].time_s))
        options["lead_in"] = False
    timings: dict[str, list[float]] = defaultdict(list)
    owners = {"rig": rig, "guard": rig.guard, "bus": rig.bus, "virtual": rig.bus.virtual}
    wrapped = [(owners[o], m) for _, o, m in STAGES] if stages else []
    for (label, _, _), (owner, method) in zip(STAGES, wrapped):
        _wrap(owner, method, timings[label])
    clock.sleep, rig.tick = sleep, timed_tick
    counters = rig.bus.counters
    before = counters["fast_sync_reads"], counters["timeouts"] + counters["corrupt"]
    try:
        stats = rig.play(motion, **options)
    except RigFault as fault:
        stats = fault.stats
    finally:
        for owner, method in [(clock, "sleep"), (rig, "tick"), *wrapped]:
            delattr(owner, method)
    ticks = max(stats.ticks, 1)
    costs = costs[-stats.ticks:] if stats.ticks else costs  # only the motion's own ticks
    return Run(name, len(rig.ids), rig.bus.baud, rate_hz, stats, np.array(costs or [np.nan]),
               cpu[0] / sum(costs) if costs else np.nan, sum(between) / ticks, woke_late,
               max(oversleeps, default=0.0), counters["fast_sync_reads"] > before[0],
               counters["timeouts"] + counters["corrupt"] - before[1],
               {label: sum(values) / ticks for label, values in timings.items()})


def target_rate(run: Run) -> float | None:
    """The rate a target asks of this run's rig and baud (its share of the wire-time limit,
    rounded up to a whole hertz), if there is a target at this baud."""
    share = LIMIT_SHARES.get(run.baud)
    return None if share is None else float(math.ceil(share / run.wire_s - 1e-9))


def near_limit(run: Run) -> bool:
    """A rate failed where its ticks take half the period or more: failures there say where the
    limit is. Below that, a failure is the host's stalls (a sleep that woke late), and higher
    rates may still hold."""
    return not run.holds and np.mean(run.costs) >= 0.5 / run.rate_hz


def sweep(rig: Rig, name: str, motion: Motion, rates, refine: int = 0, tries: int = 3, on_run=None) -> list[Run]:
    """Rising rates until a tick costs a whole period on average (every higher rate fails too),
    or two rates in a row fail with ticks of half the period or more (``near_limit``); then
    ``refine`` times the rate halfway between the highest held and the next one tried above it.
    The rate a target asks (``target_rate``) is one of the rates, so that runs at that very rate
    decide the target, not the nearest rungs around it: when the rungs stop below it and a mean
    tick there still fits its period, it is run all the same. At each rate up to ``tries`` runs, until
    most of them are clean (the rate holds) or most are not: the median run decides, so that one
    late wake-up of the host neither fails a rate nor lets one through. Returns one run per rate,
    in the order they ran."""
    runs: list[Run] = []

    def run_at(rate: float) -> Run:
        attempts: list[Run] = []
        while 2 * sum(a.clean_run for a in attempts) <= tries and 2 * sum(not a.clean_run for a in attempts) <= tries:
            attempts.append(play(rig, name, motion, rate))
        clean = sum(a.clean_run for a in attempts)
        held = 2 * clean > tries
        run = dataclasses.replace(next(a for a in reversed(attempts) if a.clean_run == held),
                                  tries=len(attempts), clean=clean)
        runs.append(run)
        if on_run is not None:
            on_run(run)
        return run

    ladder = sorted(rates)
    wanted: float | None = None
    while ladder:
        rate = ladder.pop(0)
        run = run_at(rate)
        wanted = target_rate(run) if wanted is None else wanted
        if wanted is not None and wanted not in ladder and all(r.rate_hz != wanted for r in runs):
            ladder = sorted([*ladder, wanted])  # the first run says which read the rig sends
        if np.mean(run.costs) >= 1.0 / rate or (len(runs) > 1 and near_limit(run) and near_limit(runs[-2])):
            break
    if wanted is not None and all(r.rate_hz != wanted for r in runs) and np.mean(runs[-1].costs) < 1.0 / wanted:
        # Stopped below the target's own rate on failures a tick would have had room for (the
        # host's stalls): that rate still gets its runs, which decide the target.
        run_at(wanted)
    for _ in range(refine):
        held = [r.rate_hz for r in runs if r.holds]
        above = [r.rate_hz for r in runs if not r.holds and (not held or r.rate_hz > max(held))]
        if not held or not above:
            break
        low, high = max(held), min(above)
        if high - low < 0.02 * low:
            break
        run_at(float(round((low + high) / 2)))
    return runs


def best(runs: list[Run]) -> Run | None:
    """The run at the highest rate held, if any."""
    return max((r for r in runs if r.holds), key=lambda r: r.rate_hz, default=None)


def profile(rig: Rig, motion: Motion) -> None:
    """cProfile of the 200 Hz knee: per tick, the cumulative ms of the stages and the top functions."""
    profiler = cProfile.Profile()
    rig.set_rate(TARGET_HZ)
    options = {"lead_in": False} if LEAD_IN else {}  # the rig starts at rest, where the cycle starts
    profiler.enable()
    stats = rig.play(motion, **options)
    profiler.disable()
    entries = pstats.Stats(profiler).stats  # (file, line, function) -> (calls, ncalls, tottime, cumtime, callers)
    ticks = stats.ticks
    wanted = [("rig.py", "tick", "rig.tick"), ("body.py", "resolve", "Body.resolve"),
              ("guard.py", "step", "Guard.step"), ("guard.py", "_limit", "  _limit (couplings, modifiers, clamp)"),
              ("guard.py", "_pace", "  _pace (velocity, acceleration)"), ("guard.py", "_path", "  _path (envelope)"),
              ("guard.py", "_command", "  _command (ticks, clamps)"),
              ("guard.py", "_round_inwards", "    _round_inwards"),
              ("groups.py", "sync_write", "GroupTransfers.sync_write"),
              ("groups.py", "sync_read", "GroupTransfers.sync_read"),
              ("protocol2_packet_handler.py", "rxPacket", "  SDK rxPacket (waits for the reply)"),
              ("bus.py", "handle", "sim VirtualBus.handle (in write and read)"), ("rig.py", "_measure", "Rig._measure")]
    print(f"\ncProfile, knee at {TARGET_HZ:g} Hz, {ticks} ticks (the profiler slows Python code ~1.5-2x):")
    print(f"  {'cumulative, per tick':<44} {'ms':>6} {'calls/tick':>10}")
    for suffix, function, label in wanted:
        for (file, _, func), (_, calls, _, cumulative, _) in entries.items():
            if func == function and file.endswith(suffix) and ("rigbridge" in file or "sim" in file or "sdk" in file):
                print(f"  {label:<44} {cumulative / ticks * 1e3:>6.3f} {calls / ticks:>10.1f}")
                break
    print(f"  {'own time, per tick (top 12)':<44} {'ms':>6}")
    top = sorted(entries.items(), key=lambda kv: kv[1][2], reverse=True)
    shown = 0
    for (file, line, func), (_, calls, own, _, _) in top:
        if func in ("sleep", "<built-in method time.sleep>") or "time.sleep" in func:
            continue
        where = f"{Path(file).name}:{line} {func}" if line else func
        print(f"  {where[:44]:<44} {own / ticks * 1e3:>6.3f} {calls / ticks:>10.1f}")
        shown += 1
        if shown == 12:
            break


# ---- report ---------------------------------------------------------------------------------


HEADER = (f"{'rig':<10} {'servos':>6} {'baud':>8} {'Hz':>5} {'ticks':>6} {'overruns':>8} {'woke late':>9} "
          f"{'missed':>6} {'late ms':>7} {'tick ms':>7} {'p99 ms':>6} {'cpu %':>5} {'wire ms':>7} {'wire %':>6}  holds")


def line(run: Run) -> str:
    s, period = run.stats, 1.0 / run.rate_hz
    holds = "yes" if run.holds else "NO" + (f" ({s.stopped_by})" if s.stopped_by else "")
    if run.tries > 1:
        holds += f" ({run.clean} of {run.tries} runs clean)"
    if run.failures:
        holds += f" ({run.failures} bus timeouts or corrupt replies)"
    return (f"{run.name:<10} {run.servos:>6} {run.baud:>8} {run.rate_hz:>5g} {s.ticks:>6} {s.overruns:>8} "
            f"{run.woke_late:>9} {s.missed:>6} {s.worst_late_s * 1e3:>7.2f} {np.mean(run.costs) * 1e3:>7.3f} "
            f"{np.percentile(run.costs, 99) * 1e3:>6.3f} {run.cpu_share * 100:>4.0f}% "
            f"{run.wire_s * 1e3:>7.3f} {run.wire_s / period * 100:>5.0f}%  "
            f"{holds}")


def breakdown(run: Run) -> str:
    """Where the mean tick of a run with stage timers went."""
    ms = {k: v * 1e3 for k, v in run.stages.items()}
    tick = float(np.mean(run.costs)) * 1e3
    write_b, read_b, status_b = cycle_bytes(run.servos, run.fast_read)
    charged = (write_b + read_b + status_b) * BITS_PER_BYTE / run.baud * 1e3  # all the bytes of the cycle
    rest = tick - ms["guard"] - ms["sync write"] - ms["sync read"] - ms["measure"]
    host = tick - charged - ms["sim"]
    read = f"{'Fast ' if run.fast_read else ''}Sync Read"
    return (f"one {run.rate_hz:g} Hz {run.name} tick (the target run), mean ms: {tick:.3f} =\n"
            f"  guard {ms['guard']:.3f} (limits {ms['limits']:.3f}, pace {ms['pace']:.3f}, path {ms['path']:.3f}, "
            f"ticks {ms['ticks']:.3f}) + Sync Write {ms['sync write']:.3f} + {read} {ms['sync read']:.3f} "
            f"+ measure {ms['measure']:.3f} + asked posture and the rest {rest:.3f}\n"
            f"  = emulated wire {charged:.3f} ({write_b} bytes of the write, {read_b} + {status_b} of the read) + the "
            f"virtual servos' CPU {ms['sim']:.3f} + rigbridge and the SDK on the host {host:.3f}\n"
            f"  between ticks the loop's own work (trajectory, stats) takes {run.between_s * 1e3:.3f} ms more")


def highest(runs: list[Run]) -> str:
    first, top = runs[0], best(runs)
    text = f"{first.name}, {first.servos} servos at {first.baud} baud: "
    if top is None:
        text += f"holds none of the rates tried (lowest {min(r.rate_hz for r in runs):g} Hz)"
    else:
        tick = float(np.mean(top.costs))
        text += (f"holds {top.rate_hz:g} Hz (tick {tick * 1e3:.2f} ms); the wire takes {top.wire_s * 1e3:.2f} ms "
                 f"a cycle, {top.wire_s * top.rate_hz * 100:.0f} % of its period")
    above = [r.rate_hz for r in runs if not r.holds and (top is None or r.rate_hz > top.rate_hz)]
    if above:
        text += f"; fails at {min(above):g} Hz"
    limits = [f"{1 / wire_s(first.servos, first.baud, fast):.0f} Hz with {read_name(fast)} "
              f"({sum(cycle_bytes(first.servos, fast))} bytes)" for fast in (False, True)]
    return text + f"\n  wire-time limit {limits[0]}, {limits[1]}; the rig sends {read_name(first.fast_read)}"


# ---- runs and rows ------------------------------------------------------------------------------


@dataclasses.dataclass
class Measured:
    host: str  # load and stalls of the host while the target ran
    stalls: int
    sleeps: tuple[int, int, float]  # sleeps of 1 ms, how many woke more than 1 ms late, the latest (s)
    target: Run
    sweeps: list[list[Run]]


def measure(seconds: float, rates, *, bauds=(FAST, FASTEST), slow_rates=None, refine: int = 2, tries: int = 3,
            target_motion: Motion | None = None, stall_s: float | None = None, on_run=None) -> Measured:
    """The 200 Hz target run on the knee at 1 Mbps, then a sweep per (rig, baud): the knee and the
    12-servo chain at each of ``bauds``, and the knee at 57600 baud over ``slow_rates`` if given.
    Before them, ``stall_s`` (default: as long as the target run) of plain work to see the host's
    stalls. ``on_run(run, label)`` sees every run as it ends."""
    knee = load_body(data.path("knee"))
    knee_calibration = load_calibration(data.path("knee_calibration"), knee)
    cycle = target_motion or load_motion(data.path("knee_flexion_cycle"))
    with tempfile.TemporaryDirectory(prefix="play_loop_") as tmp:
        directory = Path(tmp)
        setups = []  # (name, rig file, body, calibration, motion, rates, baud)
        for baud in bauds:
            setups.append(("knee", knee_rig(directory, baud), knee, knee_calibration, knee_sweep(seconds), rates, baud))
            (directory / str(baud)).mkdir()
            chain_rig, chain_body_path, chain_calibration_path = chain_files(directory / str(baud), baud)
            chain = load_body(chain_body_path)
            setups.append((f"chain{CHAIN}", chain_rig, chain, load_calibration(chain_calibration_path, chain),
                           chain_sweep(seconds), rates, baud))
        if slow_rates:
            setups.append(("knee", knee_rig(directory, SLOW), knee, knee_calibration, knee_sweep(seconds), slow_rates,
                           SLOW))

        load = os.getloadavg()[0]
        stall_s = cycle.duration_s if stall_s is None else stall_s
        stalls, longest = host_stalls(stall_s, 0.5 / TARGET_HZ)
        sleeps, late, latest = sleep_lateness(stall_s / 2)
        host = (f"host: {os.cpu_count()} CPUs, load average {load:.2f}; in {stall_s:g} s of plain Python "
                f"work it stalled {stalls} time{'s' if stalls != 1 else ''} for more than {500 / TARGET_HZ:g} ms "
                f"(longest {longest * 1e3:.2f} ms): each such stall can make a {TARGET_HZ:g} Hz tick late; "
                f"{late} of {sleeps} sleeps of 1 ms woke more than 1 ms late (latest {latest * 1e3:.2f} ms): each "
                f"such one is an overrun at {1 / 0.002:g} Hz and above")
        target, sweeps = None, []
        for name, rig_path, body, calibration, motion, ladder, baud in setups:
            with open_bus(f"sim:{rig_path}", baud=baud) as bus:
                with Rig.open(body, calibration, bus, rate_hz=TARGET_HZ, torque=True) as rig:
                    if target is None:
                        target = play(rig, name, cycle, TARGET_HZ, stages=True)
                        if on_run is not None:
                            on_run(target, f" <- target: {cycle.name}, {cycle.duration_s:g} s")
                    report = None if on_run is None else (lambda run: on_run(run, ""))
                    sweeps.append(sweep(rig, name, motion, ladder, refine, tries, report))
    return Measured(host, stalls, (sleeps, late, latest), target, sweeps)


def target_verdict(measured: Measured) -> tuple[bool, str]:
    """Target 1: the knee holds 200 Hz at 1 Mbps (0 overruns, 0 missed); if not, why."""
    target, s = measured.target, measured.target.stats
    met = s.overruns == 0 and s.missed == 0 and s.stopped_by is None
    if met:
        return True, ""
    behind = max(s.overruns - target.woke_late, 0)
    return False, (f"{s.overruns} overruns, {s.missed} missed; {target.woke_late} overruns are time.sleep waking "
                   f"more than half a period late (worst {target.worst_oversleep_s * 1e3:.2f} ms: the host's "
                   f"scheduler), {behind} came behind a slow tick (tick mean {np.mean(target.costs) * 1e3:.2f} ms, "
                   f"p99 {np.percentile(target.costs, 99) * 1e3:.2f}, max {np.max(target.costs) * 1e3:.2f} ms, "
                   f"period {1e3 / TARGET_HZ:g} ms); {measured.host}")


def why_not_faster(runs: list[Run], top: Run) -> str:
    """What a tick at the highest rate held is made of, and what went wrong at the next rate."""
    tick_ms = float(np.mean(top.costs)) * 1e3
    text = (f"a tick at {top.rate_hz:g} Hz takes {tick_ms:.2f} ms: the emulated wire {top.wire_s * 1e3:.2f} ms, then "
            f"{tick_ms - top.wire_s * 1e3:.2f} ms of CPU not hidden behind it (the next tick's guard is planned while "
            f"the replies are on the wire; the bus, the inverse calibration, the SDK and the virtual servos answering "
            f"are not): at most about {1e3 / tick_ms:.0f} Hz")
    above = [r for r in runs if not r.holds and r.rate_hz > top.rate_hz]
    if above:
        r = min(above, key=lambda r: r.rate_hz)
        text += (f"; at {r.rate_hz:g} Hz {r.tries - r.clean} of {r.tries} runs overran, one with {r.stats.overruns} "
                 f"overruns and {r.stats.missed} missed in {r.stats.ticks} ticks ({r.woke_late} after time.sleep woke "
                 f"late), its slowest tick {np.max(r.costs) * 1e3:.2f} ms against a period of "
                 f"{1e3 / r.rate_hz:.2f} ms")
    return text


def results(measured: Measured) -> list[dict]:
    """The rows: the 200 Hz target, then the highest rate held per rig and baud against its limit."""
    met, why = target_verdict(measured)
    t = measured.target
    out = [row(f"play loop, knee at {TARGET_HZ:g} Hz, 1 Mbps", t.stats.overruns + t.stats.missed,
               "overruns + missed", target="0", met=met, note=why)]
    for runs in measured.sweeps:
        first, top = runs[0], best(runs)
        limit_hz = 1.0 / first.wire_s
        share = LIMIT_SHARES.get(first.baud)
        value = top.rate_hz if top else 0.0
        met = value >= share * limit_hz if share is not None else None
        if top is None:
            note = f"no rate held, lowest tried {min(r.rate_hz for r in runs):g} Hz"
        else:
            note = why_not_faster(runs, top)
            if met is False and share is not None:
                sleeps, late, latest = measured.sleeps
                note += (f"; {share:.0%} of the limit leaves at most "
                         f"{(1 / (share * limit_hz) - top.wire_s) * 1e3:.2f} ms of CPU a cycle; on this host "
                         f"{late} of {sleeps} sleeps of 1 ms woke more than 1 ms late (latest {latest * 1e3:.1f} ms)")
        bytes_ = sum(cycle_bytes(first.servos, first.fast_read))
        label, peer = f"loop rate, {first.name} ({first.servos} servos) at {first.baud / 1e6:g} Mbps", \
            f"wire-time limit ({read_name(first.fast_read)}, {bytes_} B)"
        out.append(row(label, value, "Hz", peer=peer, peer_value=limit_hz,
                       target=f">= {share:g}x peer" if share is not None else None, met=met, note=note))
        # What the ticks alone would allow, without the host's stalls: 1 / the mean tick.
        ticked = top or min(runs, key=lambda r: r.rate_hz)
        out.append(row(f"{label}: 1 / mean tick", 1.0 / float(np.mean(ticked.costs)), "Hz", peer=peer,
                       peer_value=limit_hz))
    return out


def rows(quick: bool = False, *, smoke: bool = False, seconds: float | None = None) -> list[dict]:
    """For bench/run.py: the 200 Hz target and the loop rate at 1 and 4 Mbps, 3 and 12 servos."""
    if smoke:
        measured = measure(0.05, (100,), refine=0, tries=1, target_motion=knee_sweep(0.05), stall_s=0.01)
    else:
        measured = measure(seconds or (0.4 if quick else 1.0), FAST_RATES, refine=1 if quick else 3,
                           stall_s=1.0 if quick else None)
    return results(measured)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--seconds", type=float, default=1.0, help="length of each sweep run (default 1 s)")
    parser.add_argument("--rates", type=lambda s: tuple(float(r) for r in s.split(",")), default=FAST_RATES,
                        help=f"sweep rates at 1 and 4 Mbps (default {','.join(map(str, FAST_RATES))})")
    parser.add_argument("--slow-rates", type=lambda s: tuple(float(r) for r in s.split(",")), default=SLOW_RATES,
                        help=f"sweep rates at 57600 baud (default {','.join(map(str, SLOW_RATES))})")
    parser.add_argument("--refine", type=int, default=3, help="halvings after the sweep (default 3)")
    parser.add_argument("--tries", type=int, default=3, help="runs per rate, the median decides (default 3)")
    parser.add_argument("--no-slow", action="store_true", help="skip the 57600 baud sweep")
    parser.add_argument("--profile", action="store_true", help="also cProfile the 200 Hz knee run")
    args = parser.parse_args()

    print("'cpu %' is the share of the time in rig.tick the process ran (it never blocks there): below ~95 % "
          "other processes took the CPU")
    print(HEADER)
    measured = measure(args.seconds, args.rates, slow_rates=None if args.no_slow else args.slow_rates,
                       refine=args.refine, tries=args.tries, on_run=lambda run, label: print(line(run) + label))
    print(measured.host)
    print()
    print(breakdown(measured.target))
    print("\nhighest rate held (the median run: no overrun, no missed tick), against the wire:")
    for runs in measured.sweeps:
        print("  " + highest(runs))
    print()
    print(table(results(measured)))

    if args.profile:
        knee = load_body(data.path("knee"))
        with tempfile.TemporaryDirectory(prefix="play_loop_") as tmp:
            rig_path = knee_rig(Path(tmp), FAST)
            with open_bus(f"sim:{rig_path}", baud=FAST) as bus:
                calibration = load_calibration(data.path("knee_calibration"), knee)
                with Rig.open(knee, calibration, bus, rate_hz=TARGET_HZ, torque=True) as rig:
                    profile(rig, load_motion(data.path("knee_flexion_cycle")))


if __name__ == "__main__":
    main()
