"""A motion argument that may be an OpenSim recording (.mot/.sto) as well as a motion file, the
options that say how to take the recording (--map, --start, --end, --resample, --tolerance), and
the check of a motion before anything moves (import-motion, play, demo)."""

from __future__ import annotations

import argparse
import warnings
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from rigbridge import data
from rigbridge.cli.rigopt import finite_float, positive_float
from rigbridge.errors import RigbridgeError, RigbridgeWarning
from rigbridge.formats import load_motion
from rigbridge.formats.storage import load_storage
from rigbridge.guard import check_motion
from rigbridge.model import Body
from rigbridge.motion import Motion, Trajectory
from rigbridge.motion.from_storage import (
    CoordinateMap,
    ImportedMotion,
    ImportOptions,
    motion_from_storage,
    stretched,
)
from rigbridge.motion.pace import pace_excesses

STORAGE_SUFFIXES = (".mot", ".sto")
STORAGE_OPTIONS = ("map", "start", "end", "resample", "tolerance")
LIMITS_RATE_HZ = 1000.0  # check_motion's sampling: every millisecond of the motion


def add_storage_options(p: argparse.ArgumentParser, *, speed: bool = False) -> None:
    """The options of a .mot/.sto motion (``speed``: also --speed, which stretches its times)."""
    g = p.add_argument_group("a recorded motion (.mot, .sto)")
    g.add_argument("--map", action="append", default=[], type=_coordinate_map, metavar="COORD=DOF[:SCALE]",
                   help="the file's coordinate COORD sets Dof DOF, times SCALE (default 1), in the file's units; "
                   "repeat for several; overrides what an imported body's sources say")
    g.add_argument("--start", type=finite_float, default=None, metavar="S",
                   help="begin at this time of the file (seconds)")
    g.add_argument("--end", type=finite_float, default=None, metavar="S", help="end at this time of the file (seconds)")
    g.add_argument("--resample", type=positive_float, default=None, metavar="HZ",
                   help="samples at this rate (linear interpolation) instead of the file's own")
    g.add_argument("--tolerance", type=_tolerance, default=None, metavar="T",
                   help="drop samples that the straight line between the kept ones passes within T of (the "
                   "Dofs' units: degrees, mm); default: a keyframe every sample")
    if speed:
        g.add_argument("--speed", type=positive_float, default=1.0,
                       help="play it this much faster (0.5: half speed, every time x 2; default 1)")


def _coordinate_map(text: str) -> CoordinateMap:
    try:
        return CoordinateMap.parse(text)
    except ValueError as e:
        raise argparse.ArgumentTypeError(str(e)) from None


