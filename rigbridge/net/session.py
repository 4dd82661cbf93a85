"""Zenoh sessions as rigbridge opens them: explicit endpoints, no multicast scouting.

Zenoh's default configuration scouts by multicast and listens on every interface; a rig must
not. Every session here is a peer with multicast and gossip scouting off, listening and
connecting only where it is told (``tcp/127.0.0.1:7447`` by default for a host). A JSON5 file
(``--zenoh-config``) replaces those defaults wholly: TLS, access control and scouting are then
what the file says (docs/network.md); endpoints given on the command line as well replace the
file's.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from pathlib import Path

from rigbridge.errors import RigbridgeError

DEFAULT_ENDPOINT = "tcp/127.0.0.1:7447"
# What a session takes in one message: past this Zenoh drops it on the link, unseen (its own default
# is 1 GiB); up to it a rig host reads the size and refuses what is over 1 MiB, on events.
MAX_RECEIVED_BYTES = 16 * 1024 * 1024


class NetworkError(RigbridgeError):
    """A Zenoh session could not be opened, or a rig on the network did not answer."""


def _zenoh():  # imported only where the net extra is used
    try:
        import zenoh
    except ImportError as missing:
        raise NetworkError("rigs on the network need the net extra: pip install 'rigbridge[net]'") from missing
    return zenoh


def session_config(*, listen: Sequence[str] = (), connect: Sequence[str] = (), config_file: str | Path | None = None):
    """The Zenoh configuration of a rigbridge session (a ``zenoh.Config``)."""
    zenoh = _zenoh()
    if config_file is not None:
        path = Path(config_file)
        try:
            config = zenoh.Config.from_file(str(path))
        except Exception as error:  # zenoh raises its own error type for a bad file
            raise NetworkError(f"{path}: not a Zenoh configuration: {error}") from None
        for endpoints, key in ((listen, "listen/endpoints"), (connect, "connect/endpoints")):
            if endpoints:  # the command line's replace the file's
                config.insert_json5(key, json.dumps(list(endpoints)))
        config.insert_json5("transport/link/rx/max_message_size", str(MAX_RECEIVED_BYTES))
        return config
    config = zenoh.Config()
    config.insert_json5("mode", json.dumps("peer"))
    config.insert_json5("scouting/multicast/enabled", "false")
    config.insert_json5("scouting/gossip/enabled", "false")
    for endpoints, key in ((listen, "listen/endpoints"), (connect, "connect/endpoints")):
        try:
            config.insert_json5(key, json.dumps(list(endpoints)))
        except Exception:  # zenoh's own error type, its text full of its source paths
            way = "to listen on" if key.startswith("listen") else "to connect to"
            raise NetworkError(f"{', '.join(map(repr, endpoints))} {way}: not a Zenoh endpoint: write "
                               "PROTOCOL/ADDRESS, such as tcp/127.0.0.1:7447") from None
    config.insert_json5("transport/link/rx/max_message_size", str(MAX_RECEIVED_BYTES))
    return config


def listen_endpoints(config) -> list[str]:
    """The endpoints a configuration listens on (what ``rigbridge serve`` prints first)."""
    try:
        return list(json.loads(config.get_json("listen/endpoints")))
    except (ValueError, TypeError):  # a file may leave them out, or give them by mode
        return []


def open_session(*, listen: Sequence[str] = (), connect: Sequence[str] = (), config_file: str | Path | None = None):
    """A Zenoh session (``zenoh.Session``) from ``session_config``; a clear NetworkError
    (the endpoint, the reason) when Zenoh refuses, e.g. a port already in use."""
    zenoh = _zenoh()
    config = session_config(listen=listen, connect=connect, config_file=config_file)
    try:
        return zenoh.open(config)
    except Exception as error:
        where = ", ".join([*(f"listen {e}" for e in listen), *(f"connect {e}" for e in connect)]) or str(config_file)
        raise NetworkError(f"could not open a Zenoh session ({where}): {error}") from None
