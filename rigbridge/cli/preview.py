"""``rigbridge preview BODY``: the body drawn as bones, to a PNG, a video or a live window."""

from __future__ import annotations

import argparse
import sys

import numpy as np

from rigbridge import data
from rigbridge.atomic import check_writable
from rigbridge.charts.live import parse_pair
from rigbridge.cli.bodyopt import add_body
from rigbridge.cli.motionopt import add_storage_options, load_any_motion
from rigbridge.cli.pose import apply, posture_problems
from rigbridge.cli.progress import Progress
from rigbridge.cli.rigopt import add_rig_options, positive_float
from rigbridge.errors import RigbridgeError
from rigbridge.formats import load_body
from rigbridge.model import DofKind
from rigbridge.motion import Trajectory
from rigbridge.preview import VIEWS, Overlays
from rigbridge.preview.output import parse_size, render_image, render_panels, render_video

EPILOG = """\
examples:
  rigbridge preview knee --pose femur_tibia.flexion=90 --png knee.png --view side
  rigbridge preview arm --pose wrist.flexion=60 --overlays limits --png wrist.png --focus wrist
  rigbridge preview arm --focus wrist.flexion --only wrist --png hand.png
  rigbridge preview knee --motion knee_flexion_cycle --video knee.mp4 --fps 30
  rigbridge preview knee --motion gait2392_subject01_walk1_ik.mot --map knee_angle_r=femur_tibia.flexion:-1 \\
      --start 0.5 --end 2 --speed 0.5 --video walk.mp4      (an OpenSim recording, at half speed)
  rigbridge preview knee --panels femur_tibia.flexion=0,45,90,120 --png knee.png
  rigbridge preview arm --focus wrist --panels wrist.flexion=-60,0,60 --png wrist.png
  rigbridge preview knee --overlays all --window
  rigbridge preview arm --focus wrist --window      (with the wrist's range chart beside it)

Overlays: frames (joint and Dof axes: x red, y green, z blue), curves (sliding axes' paths, the
present point marked), limits (each rotation Dof's range as an arc: grey static, green comfort,
orange effective after Modifiers, dark spoke at the present angle); all, none. The bones of a
joint with a Dof outside its effective range are red.
Framing: the camera fits the bones drawn, the ground right under them. --focus JOINT aims it at a
joint and what it moves, looking along the axis of its Dof (JOINT.DOF to choose which; --view
overrides), with the bones it articulates with pale and the rest hidden; no ground unless the
joint's bones are what the body stands on. --hide and --only take joints' bones out or keep only
theirs.
Captions: below each picture, the Dofs that move (away from rest, or the focused joint's), their
values and effective ranges, the Modifier that sets a limit, and a legend of the overlays and
the ghost drawn; a video's frames carry their time. --caption none leaves the band out, --caption
TEXT writes TEXT instead. --panels DOF=V1,V2,... draws one panel per value side by side in the
--png (each panel --size, default 480x540), one camera framing them all; with --focus on the
Dof's joint, seen along that Dof's axis.
Window: the range chart (as `rigbridge chart` draws it) beside the sliders, the posture a dot on
it, when --focus is on a joint with a Modifier between two of its Dofs, or for --chart X,Y.
Without a GL context (no EGL or Mesa) the command says which Debian packages to install.
"""


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "preview", help="draw a body as bones: a PNG, a video of a motion, or a live window",
        description="Draw a body at a posture (or through a motion) as lit bones on a ground grid, with "
        "optional overlays: its frames, sliding curves and limit arcs.",
        epilog=EPILOG, formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    add_body(p)
    p.add_argument("--pose", action="append", default=[], metavar="DOF=VALUE",
                   help="a Dof's value (degrees or mm) or pPARAM; repeat for several")
    p.add_argument("--png", metavar="FILE", help="write one image of the posture")
    p.add_argument("--motion", help="a motion file or bundled name, or an OpenSim recording (.mot, .sto), for --video "
                   "(and --window)")
    p.add_argument("--video", metavar="FILE", help="write the motion as .mp4 or .gif (needs --motion)")
    p.add_argument("--fps", type=positive_float, default=30.0, help="video frames per second (default 30)")
    p.add_argument("--window", action="store_true", help="open a live window with a slider per Dof")
    p.add_argument("--size", type=_size, default=None, help="image size WIDTHxHEIGHT (default 1280x720, "
                   "videos 640x360)")
    p.add_argument("--view", choices=tuple(VIEWS), default=None,
                   help="where the camera stands (default iso; with --focus, along the focused Dof's axis)")
    p.add_argument("--focus", metavar="JOINT[.DOF]",
                   help="aim at a joint and what it moves, seen along its Dof's axis (the Dof a Modifier limits, "
                   "else its first rotation; JOINT.DOF chooses)")
    p.add_argument("--hide", type=_joints, default=(), metavar="JOINT[,JOINT]", help="leave out these joints' bones")
    p.add_argument("--only", type=_joints, default=(), metavar="JOINT[,JOINT]",
                   help="draw these joints' bones only")
    p.add_argument("--overlays", type=_overlays, default=Overlays(), help="frames,curves,limits, all or none")
    p.add_argument("--caption", default="auto", metavar="auto|none|TEXT",
                   help="the band below each picture: auto (the moving Dofs, their ranges, a legend; a video's "
                   "time), none, or this text (default auto)")
    p.add_argument("--panels", type=_panels, default=None, metavar="DOF=V1,V2,...",
                   help="with --png: one panel per value of DOF, side by side (the --pose values for the rest)")
    p.add_argument("--chart", type=_chart, default="auto", metavar="DOF_X,DOF_Y|none",
                   help="with --window: the range chart of DOF_Y against DOF_X beside it, the posture a dot on it "
                   "(default: the focused joint's Modifier's two Dofs, if it has one; none: no chart)")
    add_rig_options(p, bus_default="none; with --window, a rig to mirror the sliders onto through the guard, "
                    "its measured posture drawn as a ghost")
    add_storage_options(p, speed=True)
    p.set_defaults(run=run)


