"""``rigbridge play BODY MOTION``: play a keyframe motion on a rig, through the guard."""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from rigbridge import data
from rigbridge.atomic import check_writable
from rigbridge.cli.bodyopt import add_body
from rigbridge.cli.motionopt import add_storage_options, check_lines, is_storage, load_any_motion
from rigbridge.cli.progress import Progress
from rigbridge.cli.rigopt import add_rig_options, is_remote, open_rig, positive_float
from rigbridge.cli.runreport import print_summary
from rigbridge.errors import LimitError, RigFault
from rigbridge.formats import load_body
from rigbridge.rig.plot import plot_recording

EXIT_BAD_INPUT, EXIT_FAULT, EXIT_INTERRUPTED = 2, 3, 130

EPILOG = """\
examples:
  rigbridge play knee knee_flexion_cycle                 # the bundled VIRTUAL knee rig
  rigbridge play arm wrist_circumduction --record run.csv
  rigbridge play knee my_motion.xml --bus /dev/ttyUSB0 --calibration knee.cal.xml --strict --speed 0.25
  rigbridge play knee knee_flexion_cycle --bus zenoh:lab/knee --record run.csv   # a rig served elsewhere
  rigbridge play knee gait2392_subject01_walk1_ik.mot --map knee_angle_r=femur_tibia.flexion:-1 --record run.csv
  rigbridge play rajagopal_knee.xml walk_ik.mot --start 1 --end 3 --bus sim:rajagopal_knee.rig.toml \\
      --calibration rajagopal_knee.cal.xml        # an imported body maps its own coordinates

A recorded motion (an OpenSim .mot or .sto) plays directly: --map COORD=DOF[:SCALE] says which Dof
each coordinate sets (an imported body's sources say it without), --start/--end cut it, --resample
samples it anew, --tolerance thins its keyframes, and --speed slows it as any motion; what was
mapped and left out, and where the guard will step in, is printed before anything moves (see
rigbridge import-motion --help).

Every command goes through the guard: Couplings, the Modifiers' effective limits (clamped, or
refused with --strict), velocity and acceleration limits, the path between ticks, the calibrated
range and the servos' own limits. The recording has one row per tick: t_s, then every Dof's
.asked, .sent and .measured. Exit status: 0 done, 2 bad input, 3 a fault stopped the run (a servo
lost or shut down), 130 interrupted (Ctrl-C or SIGTERM); the recording keeps every sample taken.
With --bus zenoh:LAB/RIG the motion is played by that rig's host (rigbridge serve), through its
guard and its settings (--strict, --rate, --stop are the host's); the recording holds the measured
postures the host published.
"""


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "play", help="play a motion on a rig (virtual by default), through the guard",
        description="Play a keyframe motion on a servo rig at a fixed rate, every command through the guard, "
        "and print timing, the guard's interventions and the tracking error.",
        epilog=EPILOG, formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    add_body(p)
    p.add_argument("motion", help="motion XML file, a bundled name (" + ", ".join(data.MOTIONS) + "), or an OpenSim "
                   "recording (.mot, .sto)")
    add_rig_options(p)
    p.add_argument("--record", metavar="CSV", default=None,
                   help="write one row per tick (flushed as it goes); with matplotlib also CSV's .png")
    p.add_argument("--speed", type=positive_float, default=1.0,
                   help="play the motion this much faster (0.25: four times slower; default 1)")
    add_storage_options(p)
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    body = load_body(data.resolve(args.body, "body"))
    motion = load_any_motion(args, body, args.motion)
    if args.record is not None:
        check_writable(args.record)  # before anything moves, not after the rig is open
    if is_storage(args.motion):  # a recording was never looked at: say what the guard will do
        for line in check_lines(motion, body, args.rate, args.speed):  # as rig.play will pace it
            print(line)
    if is_remote(args):
        from rigbridge.cli.remote import play_remote  # needs the net extra

        return play_remote(args, body, motion)
    with open_rig(args, body) as rig:
        policy = "strict: refuse" if args.strict else "clamp"
        print(f"playing {motion.name!r} ({motion.duration_s / args.speed:g} s) on {body.name!r} via {rig.bus.spec} "
              f"at {rig.rate_hz:g} Hz; limits: {policy}; stop policy: {args.stop}")
        for name in rig.unmoved(motion):
            print(f"rigbridge: note: the motion sets {name}, which is passive (no servo): nothing moves it",
                  file=sys.stderr)
        started = time.monotonic()
        try:
            stats = rig.play(motion, record=args.record, speed=args.speed, progress=Progress("playing"))
        except (RigFault, LimitError) as stop:
            print(f"rigbridge: stopped: {stop}", file=sys.stderr)
            partial = stop.stats  # the run up to the stop, when there was one
            if partial is not None:
                print_summary(rig, partial, time.monotonic() - started)
            _report_recording(args, partial)
            if isinstance(stop, LimitError):
                return EXIT_BAD_INPUT  # the motion asks for what the limits refuse
            return EXIT_INTERRUPTED if stop.reason == "interrupted" else EXIT_FAULT
        print_summary(rig, stats, time.monotonic() - started)
        _report_recording(args, stats, title=f"{motion.name} on {body.name}")
    return 0


def _report_recording(args: argparse.Namespace, stats, title: str = "") -> None:
    if args.record is None or stats is None:
        return
    print(f"recording: {args.record} ({stats.ticks} rows)")
    if stats.ticks:
        picture = plot_recording(args.record, Path(args.record).with_suffix(".png"), title)
        if picture is not None:
            print(f"plot: {picture}")
        else:
            print("plot: none (drawing it needs matplotlib: pip install 'rigbridge[plot]')")