def _tolerance(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        value = float("nan")
    if not value >= 0 or not np.isfinite(value):
        raise argparse.ArgumentTypeError(f"{text!r} is not a number of zero or more")
    return value


def is_storage(path: str | Path) -> bool:
    return Path(path).suffix.lower() in STORAGE_SUFFIXES


def import_options(args: argparse.Namespace, speed: float = 1.0) -> ImportOptions:
    return ImportOptions(args.start, args.end, args.resample, speed, args.tolerance)


def load_any_motion(args: argparse.Namespace, body: Body, given: str, *, speed: float = 1.0,
                    body_ref: str | None = None) -> Motion:
    """``given`` as a recording (mapped, its mapping printed) or as a motion file, ``speed`` times
    as fast; the recording's options with a motion file are an error, not ignored."""
    if is_storage(given):
        imported = import_storage(args, body, Path(given), speed=speed, body_ref=body_ref)
        print_mapping(imported)
        return imported.motion
    used = [f"--{o}" for o in STORAGE_OPTIONS if getattr(args, o, None) not in (None, [])]
    if used:
        raise RigbridgeError(f"{', '.join(used)} go with a recorded motion (.mot, .sto), not {given}")
    path = data.resolve(given, "motion")
    motion = load_motion(path, body)
    if motion.body != body.name:  # its Dofs are the body's (load_motion checked): the file names another
        warnings.warn(f"{path}: a motion of body {motion.body!r} (its body attribute), played on {body.name!r}, "
                      "whose Dofs it sets", RigbridgeWarning, stacklevel=2)
    return stretched(motion, speed)


def import_storage(args: argparse.Namespace, body: Body, path: Path, *, speed: float = 1.0,
                   body_ref: str | None = None, maps: Sequence[CoordinateMap] | None = None) -> ImportedMotion:
    storage = load_storage(path)
    return motion_from_storage(storage, body, args.map if maps is None else maps, import_options(args, speed),
                               body_ref)


def print_mapping(imported: ImportedMotion) -> None:
    for line in mapping_lines(imported):
        print(line)


def mapping_lines(imported: ImportedMotion) -> list[str]:
    """What was mapped, what was left out (grouped by why), and the keyframes made."""
    lines = ["mapped: " + m.describe(imported.in_degrees) for m in imported.mappings]
    unmapped = [c for c, why in imported.left_out if why.startswith("no Dof")]
    if unmapped:
        why = next(why for c, why in imported.left_out if why.startswith("no Dof"))
        lines.append(f"left out, {why}: {len(unmapped)} coordinate{'s' if len(unmapped) != 1 else ''}: "
                     + ", ".join(unmapped))
    lines += [f"left out: {c}: {why}" for c, why in imported.left_out if not why.startswith("no Dof")]
    motion = imported.motion
    first, last = motion.keyframes[0].time_s, motion.keyframes[-1].time_s
    lines.append(f"motion {motion.name!r}: {len(motion.keyframes)} keyframes (of {imported.samples} samples) over "
                 f"t = {first:g}..{last:g} s ({motion.duration_s:g} s)")
    return lines


def check_lines(motion: Motion, body: Body, rate_hz: float, speed: float = 1.0) -> list[str]:
    """check_motion's report and the velocity/acceleration one, before anything moves, for the
    motion played ``speed`` times as fast (as ``rig.play`` does); times are the motion's own."""
    trajectory = Trajectory(stretched(motion, speed), body)
    lines = _limit_lines(trajectory, body, speed)
    for e in pace_excesses(trajectory, rate_hz):
        unit = body.dof(e.dof).unit + ("/s" if e.what == "velocity" else "/s²")
        lines.append(f"  {e.what}: {e.dof}{_driven(body, e.dof)} up to {_amount(e.worst)} {unit} at t = "
                     f"{e.at_s * speed:.3f} s (limit {e.limit:g} {unit}), over it at {e.ticks_over} ticks of "
                     f"{rate_hz:g} Hz between t = {e.first_s * speed:.3f} and {e.last_s * speed:.3f} s: the guard "
                     "slows it there, and the rig lags the recording")
    if len(lines) == 0:
        return [f"check: every sample inside the effective limits ({LIMITS_RATE_HZ:g} Hz) and the velocity and "
                f"acceleration limits ({rate_hz:g} Hz ticks): the guard should not need to step in"]
    heading = (f"check, before anything moves (limits every {1000 / LIMITS_RATE_HZ:g} ms, speed at {rate_hz:g} Hz "
               "ticks): the guard will step in")
    return [heading, *lines]


def _limit_lines(trajectory: Trajectory, body: Body, speed: float) -> list[str]:
    check = check_motion(trajectory, LIMITS_RATE_HZ)
    times = check.times_s * speed  # the motion's own times, as the recording stamps them
    lines = []
    for i in np.flatnonzero(check.outside.any(axis=0)).tolist():
        name, unit = body.dof_names[i], body.dofs[i].unit
        rows = np.flatnonzero(check.outside[:, i])
        worst = rows[np.argmax(np.abs(check.asked[rows, i] - check.given[rows, i]))]
        lines.append(f"  effective limits: {name}{_driven(body, name)} leaves them at {len(rows)} of "
                     f"{len(times)} samples, t = {times[rows[0]]:.3f}..{times[rows[-1]]:.3f} s; worst "
                     f"{check.asked[worst, i]:.4g} {unit} at t = {times[worst]:.3f} s, which the guard "
                     f"clamps to {check.given[worst, i]:.4g} {unit} (--strict refuses it)")
    return lines


def _driven(body: Body, name: str) -> str:
    """A driven Dof's note: it moves because its driver does, and follows what the guard does to it."""
    coupling = next((c for c in body.couplings if c.driven == name), None)
    return f" (driven by {coupling.driver})" if coupling is not None else ""


def _amount(value: float) -> str:
    return f"{value:.1f}" if abs(value) < 1000 else f"{value:.0f}"
