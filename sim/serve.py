"""Serving a virtual bus for other programs (the ``rigbridge sim serve`` command).

Prints where it listens first, on a line of its own (a pty path such as /dev/pts/5, or
host:port), so a script can read one line and connect; then what is on the bus. Runs until
Ctrl-C or SIGTERM.

While it runs, lines on stdin move joints by hand (``HandConsole``): ``move 1 +200``, ``move 1
=3000``, ``where``, ``help``, each answered on stdout. A servo with torque on is not moved (it
holds against a hand). stdin that is not a terminal, ends (/dev/null) or is closed only means
no commands: the bus is served all the same.
"""

from __future__ import annotations

import argparse
import errno
import os
import select
import signal
import sys
import threading
from typing import TextIO

from rigbridge.firmware_profiles import UnknownModelError, load_profile
from rigbridge.sim.bus import VirtualBus
from rigbridge.sim.rig import RigFileError, load_rig
from rigbridge.sim.servo import DRIVE_REVERSE, VirtualServo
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
            if any(s.id == number and s.profile.protocol == profile.protocol for s in bus.servos):
                # Both would answer every packet to that id at once: a collision no client can read.
                raise _bad_input(f"--servo {text!r}: a second Protocol {profile.protocol}.0 servo with id {number}")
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
    print("move a joint by hand: type move ID +TICKS, move ID -TICKS or move ID =TICKS; where; help", flush=True)
    # A job put in the background that reads its terminal is stopped by SIGTTIN, and the bus
    # with it: ignored, such a read fails instead (EIO), and the console waits for the foreground.
    ttin = signal.signal(signal.SIGTTIN, signal.SIG_IGN) if hasattr(signal, "SIGTTIN") else None
    console = HandConsole(bus).listen(sys.stdin, sys.stdout, stop)
    try:
        while not stop.wait(0.2):
            pass
    except KeyboardInterrupt:
        pass
    finally:
        stop.set()
        if console is not None:
            console.join(timeout=1)
        if ttin is not None:
            signal.signal(signal.SIGTTIN, ttin)
        signal.signal(signal.SIGTERM, previous)
        server.close()
    return 0


HAND_HELP = """\
move ID +N    turn servo ID's joint by hand N ticks on (ticks as its Present Position counts them)
move ID -N    turn it N ticks back
move ID =N    turn it to N ticks (move ID N too)
where [ID]    every servo's (or servo ID's) Present Position and torque
help          this
A servo with torque on holds its position against a hand: it is not moved (turn its torque off
first, e.g. rigbridge servo torque ID off). A mechanical stop of the rig stops the joint."""
LISTEN_S = 0.2  # how often the console looks at stdin and at the stop event


