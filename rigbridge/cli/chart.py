"""``rigbridge chart BODY DOF_X DOF_Y --png FILE``: the effective envelope of one Dof against
another, with a motion's asked and clamped paths over it."""

from __future__ import annotations

import argparse
import csv
import sys
from pathlib import Path

import numpy as np

from rigbridge import data
from rigbridge.cli.bodyopt import add_body
from rigbridge.errors import FileFormatError, PostureError
from rigbridge.formats import load_body, load_motion
from rigbridge.model import Body

EPILOG = """\
examples:
  rigbridge chart arm wrist.flexion wrist.abduction --png wrist.png
  rigbridge chart arm wrist.flexion wrist.abduction --png wrist.png --motion wrist_circumduction
  rigbridge play arm wrist_circumduction --record run.csv
  rigbridge chart arm wrist.flexion wrist.abduction --png run-wrist.png --record run.csv
  rigbridge chart skeleton knee_r.flexion hip_r.flexion --png hamstrings.png --size 1600x900
  rigbridge chart arm wrist.flexion wrist.abduction --png wrist.png --at elbow.flexion=90

The shaded region is where both Dofs lie inside their effective limits (the static range
narrowed by every Modifier) at that posture, the other Dofs at rest or where --at puts them;
the hatched part of the static box is what the Modifiers cut off. Orange lines are the bounds of
the Modifiers relating the two Dofs, the dashed green box the comfort range (when it is not the
whole range). --motion draws the motion's asked path and what the guard's limit stage gives
(clamped into the effective limits); --record draws a run's .asked and .sent columns. A driven
Dof may be charted: the purple curve is where its Coupling keeps it. Exit status: 0 written,
2 bad input (an unknown Dof, one Dof twice, a broken file, no matplotlib).
"""


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "chart", help="draw the effective range of one Dof against another (a PNG)",
        description="Draw the effective envelope of DOF_Y against DOF_X as a PNG: the static box, the "
        "Modifiers' bounds, the feasible region, the comfort ranges and, optionally, a motion's asked path "
        "and the path the guard clamps it to. Needs matplotlib (pip install 'rigbridge[plot]').",
        epilog=EPILOG, formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    add_body(p)
    p.add_argument("dof_x", metavar="DOF_X", help="the Dof along the horizontal axis (JOINT.DOF)")
    p.add_argument("dof_y", metavar="DOF_Y", help="the Dof along the vertical axis (JOINT.DOF)")
    p.add_argument("--png", metavar="FILE", required=True, help="the picture to write (PNG)")
    path = p.add_mutually_exclusive_group()
    path.add_argument("--motion", metavar="M", default=None,
                      help="draw this motion's asked and clamped paths (XML file, or a bundled name: "
                      + ", ".join(data.MOTIONS) + ")")
    path.add_argument("--record", metavar="CSV", default=None,
                      help="draw a recorded run's asked and sent paths (rigbridge play --record)")
    p.add_argument("--at", metavar="DOF=VALUE", action="append", default=[],
                   help="put another Dof at this value (degrees or millimetres) for the chart; repeat")
    p.add_argument("--size", metavar="WxH", type=_size, default=(1280, 720),
                   help="picture size in pixels (default 1280x720)")
    p.set_defaults(run=run)


def _size(text: str) -> tuple[int, int]:
    width, sep, height = text.lower().partition("x")
    try:
        size = (int(width), int(height))
    except ValueError:
        size = (0, 0)
    if not sep or not (200 <= size[0] <= 8000 and 200 <= size[1] <= 8000):
        raise argparse.ArgumentTypeError(f"{text!r} is not WIDTHxHEIGHT in pixels, each 200 to 8000 (1280x720)")
    return size


def parse_at(items: list[str]) -> dict[str, float]:
    at: dict[str, float] = {}
    for text in items:
        name, sep, number = text.partition("=")
        try:
            if not sep or not name:
                raise ValueError
            at[name] = float(number)
        except ValueError:
            raise PostureError(f"cannot read --at {text!r}: write JOINT.DOF=VALUE (degrees or millimetres)") from None
    return at


