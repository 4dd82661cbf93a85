"""Options shared by the commands that drive a rig (play, pose --bus, demo), and opening one.

With no ``--bus`` a bundled body plays on its bundled VIRTUAL rig with its bundled calibration,
and the command says so; any other bus needs ``--calibration``. Ctrl-C and SIGTERM stop the rig
the same way (its stop policy; ``rigbridge.cli.main`` makes SIGTERM a KeyboardInterrupt), so a
``kill`` from a test harness is as safe as a keypress.
"""

from __future__ import annotations

import argparse
import contextlib
import math
import sys
from collections.abc import Iterator

from rigbridge import data
from rigbridge.cli.notices import first_time
from rigbridge.errors import PostureError, RigbridgeError
from rigbridge.formats.calibration_xml import load_calibration
from rigbridge.model import Body
from rigbridge.net.session import DEFAULT_ENDPOINT  # no Zenoh import: that waits for a session
from rigbridge.rig import Rig
from rigbridge.rig.rig import DEFAULT_RATE_HZ, STOP_POLICIES
from rigbridge.servo.bus import open_bus

BUS_HELP = ("/dev/ttyUSB0, COM3, socket://host:port, a pty path, sim:knee / sim:arm / sim:RIG.toml, or "
            "zenoh:LAB/RIG (a rig served by rigbridge serve)")
REMOTE = "zenoh:"


def add_rig_options(p: argparse.ArgumentParser, *,
                    bus_default: str = "the bundled VIRTUAL rig of a bundled body, sim:knee or sim:arm",
                    zenoh: bool = True) -> None:
    p.add_argument("--bus", default=None, metavar="SPEC", help=f"{BUS_HELP} (default: {bus_default})")
    p.add_argument("--baud", type=int, default=None, help="baud rate (default 57600, or the virtual rig's)")
    p.add_argument("--calibration", metavar="FILE", default=None,
                   help="calibration file (default: the bundled one, on the bundled virtual rig only)")
    p.add_argument("--rate", type=positive_float, default=DEFAULT_RATE_HZ, metavar="HZ",
                   help=f"control ticks per second (default {DEFAULT_RATE_HZ:g})")
    p.add_argument("--strict", action="store_true",
                   help="refuse a command outside the effective limits (LimitError) instead of clamping it")
    p.add_argument("--stop", choices=STOP_POLICIES, default="hold",
                   help="what the servos do when the run stops or fails: hold their position (default) or go limp")
    p.add_argument("--max-velocity", action="append", default=[], metavar="DOF=PER_S",
                   help="override a Dof's velocity limit (deg/s or mm/s); repeat for several")
    if zenoh:
        add_zenoh_options(p)


def is_remote(args: argparse.Namespace) -> bool:
    """``--bus zenoh:LAB/RIG``: the rig is served elsewhere (its host has the guard)."""
    return bool(args.bus) and str(args.bus).startswith(REMOTE)


def add_zenoh_options(p: argparse.ArgumentParser, *, listen: bool = False) -> None:
    prefix = "" if listen else "zenoh-"
    if listen:
        p.add_argument("--listen", action="append", default=[], metavar="ENDPOINT",
                       help=f"Zenoh endpoint to listen on (default {DEFAULT_ENDPOINT}; :0 picks a free port)")
    p.add_argument(f"--{prefix}connect", dest="zenoh_connect", action="append", default=[], metavar="ENDPOINT",
                   help="Zenoh endpoint to connect to" + ("" if listen else f" (default {DEFAULT_ENDPOINT})"))
    p.add_argument("--zenoh-config", metavar="FILE.json5", default=None,
                   help="a Zenoh configuration (TLS, access control, scouting): replaces the defaults")


def finite_float(text: str) -> float:
    """A number that is one (not nan, not infinite)."""
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"{text!r} is not a finite number")
    return value


def positive_float(text: str) -> float:
    """A rate, a speed, a time: a number above 0 that is finite (an infinite rate has no period)."""
    value = finite_float(text)
    if not value > 0:
        raise argparse.ArgumentTypeError(f"{text!r} is not a positive number")
    return value


def positive_int(text: str) -> int:
    """A baud rate, a count: a whole number above 0."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a whole number") from None
    if value <= 0:
        raise argparse.ArgumentTypeError(f"{text!r} is not a positive number")
    return value


def parse_limits(items: list[str], body: Body) -> dict[str, float]:
    limits = {}
    for text in items:
        name, _, number = text.partition("=")
        body.dof_index(name)  # an unknown Dof is a PostureError naming the Dofs there are
        try:
            limits[name] = positive_float(number)
        except argparse.ArgumentTypeError:
            raise PostureError(f"--max-velocity {text!r}: write DOF=DEG_PER_S with a positive finite number") from None
    return limits


def rig_sources(args: argparse.Namespace, body: Body) -> tuple[str, str, bool]:
    """(bus spec, calibration path, whether the rig is virtual), defaults said loudly."""
    bundled = data.calibration_for(body.name)
    spec = args.bus
    if spec is None:
        if bundled is None:
            raise RigbridgeError(f"body {body.name!r} has no bundled virtual rig: give --bus and --calibration")
        spec = f"sim:{body.name}"
        print(f"rigbridge: no --bus given: using {spec}, the bundled VIRTUAL {body.name} rig", file=sys.stderr)
    calibration = args.calibration
    if calibration is None:
        if spec != f"sim:{body.name}" or bundled is None:
            raise RigbridgeError(f"--bus {spec}: give --calibration FILE (rigbridge calibrate writes one)")
        calibration = str(bundled)
    return spec, calibration, spec.startswith("sim:")


@contextlib.contextmanager
def open_rig(args: argparse.Namespace, body: Body, *, torque: bool = True) -> Iterator[Rig]:
    """A rig for the command line: opened, torque on (the user asked for motion), closed after."""
    spec, calibration_path, _ = rig_sources(args, body)
    calibration = load_calibration(calibration_path, body)
    limits = parse_limits(args.max_velocity, body)
    with open_bus(spec, baud=args.baud) as bus:  # SIGTERM is Ctrl-C for every command (rigbridge.cli.main)
        rig = Rig.open(body, calibration, bus, rate_hz=args.rate, strict=args.strict, stop_policy=args.stop,
                       torque=torque, velocity_limits=limits, calibration_source=calibration_path)
        for note in rig.notes:
            print(f"rigbridge: {note}", file=sys.stderr)
        rig_key = f"{spec} at {bus.baud} baud, servos {', '.join(map(str, rig.ids))}"
        for advice in rig.advice:
            if first_time(rig_key, advice):
                print(f"rigbridge: {advice} (said once for this rig)", file=sys.stderr)
        try:
            yield rig
        finally:
            rig.close()
