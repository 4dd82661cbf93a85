"""Serving a virtual bus for other programs (the ``rigbridge sim serve`` command).

Prints where it listens first, on a line of its own (a pty path such as /dev/pts/5, or
host:port), so a script can read one line and connect; then what is on the bus. Runs until
Ctrl-C or SIGTERM.
"""

from __future__ import annotations

import argparse
import signal
import sys
import threading

from rigbridge.firmware_profiles import UnknownModelError, load_profile
from rigbridge.sim.bus import VirtualBus
from rigbridge.sim.rig import RigFileError, load_rig
from rigbridge.sim.servo import VirtualServo
from rigbridge.sim.transports.pty import PtyServer
from rigbridge.sim.transports.tcp import TcpServer


def _bad_input(message: str) -> SystemExit:
    """One line on stderr and exit status 2, as every rigbridge command does for bad input."""
    print(f"rigbridge sim serve: error: {message}", file=sys.stderr)
    return SystemExit(2)


def build_bus(args: argparse.Namespace) -> VirtualBus:
    if args.servo and args.rig:
        raise _bad_input("give --rig or --servo, not both")
    if not args.servo:
        return load_rig(args.rig or "knee").build(wire_timing=args.wire_timing)
    bus = VirtualBus(wire_timing=args.wire_timing)
    for text in args.servo:
        model, _, ids = text.partition(":")
        try:
            profile = load_profile(model)
            numbers = [int(i) for i in ids.split(",") if i]
        except (UnknownModelError, ValueError) as e:
            raise _bad_input(f"--servo {text!r}: {e}") from None
        if not numbers:
            raise _bad_input(f"--servo {text!r} names no id (write MODEL:1,2)")
        highest = 252 if profile.protocol == 2 else 253
        if any(not 0 <= n <= highest for n in numbers):
            raise _bad_input(f"--servo {text!r}: ids of a Protocol {profile.protocol}.0 servo are 0..{highest}")
        if args.baud is not None and args.baud not in profile.baud_rates.values():
            rates = ", ".join(str(rate) for rate in sorted(profile.baud_rates.values()))
            raise _bad_input(f"--baud {args.baud}: {profile.name} talks at {rates}")
        for number in numbers:
            bus.add(VirtualServo(profile, number, bus.clock, baud_bps=args.baud))
    return bus


def tcp_address(text: str) -> tuple[str, int]:
    host, _, port = text.rpartition(":")
    try:
        number = int(port or 0)
    except ValueError:
        number = -1
    if not 0 <= number <= 65535:
        raise _bad_input(f"--tcp {text!r}: write HOST:PORT, e.g. 127.0.0.1:0")
    return host or "127.0.0.1", number


def serve(args: argparse.Namespace) -> int:
    try:
        bus = build_bus(args)
    except RigFileError as e:
        print(f"rigbridge: error: {e}", file=sys.stderr)
        return 2
    address = tcp_address(args.tcp) if args.tcp else None
    server: TcpServer | PtyServer
    try:
        if address:
            server = TcpServer(bus, *address)
            where = f"{server.host}:{server.port}"
        else:
            server = PtyServer(bus)
            where = server.path
    except OSError as e:
        print(f"rigbridge: error: cannot serve on {args.tcp or 'a new pty'}: {e.strerror or e}", file=sys.stderr)
        return 2
    stop = threading.Event()
    previous = signal.signal(signal.SIGTERM, lambda *_: stop.set())  # before a client can know we are up
    print(where, flush=True)
    for servo in bus.servos:
        print(f"  id {servo.id:3}  {servo.profile.name:<14} protocol {servo.profile.protocol}  "
              f"{servo.baud_bps} baud", flush=True)
    print(f"virtual bus ready{' with wire timing' if bus.wire_timing else ''}; Ctrl-C to stop", flush=True)
    try:
        while not stop.wait(0.2):
            pass
    except KeyboardInterrupt:
        pass
    finally:
        signal.signal(signal.SIGTERM, previous)
        server.close()
    return 0
