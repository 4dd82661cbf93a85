"""``rigbridge servo read|write|reboot|torque``: one register or action of one servo."""

from __future__ import annotations

import argparse

from rigbridge.cli.busopt import add_bus_options, open_from_args


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("servo", help="read or write one register of one servo",
                       description="Read or write one control-table item of one servo, by the name its "
                       "firmware profile gives it (e.g. \"Present Position\"), or reboot it or turn its "
                       "torque on or off.")
    actions = p.add_subparsers(dest="action", metavar="ACTION", required=True)

    read = actions.add_parser("read", help="read one item", description="Read one item, decoded (signed values "
                              "as numbers); --physical gives it in its physical unit.")
    add_bus_options(read)
    read.add_argument("id", type=int)
    read.add_argument("item", help='item name, e.g. "Present Position"')
    read.add_argument("--physical", action="store_true", help="in the item's physical unit (degrees, rev/min, ...)")
    read.set_defaults(run=run_read)

    write = actions.add_parser("write", help="write one item", description="Write one item. EEPROM items need "
                               "torque off; the servo's refusal is reported as it comes.")
    add_bus_options(write)
    write.add_argument("id", type=int)
    write.add_argument("item")
    write.add_argument("value", type=float)
    write.add_argument("--physical", action="store_true", help="the value is in the item's physical unit")
    write.set_defaults(run=run_write)

    reboot = actions.add_parser("reboot", help="reboot a servo (clears a shutdown; torque stays off)")
    add_bus_options(reboot)
    reboot.add_argument("id", type=int)
    reboot.set_defaults(run=run_reboot)

    torque = actions.add_parser("torque", help="turn torque on or off")
    add_bus_options(torque)
    torque.add_argument("id", type=int)
    torque.add_argument("state", choices=("on", "off"))
    torque.set_defaults(run=run_torque)


def run_read(args: argparse.Namespace) -> int:
    with open_from_args(args) as bus:
        value = bus.read(args.item, args.id, physical=args.physical)
        unit = bus.item(args.item, args.id).physical_unit if args.physical else ""
        print(f"{value:g} {unit}".rstrip() if isinstance(value, float) else value)
    return 0


def run_write(args: argparse.Namespace) -> int:
    with open_from_args(args) as bus:
        bus.write(args.item, args.id, args.value, physical=args.physical)  # a fraction of a raw value is refused
        print(f"servo {args.id}: {args.item} = {args.value:g}")
    return 0


def run_reboot(args: argparse.Namespace) -> int:
    with open_from_args(args) as bus:
        bus.reboot(args.id)
        print(f"servo {args.id} rebooted; torque is off")
    return 0


def run_torque(args: argparse.Namespace) -> int:
    with open_from_args(args) as bus:
        bus.torque(args.id, args.state == "on")
        print(f"servo {args.id}: torque {args.state}")
    return 0
