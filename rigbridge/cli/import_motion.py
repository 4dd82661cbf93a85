"""``rigbridge import-motion FILE.mot --body BODY -o motion.xml``: an OpenSim recording of a
model's coordinates as a rigbridge motion file, checked against the body before anything moves."""

from __future__ import annotations

import argparse
import os
from pathlib import Path

from rigbridge import data
from rigbridge.cli.bodyopt import add_body
from rigbridge.cli.motionopt import add_storage_options, check_lines, import_storage, is_storage, mapping_lines
from rigbridge.cli.rigopt import positive_float
from rigbridge.errors import RigbridgeError
from rigbridge.formats import load_body, save_motion
from rigbridge.rig.rig import DEFAULT_RATE_HZ

EPILOG = """\
examples:
  rigbridge import-motion gait2392_subject01_walk1_ik.mot --body knee --map knee_angle_r=femur_tibia.flexion:-1 \\
      -o walk.xml
  rigbridge import-motion hamner_subject02_running_ik.mot --body knee --map knee_angle_r=femur_tibia.flexion:-1 \\
      --start 1 --end 3 --speed 0.5 --tolerance 0.05 -o run.xml
  rigbridge import-motion walk_ik.mot --body rajagopal_knee.xml -o walk.xml   # an imported body: no --map
  rigbridge play knee gait2392_subject01_walk1_ik.mot --map knee_angle_r=femur_tibia.flexion:-1   # no file

A body imported with import-osim knows which Dof each of its model's coordinates became (its
sources): rotational coordinates are converted from degrees (inDegrees=yes) to radians first,
translations are in metres. For any other body, --map COORD=DOF[:SCALE] says it: the Dof's value
is SCALE times the file's number, in the file's units (degrees or radians, metres). --map wins
over a source. Coordinates that reach no Dof are listed. --start/--end cut the file (its seconds),
--resample HZ samples it anew, --speed 0.5 plays it at half speed (every time x 2), --tolerance T
keeps only the keyframes needed to stay within T (degrees, mm) of every sample.
The motion is then checked as the guard will see it: where it leaves the effective limits (the
guard clamps it, --strict refuses), and where it asks a Dof to move faster or to accelerate harder
than its limits (the guard slows it, and the rig lags the recording). Nothing moves.
Exit status: 0 written, 2 bad input (the file's line and column).
"""


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "import-motion", help="an OpenSim recording (.mot, .sto) as a motion file, checked against a body",
        description="Turn an OpenSim storage file of a model's coordinates (a .mot or .sto, e.g. inverse "
        "kinematics of a person walking) into a rigbridge motion file for a body, and say what the guard "
        "will do with it before anything moves.",
        epilog=EPILOG, formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("file", help="the OpenSim storage file (.mot, .sto)")
    add_body(p, "--body", required=True)
    p.add_argument("-o", "--output", required=True, metavar="MOTION.xml", help="the motion file to write")
    p.add_argument("--rate", type=positive_float, default=DEFAULT_RATE_HZ, metavar="HZ",
                   help=f"the control rate the speed check assumes, as play's (default {DEFAULT_RATE_HZ:g})")
    add_storage_options(p, speed=True)
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    if not is_storage(args.file):
        raise RigbridgeError(f"{args.file}: import-motion reads OpenSim storage files (.mot, .sto)")
    body_path = data.resolve(args.body, "body")
    body = load_body(body_path)
    output = Path(args.output)
    imported = import_storage(args, body, Path(args.file), speed=args.speed, body_ref=_body_ref(args.body, body_path,
                                                                                                   output))
    for line in mapping_lines(imported):
        print(line)
    save_motion(imported.motion, output)
    print(f"{output}: motion {imported.motion.name!r} for body {body.name!r}, {len(imported.motion.keyframes)} "
          "keyframes")
    for line in check_lines(imported.motion, body, args.rate):
        print(line)
    return 0


def _body_ref(given: str, body_path: Path, output: Path) -> str:
    """What the motion file names as its body: the bundled name, or the body file's path as seen
    from the motion file, so that ``rigbridge validate`` finds it."""
    if given in data.BODIES and not Path(given).exists():
        return given
    return Path(os.path.relpath(body_path.resolve(), output.resolve().parent)).as_posix()
