"""The ``rigbridge`` command: one sub-command a module, all sharing one error policy.

Exit status: 0 success; 1 the command ran but found something to report (a posture outside
its limits); 2 bad input (a broken file, an unknown Dof, a malformed argument); 130 stopped by
Ctrl-C or SIGTERM.
"""

from __future__ import annotations

import argparse
import contextlib
import signal
import sys
import warnings
from collections.abc import Iterator, Sequence

from rigbridge import __version__
from rigbridge.cli import (
    calibrate,
    chart,
    demo,
    import_motion,
    import_osim,
    play,
    pose,
    preview,
    rigs,
    scan,
    serve,
    servo,
    sim,
    validate,
)
from rigbridge.errors import RigbridgeError, RigbridgeWarning

COMMANDS = (validate, pose, play, demo, preview, scan, servo, sim, calibrate, import_osim, import_motion, serve, rigs,
            chart)

EXIT_OK, EXIT_REPORTED, EXIT_BAD_INPUT, EXIT_INTERRUPTED = 0, 1, 2, 130
_python_showwarning = warnings.showwarning


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="rigbridge",
        description="Drive servo rigs from an anatomy-based joint model (Maciel, Nedel & Freitas).",
    )
    parser.add_argument("--version", action="version", version=f"rigbridge {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for command in COMMANDS:
        command.register(sub)
    return parser


def show_warning(message, category, filename, lineno, file=None, line=None) -> None:
    """rigbridge's own warnings as one line a user reads, not a Python source location."""
    if issubclass(category, RigbridgeWarning):
        print(f"rigbridge: warning: {message}", file=file or sys.stderr)
    else:
        _python_showwarning(message, category, filename, lineno, file, line)


@contextlib.contextmanager
def sigterm_as_interrupt() -> Iterator[None]:
    """SIGTERM raises KeyboardInterrupt in the main thread, so it stops a command (a rig, a file being
    written) like Ctrl-C."""
    def interrupt(_signum: int, _frame: object) -> None:
        raise KeyboardInterrupt

    try:
        previous = signal.signal(signal.SIGTERM, interrupt)
    except ValueError:  # not the main thread: leave signals alone
        yield
        return
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


def main(argv: Sequence[str] | None = None) -> int:
    warnings.showwarning = show_warning
    args = build_parser().parse_args(argv)
    try:
        # SIGTERM stops any command as Ctrl-C does: a file being written is left as it was (the
        # temporary beside it removed), a rig stops by its policy.
        with sigterm_as_interrupt():
            return args.run(args)
    except RigbridgeError as e:
        # One line, so that scripts and editors can take it apart.
        print(f"rigbridge: error: {e}".replace("\n", " "), file=sys.stderr)
        return EXIT_BAD_INPUT
    except BrokenPipeError:  # `rigbridge demo | head`
        return EXIT_OK
    except KeyboardInterrupt:
        print("rigbridge: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED


if __name__ == "__main__":
    sys.exit(main())
