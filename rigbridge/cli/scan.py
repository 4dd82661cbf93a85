"""``rigbridge scan``: which servos answer on a bus, at which baud rates."""

from __future__ import annotations

import argparse
import sys
from dataclasses import dataclass

from rigbridge.cli.busopt import DEFAULT_BUS, add_bus_options, open_from_args
from rigbridge.cli.progress import Progress
from rigbridge.cli.rigopt import positive_int
from rigbridge.errors import BusError
from rigbridge.servo.bus import DEFAULT_BAUD, ServoBus, ServoInfo
from rigbridge.servo.scanner import settable_bauds, standard_bauds

ALL_IDS = range(253)
EXIT_FOUND, EXIT_NONE_FOUND = 0, 1  # 1: the command ran and reports something (rigbridge.cli's convention)

EPILOG = """\
Without --baud or --bauds, every standard Dynamixel rate of the protocol is scanned, each one
the port can be set to (Protocol 2.0: 9600, 57600, 115200, 1M, 2M, 3M, 4M; 4.5M is not a rate
the SDK sets; Protocol 1.0: 9600, 19200, 57600, 115200, 500000, 1M): one broadcast ping per rate
in Protocol 2.0, one ping per id in Protocol 1.0, which has no broadcast ping (--ids makes that
quicker). A socket:// bus carries no baud rate, and a sim: rig file states its own: either is
scanned at its own rate only.

examples:
  rigbridge scan --bus /dev/ttyUSB0                  # every rate, Protocol 2.0
  rigbridge scan --bus /dev/ttyUSB0 --protocol 1.0   # AX-12A, MX/RX with Protocol 1.0 firmware
  rigbridge scan --bus /dev/ttyUSB0 --baud 1000000   # that rate only
  rigbridge scan --bus /dev/ttyUSB0 --ids 1-6        # a few ids: quicker

exit status: 0 servos found; 1 none answered (it says what it tried and what to try next);
2 an error (the port cannot be opened, a malformed --ids).
"""


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "scan", help="find the servos on a bus, at every baud rate",
        description="Find every servo that answers: id, model, firmware, the baud rate it answered at, protocol, "
        "torque and hardware error.",
        epilog=EPILOG, formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    add_bus_options(p)
    p.add_argument("--bauds", type=positive_int, nargs="+", metavar="BPS",
                   help="scan these baud rates (default: --baud only if given, else every standard rate)")
    p.add_argument("--ids", default="0-252", help="ids to look for, e.g. 1-20 (default 0-252)")
    p.set_defaults(run=run)


def parse_ids(text: str) -> range:
    low, _, high = text.partition("-")
    try:
        ids = range(int(low), int(high or low) + 1)
    except ValueError:
        raise BusError(f"--ids {text!r}: write a range such as 1-20") from None
    if not ids or ids.start < 0 or ids.stop > ALL_IDS.stop:
        raise BusError(f"--ids {text!r}: ids run from 0 to 252")
    return ids


@dataclass
class Plan:
    """What a scan tries: ``rates`` in order, ``unsettable`` the standard rates the port cannot
    be set to, ``why`` what chose the rates (for the report)."""

    ids: range
    rates: list[int]
    protocol: float
    unsettable: list[int]
    why: str  # "--baud", "--bauds", "socket", "virtual" (a sim: rig) or "all"


def plan(args: argparse.Namespace, bus: ServoBus) -> Plan:
    ids = parse_ids(args.ids)
    if args.bauds:
        return Plan(ids, list(args.bauds), args.protocol, [], "--bauds")
    if args.baud is not None:
        return Plan(ids, [args.baud], args.protocol, [], "--baud")
    if bus.spec.startswith("socket://"):  # every rate would hear the same answers
        return Plan(ids, [bus.baud], args.protocol, [], "socket")
    if bus.spec.startswith("sim:"):  # a rig file of our own says its rate: a quick look at the demo rig
        return Plan(ids, [bus.baud], args.protocol, [], "virtual")
    can, cannot = settable_bauds(bus, standard_bauds(int(args.protocol)))
    return Plan(ids, can, args.protocol, cannot, "all")


