"""``rigbridge validate FILE``: check a body, motion or calibration file, print a summary or the error."""

from __future__ import annotations

import argparse
from pathlib import Path

from rigbridge import data
from rigbridge.calibration import Calibration
from rigbridge.formats import load_body
from rigbridge.formats.calibration_xml import load_calibration
from rigbridge.formats.resolve import load_motion_and_body, root_tag
from rigbridge.model import Body
from rigbridge.motion import Motion


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "validate",
        help="check a body, motion or calibration file",
        description="Check a body, motion or calibration file (a path, or a bundled name such as knee) and "
        "print a short summary. A broken file prints one line, path:line:column: what is "
        "wrong, and exits with status 2. A motion is also checked against the body it names, and so is a "
        "calibration (--body, else NAME.xml beside it, else the bundled body of that name).",
    )
    bundled = ", ".join(data.BUNDLED)
    p.add_argument("file", help=f"body, motion or calibration XML file, or a bundled name ({bundled})")
    p.add_argument("--body", default=None, help="the body a calibration is checked against (default: the "
                   "body it names, beside it or bundled)")
    p.set_defaults(run=run)


def count(n: int, noun: str) -> str:
    return f"{n} {noun}" + ("" if n == 1 else "s")


def body_summary(body: Body) -> str:
    driven = sum(body.is_driven(n) for n in body.dof_names)
    return (
        f"body {body.name!r}: {count(len(body.joints), 'joint')}, {count(len(body.dof_names), 'Dof')} "
        f"({driven} driven), {count(len(body.modifiers), 'Modifier')}, {count(len(body.couplings), 'Coupling')}"
    )


def motion_summary(motion: Motion, body: Body) -> str:
    return (
        f"motion {motion.name!r} for body {body.name!r}: {count(len(motion.keyframes), 'keyframe')} over "
        f"{motion.duration_s:g} s, moving {count(len(motion.dof_names), 'Dof')}"
    )


def calibration_summary(calibration: Calibration, body: Body) -> str:
    ids = ", ".join(str(i) for i in calibration.ids)
    return (f"calibration for body {body.name!r}: {count(len(calibration.servos), 'servo')} (ids {ids}), "
            f"{count(len(calibration.passive), 'passive Dof')}")


def calibration_body(calibration_path: Path, name: str) -> Path:
    """The body a calibration names: NAME.xml beside it (as `rigbridge sim make-rig` leaves
    them), else the bundled body of that name."""
    beside = calibration_path.parent / f"{name}.xml"
    return beside if beside.exists() else data.resolve(name)


def run(args: argparse.Namespace) -> int:
    path = data.resolve(args.file)
    tag = root_tag(path)
    if tag == "motion":
        motion, body = load_motion_and_body(path)
        summary = motion_summary(motion, body)
    elif tag == "calibration":
        named = load_calibration(path).body_name  # the file on its own first: its errors come first
        body = load_body(data.resolve(args.body) if args.body else calibration_body(path, named))
        summary = calibration_summary(load_calibration(path, body), body)
    else:
        summary = body_summary(load_body(path))
    print(f"{path}: ok: {summary}")
    return 0
