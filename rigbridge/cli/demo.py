"""``rigbridge demo``: the bundled knee on the bundled virtual knee rig, one flexion cycle (or,
with ``--motion walking|running``, a person's knee as OpenSim recorded it).

The whole path a real rig takes: the motion file, the joint model with its Couplings, the
guard, the calibration, dynamixel-sdk and real Protocol 2.0 bytes to three virtual
XL430-W250-T servos, and back. No hardware is needed, and none is moved.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

from rigbridge import data
from rigbridge.cli.motionopt import check_lines, mapping_lines
from rigbridge.cli.progress import Progress
from rigbridge.cli.rigopt import REMOTE, add_zenoh_options, positive_float
from rigbridge.cli.runreport import print_summary
from rigbridge.errors import RigbridgeError, RigFault
from rigbridge.formats import load_body, load_motion
from rigbridge.formats.calibration_xml import load_calibration
from rigbridge.formats.storage import load_storage
from rigbridge.motion import Motion
from rigbridge.motion.from_storage import CoordinateMap, motion_from_storage
from rigbridge.preview import Overlays
from rigbridge.rig import Rig, Tick
from rigbridge.servo.bus import open_bus

BUS = "sim:knee"
FILM_FPS = 10
# Columns of the table: heading, Dof, which of asked/sent/measured.
COLUMNS = (
    ("flexion asked", "femur_tibia.flexion", "asked"),
    ("flexion meas.", "femur_tibia.flexion", "measured"),
    ("ext.rot meas.", "femur_tibia.rotation", "measured"),
    ("menisci mm", "femur_menisci.translation", "measured"),
    ("patella meas.", "femur_patella.flexion", "measured"),
)


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "demo",
        help="play the bundled knee's flexion cycle (or a recorded walk or run) on the bundled VIRTUAL knee rig",
        description="Play the bundled knee (the paper's Figure 9) through its flexion/extension cycle on the "
        "bundled virtual knee rig (three virtual XL430-W250-T servos, through dynamixel-sdk and real "
        "bytes), every command through the guard; print flexion as asked and as measured, the coupled "
        "terminal rotation, menisci and patella as the servos report them, and a summary of the run. With "
        "--motion walking or running, the knee follows a person's knee angle as OpenSim recorded it.",
    )
    p.add_argument("--rate", type=positive_float, default=100.0, metavar="HZ", help="control rate (default 100)")
    p.add_argument("--step-s", type=positive_float, default=0.5,
                   help="time between table rows in seconds (default 0.5)")
    p.add_argument("--pictures", metavar="DIR", default="rigbridge-demo",
                   help="where the picture and the film of the run go (default ./rigbridge-demo)")
    p.add_argument("--no-pictures", action="store_true", help="no picture, no film")
    p.add_argument("--motion", choices=tuple(data.RECORDINGS), default=None,
                   help="instead of the flexion cycle, a person's knee as OpenSim recorded it: walking (gait2392, "
                   "subject 01) or running (Hamner, subject 02), bundled in rigbridge/data/opensim/")
    p.add_argument("--bus", metavar="zenoh:LAB/RIG", default=None,
                   help="play it on a knee served elsewhere (rigbridge serve knee ... --name LAB/RIG) instead")
    add_zenoh_options(p)
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    body = load_body(data.path("knee"))
    motion = _motion(args, body)
    if not args.no_pictures and Path(args.pictures).exists() and not Path(args.pictures).is_dir():
        raise RigbridgeError(f"--pictures {args.pictures}: that is a file, not a folder for the pictures")
    if args.bus is not None:
        if not str(args.bus).startswith(REMOTE):
            raise RigbridgeError(f"rigbridge demo runs on the bundled virtual knee, or with --bus {REMOTE}LAB/RIG on "
                                 f"a knee served elsewhere; for --bus {args.bus} use rigbridge play")
        return run_remote(args, body, motion)
    calibration = load_calibration(data.path("knee_calibration"), body)
    print(f"rigbridge demo: the bundled knee (rigbridge/data/knee.xml) through {motion.name!r}{_what(args)} "
          f"({motion.duration_s:g} s) on {BUS}, the bundled VIRTUAL knee rig: three virtual XL430-W250-T "
          f"driven through dynamixel-sdk at {args.rate:g} Hz, every command through the guard.")
    print("Knee flexion positive, degrees; the menisci in millimetres.\n")
    rows: list[Tick] = []
    film: list[Tick] = []  # the run at FILM_FPS, for the pictures
    every = max(1, round(args.step_s * args.rate))
    film_every = max(1, round(args.rate / FILM_FPS))
    with open_bus(BUS) as bus:
        with Rig.open(body, calibration, bus, rate_hz=args.rate, torque=True) as rig:
            started = time.monotonic()
            seen = [0]

            def keep(tick: Tick) -> None:
                if seen[0] % every == 0:
                    rows.append(tick)
                if seen[0] % film_every == 0:
                    film.append(tick)
                seen[0] += 1

            try:
                stats = rig.play(motion, progress=Progress("knee"), on_tick=keep)
            except RigFault as fault:
                print(f"rigbridge: stopped: {fault}", file=sys.stderr)
                return 3
            print_table(body, rows)
            print()
            print_summary(rig, stats, time.monotonic() - started)
    if not args.no_pictures:
        print()
        pictures(body, film, Path(args.pictures))
    return 0


def _motion(args: argparse.Namespace, body) -> Motion:
    """The flexion cycle, or a bundled recording mapped onto the knee (the mapping and the check said)."""
    if getattr(args, "motion", None) is None:
        return load_motion(data.path("knee_flexion_cycle"), body)
    path, mapping = data.recording(args.motion)
    imported = motion_from_storage(load_storage(path), body, [CoordinateMap.parse(mapping)])
    print(f"rigbridge demo: {args.motion}, recorded by OpenSim ({path.name}, rigbridge/data/opensim/README.md)")
    for line in mapping_lines(imported) + check_lines(imported.motion, body, args.rate):
        print(line)
    print()
    return imported.motion


def _what(args: argparse.Namespace) -> str:
    return f" (a person {args.motion})" if getattr(args, "motion", None) else ""


def run_remote(args: argparse.Namespace, body, motion) -> int:
    """The demo on a knee served elsewhere: played by its host, shown from what it measured."""
    from rigbridge.cli.remote import connect
    from rigbridge.motion import Trajectory
    from rigbridge.net.remote import RemoteFault, RemoteRefusal

    print(f"rigbridge demo: the bundled knee through {motion.name!r} ({motion.duration_s:g} s) on {args.bus}, "
          "played by that rig's host through its guard.")
    with connect(args, body) as rig:
        bar = Progress("knee")
        try:
            run = rig.play(motion, progress=lambda done, total: bar(round(done * 100), round(total * 100)))
        except (RemoteFault, RemoteRefusal) as stop:
            print(f"rigbridge: stopped: {stop}", file=sys.stderr)
            return 3
    trajectory = Trajectory(motion, body)
    start_s = run.motion_started_s if run.motion_started_s is not None else run.states[0][0]
    ticks = []
    for stamp, values in run.states:
        t_s = stamp - start_s
        if t_s < 0:
            continue  # the lead-in, before the motion's time 0
        measured = np.array([values.get(n, np.nan) for n in body.dof_names])
        asked = trajectory.resolve(np.array([min(t_s + trajectory.start_s, trajectory.end_s)])).values[0]
        ticks.append(Tick(t_s, asked, measured, measured))  # what was sent is the host's: shown as measured
    print_table(body, every(ticks, args.step_s))
    print()
    for line in run.summary:
        print(line)
    if not args.no_pictures and ticks:
        print()
        pictures(body, every(ticks, 1.0 / FILM_FPS), Path(args.pictures), ghost=False)
    return 0


def every(ticks: list[Tick], step_s: float) -> list[Tick]:
    """The first tick at or after each multiple of ``step_s`` (states come when they come)."""
    kept, due = [], 0.0
    for tick in ticks:
        if tick.t_s >= due - 1e-9:
            kept.append(tick)
            due += step_s * (1 + (tick.t_s - due) // step_s)
    return kept


def pictures(body, film: list[Tick], folder: Path, ghost: bool = True) -> None:
    """The knee at its deepest flexion, and the film of the run: commanded, with the posture the
    servos measured as a blue ghost. Without GL, say how to get it."""
    from rigbridge.preview.context import PreviewUnavailable
    from rigbridge.preview.output import render_image, render_postures

    try:
        folder.mkdir(parents=True, exist_ok=True)
        deepest = max(film, key=lambda t: t.sent[body.dof_index("femur_tibia.flexion")])
        image = render_image(body, deepest.sent, folder / "knee.png", size=(960, 720), view="side",
                             overlays=Overlays(limits=True), ghost=deepest.measured if ghost else None)
        video = render_postures(body, np.array([t.sent for t in film]), folder / "knee.gif",
                                ghosts=np.array([t.measured for t in film]) if ghost else None, fps=FILM_FPS,
                                size=(480, 360), view="side", progress=Progress("film"))
    except PreviewUnavailable as e:
        print(f"pictures: none ({e})")
        return
    what = "the measured posture is the blue ghost" if ghost else "the posture the host measured"
    print(f"pictures: {image} (the deepest flexion, limits drawn) and {video} (the run; {what})")


def print_table(body, rows: list[Tick]) -> None:
    header = ["t s"] + [h for h, _, _ in COLUMNS] + ["limits"]
    print("  ".join(f"{h:>13}" for h in header))
    for tick in rows:
        cells = [f"{tick.t_s:13.2f}"]
        for _, dof, which in COLUMNS:
            cells.append(f"{getattr(tick, which)[body.dof_index(dof)]:13.2f}")
        inside = bool(body.resolve(tick.sent[None, :]).within_limits.all())
        cells.append(f"{'ok' if inside else 'OUTSIDE':>13}")
        print("  ".join(cells))