def run(args: argparse.Namespace) -> int:
    with open_from_args(args) as bus:
        todo = plan(args, bus)
        if todo.why == "socket":
            print(f"rigbridge: {bus.spec} carries no baud rate: scanning at {bus.baud} baud only", file=sys.stderr)
        elif todo.why == "virtual":
            print(f"rigbridge: {bus.spec} is a virtual rig at {bus.baud} baud: scanning at that rate only "
                  "(--bauds R1 R2 ... to try others)", file=sys.stderr)
        progress = Progress(f"scanning {len(todo.rates)} baud rate{'s' if len(todo.rates) != 1 else ''}, "
                            f"Protocol {todo.protocol:.1f}")
        found = bus.scan(todo.ids, todo.rates, progress)
        if not found:
            print(f"0 servos found on {bus.spec}")
            print(nothing_found(args, bus.spec, todo), file=sys.stderr)
            return EXIT_NONE_FOUND
        print_table(bus, found)
        print(f"{len(found)} servo{'s' if len(found) != 1 else ''} found on {bus.spec}")
        advice = rate_advice(found, todo)
        if advice:
            print(advice)
    return EXIT_FOUND


def print_table(bus: ServoBus, found: list[ServoInfo]) -> None:
    print(f"{'id':>3}  {'model':<16} {'firmware':>8} {'baud':>8} {'protocol':>8}  {'torque':<6} hardware error")
    for info in found:
        bus.set_baud(info.baud)
        try:
            torque = "on" if bus.read("Torque Enable", info.id) else "off"
            errors = ", ".join(bus.hardware_error(info.id)) or "none"
        except BusError as e:
            torque, errors = "?", f"({e})"
        print(f"{info.id:>3}  {info.model:<16} {info.firmware:>8} {info.baud:>8} {info.protocol:>8.1f}  "
              f"{torque:<6} {errors}")


def rate_advice(found: list[ServoInfo], todo: Plan) -> str | None:
    """What the rates found mean for the next commands (None: nothing to add)."""
    rates = sorted({info.baud for info in found})
    if len(rates) > 1:
        return (f"these servos answer at different baud rates ({', '.join(map(str, rates))}): a rig's servos share "
                "one; set each one's \"Baud Rate\" with rigbridge servo write (docs/connecting-a-real-rig.md)")
    options = (f" --baud {rates[0]}" if rates[0] != DEFAULT_BAUD else "") + protocol_option(todo.protocol)
    if todo.why == "all" and options:
        return f"give the other commands{options}"
    return None


def nothing_found(args: argparse.Namespace, spec: str, todo: Plan) -> str:
    """What the scan tried and what to try next, one suggestion a line."""
    again = f"rigbridge scan --bus {args.bus or DEFAULT_BUS}"
    ids_option = f" --ids {args.ids}" if todo.ids != ALL_IDS else ""
    lines = [f"rigbridge: no servo answered on {spec}: tried {describe_ids(todo.ids)} at "
             f"{describe_rates(todo.rates)} in Protocol {todo.protocol:.1f}"
             + (f" ({describe_rates(todo.unsettable)}: the port cannot be set to "
                f"{'it' if len(todo.unsettable) == 1 else 'them'})" if todo.unsettable else ""),
             "try:"]
    if todo.why in ("--baud", "--bauds"):
        lines.append(f"  {again}{protocol_option(todo.protocol)}{ids_option}     # every standard rate "
                     f"(without {todo.why})")
    other = 1.0 if todo.protocol == 2.0 else 2.0
    lines.append(f"  {again}{protocol_option(other)}{ids_option}     # "
                 + ("AX-12A, and MX or RX servos with Protocol 1.0 firmware" if other == 1.0 else
                    "X series, XL-320, MX with Protocol 2.0 firmware"))
    if todo.ids != ALL_IDS:
        lines.append(f"  {again}{protocol_option(todo.protocol)}     # without --ids: every id (0-252), not only "
                     f"{describe_ids(todo.ids)}")
    lines += ["  the power: the servos' own supply switched on (USB does not power them); a servo's LED blinks "
              "once at power-up",
              "  the adapter and cable: the adapter's connector that matches the servos (TTL 3-pin or RS-485 4-pin), "
              "the cable seated at both ends, the right --bus (ls /dev/serial/by-id/)"]
    return "\n".join(lines)


def protocol_option(protocol: float) -> str:
    return " --protocol 1.0" if protocol == 1.0 else ""


def describe_ids(ids: range) -> str:
    return f"id {ids.start}" if len(ids) == 1 else f"ids {ids.start}-{ids[-1]}"


def describe_rates(rates: list[int]) -> str:
    words = [str(rate) for rate in rates]
    text = words[0] if len(words) == 1 else ", ".join(words[:-1]) + " and " + words[-1]
    return f"{text} baud"
