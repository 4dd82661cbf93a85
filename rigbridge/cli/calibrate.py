"""``rigbridge calibrate BODY -o FILE``: measure a rig's calibration by moving its joints by hand.

The work is rigbridge.calibration.procedure's; this module only talks to the person: it
names each point, shows the servo's position live while they move the joint, and waits for
Enter. Each reading is checked as it is taken; a wrong one (the joint did not move, moved the
other way) is said and the point asked for again. The file is written last, so Ctrl-C, q (give
up), the end of the input or any error leaves no file and no old file half-replaced; torque,
turned off at the start, stays off.
"""

from __future__ import annotations

import argparse
import os
import select
import sys
from pathlib import Path
from typing import TextIO

from rigbridge import data
from rigbridge.atomic import check_writable
from rigbridge.calibration.calibration import Calibration, independent_dofs
from rigbridge.calibration.procedure import BadReading, CalibrationProcedure, Reading, Step
from rigbridge.cli.busopt import DEFAULT_BUS, add_bus_options, open_from_args
from rigbridge.cli.progress import Progress
from rigbridge.errors import BusError, CalibrationError, RigbridgeError
from rigbridge.formats import load_body
from rigbridge.model import Body
from rigbridge.servo.bus import ServoBus

EXIT_INTERRUPTED = 130  # 128 + SIGINT, as shells report it
EXIT_GIVEN_UP = 1  # q: the person stopped on purpose; not an error, but nothing was written
GIVE_UP = ("q", "quit")
MAX_TRIES = 20  # per point: input that is refused again and again (a script pressing Enter) ends
REFRESH_S = 0.1  # the live reading, ten times a second
CLEAR_LINE = "\r\033[K"  # back to the line's start, and erase it (ANSI, which every POSIX terminal knows)
DESCRIPTION = """\
Calibrate a rig by hand. With every servo's torque off, move each calibrated Dof to its rest
position, its minimum and its maximum (and --extra-points more) as asked, pressing Enter at
each. A reading that cannot be right (the joint did not move since the last point, or moved
the other way) is said and the point asked for again; q gives up. A Dof whose points lie on a
straight line gets a linear map (direction, ratio, reference); else a measured curve through
its points. The calibration is checked against the body, its range is written into each servo
as its position limits, and FILE is written last."""
EXAMPLE = """\
example: the demonstrator knee on a USB adapter, each servo named by its Dof:
  rigbridge calibrate knee --bus /dev/ttyUSB0 -o my_knee.xml \\
      --servo femur_tibia.flexion=1 --servo femur_tibia.rotation=2 --servo femur_patella.flexion=3

  For each point it prints e.g. "Move femur_tibia.rotation to its minimum (-10 deg), then press Enter",
  shows the servo's position live, and reads it when you press Enter. Then it fits each Dof's map,
  writes position mode, Drive Mode and Min/Max Position Limit into the servos, and saves FILE.
  A reading that cannot be right is refused and the same point asked for again, e.g.
      servo 1 reads 2048 ticks, as at its rest position and minimum (0 deg): the joint did not move
  Typing q (or Ctrl-D, which ends the input) at a prompt gives up: nothing is written.

the arm, servos found by a scan, shoulder rotation moved by nothing:
  rigbridge calibrate arm --bus /dev/ttyUSB0 -o my_arm.xml --passive shoulder.rotation --extra-points 2

exit status: 0 written; 1 given up with q; 2 an error or the input ended (one line naming the servo
or Dof; no file written); 130 Ctrl-C (no file written). Torque is off from the start to the end:
nothing is ever moved by rigbridge.
"""


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "calibrate", help="measure a rig's calibration by moving its joints by hand",
        description=DESCRIPTION,
        epilog=EXAMPLE, formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    bundled = ", ".join(data.BODIES)
    p.add_argument("body", metavar="BODY", help=f"body XML file, or a bundled body ({bundled})")
    add_bus_options(p)
    p.add_argument("-o", "--output", required=True, metavar="FILE",
                   help="the calibration file to write (replaced atomically, only once everything worked)")
    p.add_argument("--servo", action="append", default=[], metavar="DOF=ID", type=servo_pair,
                   help="the servo of a Dof, e.g. femur_tibia.flexion=1; repeat for each. Without any, the body's "
                   "independent Dofs (in body order, --passive ones left out) get the ids a scan finds (in id "
                   "order). Dofs a Coupling drives are calibrated only when named here")
    p.add_argument("--passive", action="append", default=[], metavar="DOF",
                   help="a Dof moved by nothing (no servo), e.g. shoulder.rotation; repeat for each")
    p.add_argument("--extra-points", type=int, default=0, metavar="N",
                   help="also measure N evenly spaced points inside each range (default 0): they show a "
                   "non-linear linkage, which is then mapped as a measured curve")
    p.set_defaults(run=run)


