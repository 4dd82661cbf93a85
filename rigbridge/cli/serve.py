"""``rigbridge serve BODY --bus SPEC --name LAB/RIG``: a rig on the network (Eclipse Zenoh)."""

from __future__ import annotations

import argparse
import signal
import socket
import sys
from collections.abc import Iterator
from contextlib import contextmanager

from rigbridge import data
from rigbridge.cli.bodyopt import add_body
from rigbridge.cli.rigopt import add_rig_options, add_zenoh_options, open_rig, positive_float
from rigbridge.formats import load_body
from rigbridge.net.session import DEFAULT_ENDPOINT

EPILOG = """\
examples:
  rigbridge serve knee --bus sim:knee --name lab/knee             # the bundled VIRTUAL knee, on loopback
  rigbridge serve knee --bus /dev/ttyUSB0 --calibration knee.cal.xml --name lab/knee --listen tcp/0.0.0.0:7447
  rigbridge serve arm --name lab/arm --listen tcp/127.0.0.1:0      # any free port: the first line says which
  rigbridge serve knee --bus /dev/ttyUSB0 --calibration knee.cal.xml --name lab/knee --zenoh-config host.json5

The host holds the rig, its guard and its calibration, and plays every remote command through
them: nothing remote reaches a servo any other way. Keys under rigbridge/LAB/RIG/: joint_states
(sensor_msgs/JointState, CDR), joint_trajectory (trajectory_msgs/JointTrajectory), cmd/stop,
cmd/torque, cmd/hold, cmd/keepalive (JSON), describe (a query), events, health, alive
(liveliness). Multicast scouting stays off unless a --zenoh-config turns it on. The first line
printed is the endpoint listened on. Ctrl-C or SIGTERM stop the rig per --stop and withdraw it
from the network. docs/network.md has the whole story.
"""


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("serve", help="serve a rig on the network (Eclipse Zenoh), its guard beside it",
                       description="Hold a rig and serve it on the network: remote clients play motions and "
                       "watch the measured posture; every command goes through this host's guard.",
                       epilog=EPILOG, formatter_class=argparse.RawDescriptionHelpFormatter)
    add_body(p)
    add_rig_options(p, zenoh=False)
    p.add_argument("--name", required=True, metavar="LAB/RIG", help="the rig's name on the network, e.g. lab/knee")
    add_zenoh_options(p, listen=True)
    p.add_argument("--state-rate", type=positive_float, default=100.0, metavar="HZ",
                   help="joint_states messages per second (default 100)")
    p.add_argument("--command-timeout", type=positive_float, default=0.5, metavar="S",
                   help="hold when a client that keeps its motion alive goes silent this long (default 0.5)")
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    from rigbridge.net.host import RigHost
    from rigbridge.net.keys import RigKeys
    from rigbridge.net.session import listen_endpoints, open_session, session_config

    keys = RigKeys.of(args.name)  # a bad name is refused before anything opens
    source = data.resolve(args.body)
    body = load_body(source)
    listen = [free_port(e) for e in args.listen]
    if not listen and not args.zenoh_connect and args.zenoh_config is None:
        listen = [DEFAULT_ENDPOINT]
    with open_rig(args, body) as rig:
        session = open_session(listen=listen, connect=args.zenoh_connect, config_file=args.zenoh_config)
        host = RigHost(rig, session, keys.name, body_xml=source.read_text(encoding="utf-8"),
                       state_rate_hz=args.state_rate, command_timeout_s=args.command_timeout)
        listening = listen_endpoints(session_config(listen=listen, connect=args.zenoh_connect,
                                                    config_file=args.zenoh_config))
        print(", ".join(listening) or f"listening nowhere: connected to {', '.join(args.zenoh_connect)}", flush=True)
        print(f"serving {body.name!r} as {keys.name} on {rig.bus.spec} ({len(rig.ids)} servos, guard "
              f"{'strict' if args.strict else 'clamping'}, stop policy {args.stop}); Ctrl-C to stop", flush=True)
        try:
            with _stop_on_signals(host.stop):
                host.serve()
        finally:
            host.close()
            session.close()
    print(f"{keys.name}: stopped ({args.stop})", file=sys.stderr)
    return 0


def free_port(endpoint: str) -> str:
    """``tcp/HOST:0`` with a free port of HOST in place of 0 (Zenoh does not say which it took)."""
    protocol, _, address = endpoint.partition("/")
    host, _, port = address.rpartition(":")
    if port != "0":
        return endpoint
    with socket.socket(socket.AF_INET6 if ":" in host.strip("[]") else socket.AF_INET) as probe:
        probe.bind((host.strip("[]"), 0))
        return f"{protocol}/{host}:{probe.getsockname()[1]}"


@contextmanager
def _stop_on_signals(stop) -> Iterator[None]:
    """SIGINT and SIGTERM ask the host to stop between two ticks (not in the middle of one)."""
    previous = {sig: signal.signal(sig, lambda *_: stop()) for sig in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)
