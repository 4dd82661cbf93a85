"""``rigbridge sim serve``: the virtual Dynamixel bus as a service for any client."""

from __future__ import annotations

import argparse
from pathlib import Path

from rigbridge.calibration.nominal import DEFAULT_MODEL
from rigbridge.cli.bodyopt import add_body
from rigbridge.errors import RigbridgeError

EPILOG = """\
examples:
  rigbridge sim serve                          # the bundled knee rig on a new pty
  rigbridge sim serve --rig arm --tcp 127.0.0.1:0
  rigbridge sim serve --servo xl430-w250:1,2 --servo ax-12a:3 --baud 57600
  rigbridge sim serve --rig path/to/my_rig.toml --wire-timing

Servos given with --servo start at their factory defaults (ID as given, baud from --baud
or the model's default). Rig files are described in docs/rig-format.md.
"""


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--rig", help="rig file or bundled rig (knee, arm); default knee "
                   "unless --servo is given")
    p.add_argument("--servo", action="append", default=[], metavar="MODEL:ID[,ID...]",
                   help="an ad-hoc servo (or several of one model), e.g. xl430-w250:1,2; repeatable")
    p.add_argument("--baud", type=int, help="baud rate of --servo servos (default: each model's factory rate)")
    where = p.add_mutually_exclusive_group()
    where.add_argument("--pty", action="store_true", help="serve on a new pty (the default)")
    where.add_argument("--tcp", metavar="HOST:PORT", help="serve on TCP, e.g. 127.0.0.1:0 (0 = any free port)")
    p.add_argument("--wire-timing", action="store_true",
                   help="make bytes take their wire time (10 bits each) plus Return Delay Time")



def run(args: argparse.Namespace) -> int:
    from rigbridge.sim import serve  # the sim is loaded only when asked for

    return serve.serve(args)


MAKE_RIG_EPILOG = """\
examples:
  rigbridge sim make-rig knee.xml              # knee.rig.toml + knee.cal.xml beside it
  rigbridge play knee.xml my_motion.xml --bus sim:knee.rig.toml --calibration knee.cal.xml

Every independent Dof gets one servo (ids 1, 2, ... in body order), mounted so that the middle of
its range is the horn's centre and geared so that its whole range fits in 300 degrees (270 on a
servo that turns 300 in all, such as the AX-12A). A Dof whose range is a single value is passive.
The calibration is nominal, for the virtual rig only: a real rig is measured with
`rigbridge calibrate`.
"""


def make_rig(args: argparse.Namespace) -> int:
    from rigbridge import data
    from rigbridge.atomic import write_atomic
    from rigbridge.calibration.nominal import nominal_calibration, virtual_rig_toml
    from rigbridge.firmware_profiles import load_profile
    from rigbridge.formats import load_body
    from rigbridge.formats.calibration_xml import save_calibration

    body_path = data.resolve(args.body)
    body = load_body(body_path)
    bundled = not Path(args.body).exists()  # a bundled name: write here, not into the package
    prefix = Path(args.output) if args.output else Path(body.name) if bundled else body_path.with_suffix("")
    rig_path, calibration_path = Path(f"{prefix}.rig.toml"), Path(f"{prefix}.cal.xml")
    calibration = nominal_calibration(body, model=args.model, bus=f"sim:{rig_path}")
    rates = load_profile(args.model).baud_rates.values()
    if args.baud not in rates:  # the rig file would load nowhere
        raise RigbridgeError(f"--baud {args.baud}: {args.model} talks at {', '.join(map(str, sorted(rates)))} baud")
    write_atomic(rig_path, virtual_rig_toml(calibration, body, baud=args.baud).encode())
    save_calibration(calibration, calibration_path)
    print(f"{rig_path}: virtual rig of {len(calibration.servos)} {args.model} for body {body.name!r}")
    print(f"{calibration_path}: its nominal calibration"
          + (f" ({len(calibration.passive)} passive Dofs)" if calibration.passive else ""))
    print(f"play a motion on it: rigbridge play {args.body if bundled else body_path} MOTION.xml --bus sim:{rig_path} "
          f"--calibration {calibration_path}")
    return 0


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("sim", help="virtual Dynamixel servos", description="Virtual Dynamixel servos.")
    commands = p.add_subparsers(dest="sim_command", metavar="SIM_COMMAND", required=True)
    s = commands.add_parser(
        "serve", help="run a virtual bus on a pty or TCP port",
        description="Run a virtual Dynamixel bus that any client (dynamixel-sdk, Dynamixel Wizard "
        "through a pty, your own code) can talk to. Prints where it listens first, on a line of "
        "its own, then the servos on the bus; runs until Ctrl-C or SIGTERM.",
        epilog=EPILOG, formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    add_arguments(s)
    s.set_defaults(run=run)
    m = commands.add_parser(
        "make-rig", help="a virtual rig and a nominal calibration for any body",
        description="Write a virtual rig file (one servo per independent Dof) and the nominal calibration that\n"
        "maps the body onto it, so that any body, an imported OpenSim knee for one, plays on virtual\n"
        "servos at once.",
        epilog=MAKE_RIG_EPILOG, formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    add_body(m)
    m.add_argument("-o", "--output", metavar="PREFIX", default=None,
                   help="write PREFIX.rig.toml and PREFIX.cal.xml (default: the body file's path without .xml; "
                   "for a bundled body, its name in this folder)")
    m.add_argument("--model", default=DEFAULT_MODEL, help=f"servo model of every servo (default {DEFAULT_MODEL})")
    m.add_argument("--baud", type=int, default=1_000_000, help="the rig's baud rate (default 1000000)")
    m.set_defaults(run=make_rig)