def servo_pair(text: str) -> tuple[str, int]:
    dof, sep, sid = text.partition("=")
    if not sep or not dof.strip() or not sid.strip().isdigit():
        raise argparse.ArgumentTypeError(f"{text!r}: write DOF=ID, e.g. femur_tibia.flexion=1")
    return dof.strip(), int(sid)


def run(args: argparse.Namespace) -> int:
    body = load_body(data.resolve(args.body))
    output = check_writable(args.output)  # found out now, not after the person has moved every joint
    servos = named_servos(args.servo)
    started = False
    with open_from_args(args) as bus:
        try:
            if not servos:
                servos = assign_by_scan(body, bus, args.passive)
            procedure = CalibrationProcedure(body, bus, servos, args.passive, args.extra_points,
                                             bus_label=args.bus or DEFAULT_BUS)
            announce(procedure, output)
            started = True
            session(procedure, output, sys.stdin, sys.stdout)
        except KeyboardInterrupt:
            torque = "; torque is off on every servo" if started else ""
            print(f"\nrigbridge: calibration aborted: {output} was not written{torque}", file=sys.stderr)
            return EXIT_INTERRUPTED
        except GaveUp:
            print(f"rigbridge: calibration given up: {output} was not written; torque is off on every servo",
                  file=sys.stderr)
            return EXIT_GIVEN_UP
    return 0


class GaveUp(Exception):
    """The person typed q at a prompt."""


def named_servos(pairs: list[tuple[str, int]]) -> dict[str, int]:
    servos: dict[str, int] = {}
    for dof, sid in pairs:
        if dof in servos:
            raise CalibrationError(f"--servo names Dof {dof!r} twice ({servos[dof]} and {sid})", sid, dof)
        servos[dof] = sid
    return servos


def assign_by_scan(body: Body, bus: ServoBus, passive: list[str]) -> dict[str, int]:
    """The independent Dofs, in body order, get the servos that answer, in id order."""
    wanted = [n for n in independent_dofs(body) if n not in passive]
    ids = sorted(info.id for info in bus.scan(range(253), progress=Progress("scanning")))
    if not ids:
        raise BusError(f"no servo answers on {bus.spec} at {bus.baud} baud: check power, cable and --baud")
    if len(ids) < len(wanted):
        raise CalibrationError(
            f"the scan found {len(ids)} servo{'s' if len(ids) != 1 else ''} ({', '.join(map(str, ids))}) for "
            f"{len(wanted)} independent Dofs ({', '.join(wanted)}): Dof {wanted[len(ids)]!r} has none; name each "
            "Dof's servo with --servo DOF=ID, or declare the Dofs moved by nothing with --passive DOF",
            dof=wanted[len(ids)])
    servos = dict(zip(wanted, ids))
    print("No --servo given: the independent Dofs, in body order, get the servos the scan found, in id order:")
    for dof, sid in servos.items():
        print(f"  {dof} = servo {sid}")
    spare = ids[len(wanted):]
    if spare:
        print(f"  servo{'s' if len(spare) != 1 else ''} {', '.join(map(str, spare))} left out (a Dof a Coupling "
              "drives is calibrated only when named: --servo DOF=ID)")
    return servos