def _size(text: str) -> tuple[int, int]:
    try:
        return parse_size(text)
    except ValueError as e:
        raise argparse.ArgumentTypeError(str(e)) from None


def _joints(text: str) -> tuple[str, ...]:
    names = tuple(n.strip() for n in text.split(",") if n.strip())
    if not names:
        raise argparse.ArgumentTypeError("name one joint or more, separated by commas")
    return names


def _panels(text: str) -> tuple[str, tuple[float, ...]]:
    name, sep, values = text.partition("=")
    try:
        numbers = tuple(float(v) for v in values.split(",") if v.strip())
    except ValueError:
        numbers = ()
    if not sep or not name.strip() or not numbers:
        raise argparse.ArgumentTypeError(f"{text!r} is not DOF=V1,V2,... (values in degrees or mm)")
    return name.strip(), numbers


def _chart(text: str) -> tuple[str, str] | str | None:
    if text == "auto":
        return text
    try:
        return parse_pair(text)
    except ValueError as e:
        raise argparse.ArgumentTypeError(str(e)) from None


def _overlays(text: str) -> Overlays:
    try:
        return Overlays.parse(text)
    except ValueError as e:
        raise argparse.ArgumentTypeError(str(e)) from None


def run(args: argparse.Namespace) -> int:
    if args.panels and not args.png:
        raise RigbridgeError("--panels goes with --png FILE")
    if not (args.png or args.video or args.window):
        raise RigbridgeError("say what to draw: --png FILE, --motion M --video FILE, or --window")
    if args.video and not args.motion:
        raise RigbridgeError("--video needs --motion")
    if args.chart != "auto" and not args.window:
        raise RigbridgeError("--chart goes with --window (rigbridge chart draws the chart as a PNG)")
    for output in (args.png, args.video):
        if output:
            check_writable(output)  # before the rendering, not after it
    if args.bus and not args.window:
        raise RigbridgeError("--bus goes with --window (rigbridge pose --bus moves a rig to one posture)")
    path = data.resolve(args.body, "body")
    body = load_body(path)
    posture = apply(body.posture(), args.pose)
    # A posture the model forbids is drawn all the same (the picture may be the point), and said,
    # as pose says it: the command then exits 1.
    problems = posture_problems(body, posture) if args.pose else []
    if args.png and args.panels:
        name, values = args.panels
        postures = [apply(posture.copy(), [f"{name}={v!r}"]) for v in values]
        focus = args.focus
        if focus == name.rpartition(".")[0] and body.dof(name).kind is DofKind.ROTATION:
            focus = name  # the panels' Dof of the focused joint: look along its axis
        problems += [p for one in postures for p in posture_problems(body, one) if p not in problems]
        written = render_panels(body, np.array([p.values for p in postures]), args.png, size=args.size or (480, 540),
                                view=args.view, overlays=args.overlays, base_dir=path.parent, focus=focus,
                                hide=args.hide, only=args.only, caption=args.caption)
        print(f"wrote {written}" + (" (a posture outside the effective limits: see below)" if problems else ""))
    elif args.png:
        written = render_image(body, posture.values, args.png, size=args.size or (1280, 720), view=args.view,
                               overlays=args.overlays, base_dir=path.parent, focus=args.focus, hide=args.hide,
                               only=args.only, caption=args.caption)
        print(f"wrote {written}" + (" (a posture outside the effective limits: see below)" if problems else ""))
    for problem in problems:
        print(f"rigbridge: {problem}", file=sys.stderr)
    if args.video:
        motion = load_any_motion(args, body, args.motion, speed=args.speed)
        written = render_video(Trajectory(motion, body), args.video, fps=args.fps, size=args.size or (640, 360),
                               view=args.view, overlays=args.overlays, base_dir=path.parent,
                               progress=Progress("rendering"), focus=args.focus, hide=args.hide, only=args.only,
                               caption=args.caption)
        print(f"wrote {written}")
    if args.window:
        from rigbridge.preview.window import run_window

        return run_window(args, body, path.parent, posture)
    return 1 if problems else 0