class HandConsole:
    """Commands that move the virtual joints as a hand moves a real one with torque off.

    ``execute`` answers one line (tests call it directly); ``listen`` reads stdin in a thread.
    """

    def __init__(self, bus: VirtualBus):
        self.bus = bus

    def execute(self, line: str) -> str | None:
        """The reply to one command line (None for a blank line)."""
        words = line.split()
        if not words:
            return None
        command, rest = words[0].lower(), words[1:]
        if command == "help":
            return HAND_HELP
        if command == "where" and len(rest) <= 1:
            return self._where(rest[0] if rest else None)
        if command == "move" and len(rest) == 2:
            return self._move(rest[0], rest[1])
        return f"? {line.strip()!r}: write move ID +N, move ID -N, move ID =N, where [ID] or help"

    def _servo(self, text: str) -> VirtualServo | str:
        """The servo of id ``text``, or what to say when there is none."""
        ids = ", ".join(str(s.id) for s in self.bus.servos)
        try:
            return self.bus.servo(int(text))
        except (ValueError, KeyError):
            return f"no servo {text} on this bus; its servos are {ids}"

    def _where(self, text: str | None) -> str:
        servos = self.bus.servos
        if text is not None:
            found = self._servo(text)
            if isinstance(found, str):
                return found
            servos = [found]
        with self.bus.lock:  # the engine's lock: no exchange sees a servo halfway through this
            return "\n".join(f"servo {s.id} ({s.profile.name}): {_present(s)} ticks, torque "
                             f"{'on' if s.torque_on else 'off'}" for s in servos)

    def _move(self, text: str, amount: str) -> str:
        found = self._servo(text)
        if isinstance(found, str):
            return found
        servo = found
        try:
            ticks = int(amount.lstrip("="))
        except ValueError:
            return f"? move {text} {amount}: write +N or -N (ticks on or back) or =N (to tick N)"
        with self.bus.lock:  # the engine's lock: a reply never sees half a move
            if servo.torque_on:
                return (f"servo {servo.id}: torque is on, so it holds its position against a hand: not moved "
                        f"(turn its torque off first: rigbridge servo torque {servo.id} off)")
            before = _present(servo)
            asked = ticks if amount.startswith("=") or amount[0].isdigit() else before + ticks
            # theta is where the horn is; Present Position counts it backwards in reverse Drive Mode.
            reverse = servo.table.has("Drive Mode") and bool(servo.table.get("Drive Mode") & DRIVE_REVERSE)
            wanted = servo.theta + (before - asked if reverse else asked - before)
            held = min(max(wanted, servo.stops.low), servo.stops.high)
            servo.move_by_hand(held)
            after = _present(servo)
        stopped = f": the rig's mechanical stop holds it there ({asked} asked)" if held != wanted else ""
        return f"servo {servo.id}: {before} -> {after} ticks{stopped}"

    def listen(self, stdin: TextIO | None, stdout: TextIO, stop: threading.Event) -> threading.Thread | None:
        """Answer the lines of ``stdin`` on ``stdout`` until ``stop`` or the input ends, in a thread.
        None (no console, the bus served all the same) when stdin is closed or cannot be waited on."""
        if stdin is None or os.name != "posix":  # select() on a pipe or terminal is POSIX only
            return None
        try:
            fd = stdin.fileno()
            os.fstat(fd)
        except (OSError, ValueError, AttributeError):
            return None  # closed, or not a file at all
        # The fd is read raw, not through sys.stdin: a thread blocked inside sys.stdin's buffer
        # could keep the interpreter from closing it at exit.
        thread = threading.Thread(target=self._read, args=(fd, stdout, stop), name="hand console", daemon=True)
        thread.start()
        return thread

    def _read(self, fd: int, stdout: TextIO, stop: threading.Event) -> None:
        pending = b""
        while not stop.is_set():
            if not _in_foreground(fd):
                stop.wait(LISTEN_S)
                continue
            try:
                ready, _, _ = select.select([fd], [], [], LISTEN_S)
                chunk = os.read(fd, 4096) if ready else None
            except OSError as e:
                if e.errno in (errno.EIO, errno.EINTR, errno.EAGAIN):  # put in the background meanwhile
                    stop.wait(LISTEN_S)
                    continue
                return  # stdin went away: serve on without commands
            if chunk is None:
                continue
            if not chunk:
                return  # the input ended (/dev/null, a closed pipe): serve on without commands
            pending += chunk
            while b"\n" in pending:
                line, pending = pending.split(b"\n", 1)
                reply = self.execute(line.decode("utf-8", errors="replace"))
                if reply is not None:
                    print(reply, file=stdout, flush=True)


def _present(servo: VirtualServo) -> int:
    """Present Position as a client would read it now."""
    servo.refresh()
    return servo.table.get("Present Position")


def _in_foreground(fd: int) -> bool:
    """False for a terminal this process is in the background of (reading it would stop us)."""
    if not os.isatty(fd):
        return True
    try:
        return os.tcgetpgrp(fd) == os.getpgrp()
    except OSError:
        return True  # a terminal that is not ours to be stopped by