def motion_paths(body: Body, motion_spec: str, dof_x: str, dof_y: str) -> tuple[np.ndarray, np.ndarray, list[str]]:
    """The motion's asked path and the guard's clamped one, sampled at 100 Hz, and the Dofs it
    also moves that bear on the two charted Dofs' limits (the chart holds them still)."""
    from rigbridge.guard import check_motion
    from rigbridge.motion import Trajectory

    motion = load_motion(data.resolve(motion_spec), body)
    check = check_motion(Trajectory(motion, body), rate_hz=100.0)
    columns = [body.dof_index(dof_x), body.dof_index(dof_y)]
    moved = [name for i, name in enumerate(body.dof_names)
             if i not in columns and np.ptp(check.asked[:, i]) > 1e-9 and name in upstream(body, dof_x, dof_y)]
    return check.asked[:, columns], check.given[:, columns], moved


def upstream(body: Body, *names: str) -> set[str]:
    """Every Dof whose value bears on these Dofs' limits or values (Modifiers, Couplings)."""
    sources: dict[str, set[str]] = {}
    for m in body.modifiers:
        sources.setdefault(m.influenced, set()).add(m.influencer)
    for c in body.couplings:
        sources.setdefault(c.driven, set()).add(c.driver)
    found: set[str] = set()
    todo = list(names)
    while todo:
        for source in sources.get(todo.pop(), ()):
            if source not in found:
                found.add(source)
                todo.append(source)
    return found - set(names)


def record_paths(csv_path: str, dof_x: str, dof_y: str) -> tuple[np.ndarray, np.ndarray]:
    """A recording's asked and sent columns of the two Dofs, as (k, 2) paths."""
    path = Path(csv_path)
    try:
        with path.open(newline="", encoding="utf-8") as f:
            rows = list(csv.reader(f))
    except OSError as e:
        raise FileFormatError(path, None, None, f"cannot read the recording: {e.strerror or e}") from None
    except UnicodeDecodeError:
        raise FileFormatError(path, None, None, "not a rigbridge recording: it is not UTF-8 text") from None
    if not rows or not rows[0] or rows[0][0] != "t_s":
        raise FileFormatError(path, 1, None, "not a rigbridge recording: its header does not start with t_s")
    header = rows[0]
    wanted = [f"{dof_x}.asked", f"{dof_y}.asked", f"{dof_x}.sent", f"{dof_y}.sent"]
    missing = [w for w in wanted if w not in header]
    if missing:
        raise FileFormatError(path, 1, None,
                              f"the recording has no column {', '.join(missing)} (a run of another body?)")
    columns = [header.index(w) for w in wanted]
    values = np.full((len(rows) - 1, 4), np.nan)
    for k, row in enumerate(rows[1:]):
        for c, column in enumerate(columns):
            cell = row[column] if column < len(row) else ""
            try:
                value = float(cell) if cell else np.nan  # an empty cell: not measured
            except ValueError:
                value = np.inf  # refused below, as an infinity is
            if cell and not np.isfinite(value):  # nan, -nan, inf, +Infinity ... (empty: not measured)
                raise FileFormatError(path, k + 2, None, f"{header[column]} is not a finite number: {cell!r}")
            values[k, c] = value
    return values[:, :2], values[:, 2:]


def run(args: argparse.Namespace) -> int:
    from rigbridge.charts import draw_envelope, envelope

    body = load_body(data.resolve(args.body, "body"))
    at = parse_at(args.at)
    env = envelope(body, args.dof_x, args.dof_y, at=at)
    for name in (args.dof_x, args.dof_y):
        if body.is_driven(name):
            print(f"rigbridge: note: {name} is driven by a Coupling: the chart shows its limits, and the "
                  "curve it follows", file=sys.stderr)
    asked = given = None
    labels: dict[str, str] = {}
    title = f"{body.name}: {args.dof_y} against {args.dof_x}"
    if args.motion is not None:
        asked, given, moved = motion_paths(body, args.motion, args.dof_x, args.dof_y)
        title += f", motion {Path(args.motion).stem}"
        if moved:
            print(f"rigbridge: note: the motion also moves {', '.join(moved)}, on which the limits drawn depend; "
                  "the chart holds them at rest or at --at", file=sys.stderr)
    elif args.record is not None:
        asked, given = record_paths(args.record, args.dof_x, args.dof_y)
        labels = {"asked_label": "asked (recording)", "given_label": "sent after the guard (recording)"}
        title += f", run {Path(args.record).name}"
    written = draw_envelope(env, args.png, asked=asked, given=given, title=title, size=args.size, **labels)
    print(f"wrote {written}")
    return 0