def announce(procedure: CalibrationProcedure, output: Path) -> None:
    steps = procedure.steps()
    print(f"Calibrating body {procedure.body.name!r} on {procedure.bus.spec}: {len(procedure.servos)} servo"
          f"{'s' if len(procedure.servos) != 1 else ''}, {len(steps)} points; {output} is written at the end "
          "(Ctrl-C or q aborts and writes nothing).")
    for dof, sid in procedure.servos.items():
        print(f"  {dof:<28} servo {sid}")
    for dof in procedure.passive:
        print(f"  {dof:<28} passive (moved by nothing)")


def session(procedure: CalibrationProcedure, output: Path, stdin: TextIO, stdout: TextIO) -> Calibration:
    """Talk the person through every point, then fit, set the servos up and save."""
    procedure.start()
    ids = ", ".join(str(sid) for sid in procedure.servos.values())
    print(f"Torque is off on servo{'s' if len(procedure.servos) != 1 else ''} {ids}: move the joints by hand.",
          file=stdout)
    steps = procedure.steps()
    for number, step in enumerate(steps, 1):
        print(f"[{number}/{len(steps)}] {step.instruction}", file=stdout)
        print(f"      captured {show(take(procedure, step, f'[{number}/{len(steps)}]', stdin, stdout), step)}",
              file=stdout)
    calibration = procedure.fit()
    procedure.apply()
    for note in procedure.notes:
        print(f"note: {note}", file=stdout)
    procedure.save(output)
    summary(calibration, stdout)
    print(f"wrote {output}", file=stdout)
    return calibration


def take(procedure: CalibrationProcedure, step: Step, number: str, stdin: TextIO, stdout: TextIO) -> Reading:
    """The step's reading, once it passes the checks: a refused one is said, and the same point
    asked for again (at most MAX_TRIES times), so a mistake costs one point, not the whole run."""
    for _ in range(MAX_TRIES):
        wait_for_enter(procedure, step, stdin, stdout)
        try:
            return procedure.capture(step, checked=True)
        except BadReading as refused:
            print(f"      {refused}", file=stdout)
            print(f"{number} {step.instruction} (q gives up)", file=stdout)
    raise RigbridgeError(f"{step.dof}: {MAX_TRIES} readings at {step.target} refused in a row: nothing was written")


def wait_for_enter(procedure: CalibrationProcedure, step: Step, stdin: TextIO, stdout: TextIO) -> None:
    """Until Enter: on a terminal the reading is refreshed in place; else it is shown once.
    q gives up (GaveUp); the end of the input is an error."""
    if _is_terminal(stdin):
        while True:
            stdout.write(f"\r      now: {show(procedure.reading(step), step)}    ")
            stdout.flush()
            ready, _, _ = select.select([stdin], [], [], REFRESH_S)
            if ready:
                break
        stdout.write(CLEAR_LINE)  # the echoed Enter began a new line: a refresh may have raced onto it
    else:
        print(f"      now: {show(procedure.reading(step), step)}", file=stdout)
    stdout.flush()  # a prompt on a pipe is read by a program waiting for it before it answers
    line = stdin.readline()
    if not line:
        raise RigbridgeError(f"the input ended before {step.dof} was at {step.target}: nothing was written")
    if line.strip().lower() in GIVE_UP:
        raise GaveUp


def _is_terminal(stream: TextIO) -> bool:
    """select() on stdin works on POSIX terminals only."""
    isatty = getattr(stream, "isatty", None)
    return os.name == "posix" and callable(isatty) and bool(isatty())


def show(reading: Reading, step: Step) -> str:
    value = f" (about {reading.value:.1f} {step.unit})" if reading.value is not None else ""
    return f"servo {reading.servo_id} at {reading.ticks} ticks{value}"


def summary(calibration: Calibration, stdout: TextIO) -> None:
    print(f"{'Dof':<28} {'servo':>5} {'direction':>9}  {'ratio':<12} range (ticks)", file=stdout)
    for servo in calibration.servos:
        ratio = f"curve ({len(servo.points)} pts)" if servo.is_curve else f"{servo.ratio:g}"
        low, high = servo.range_ticks
        print(f"{servo.dof:<28} {servo.servo_id:>5} {servo.direction:>+9d}  {ratio:<12} {low:g}..{high:g}",
              file=stdout)
    for dof in calibration.passive:
        print(f"{dof:<28} {'-':>5} {'-':>9}  {'passive':<12} -", file=stdout)
