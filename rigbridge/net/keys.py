"""The key expressions of one rig on the network: ``rigbridge/LAB/RIG/...``.

The last part of the two ROS keys is the ROS topic name, so that ``zenoh-bridge-ros2dds`` with
``namespace: /rigbridge/LAB/RIG`` maps them onto ``/joint_states`` and ``/joint_trajectory``.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

from rigbridge.errors import RigbridgeError


class RigNameError(RigbridgeError, ValueError):
    """A rig's name that is not LAB/RIG (a ValueError too, as it was before it had a class)."""


PREFIX = "rigbridge"
EVERY_RIG_ALIVE = f"{PREFIX}/*/*/alive"  # the liveliness tokens of every rig host
_PART = re.compile(r"[A-Za-z0-9_-]+")


@dataclass(frozen=True)
class RigKeys:
    """Every key expression of the rig ``lab/rig``."""

    lab: str
    rig: str

    @classmethod
    def of(cls, name: str) -> RigKeys:
        """``LAB/RIG`` (letters, digits, ``-`` and ``_`` in each part), or RigNameError saying why."""
        parts = name.strip("/").split("/")
        if len(parts) != 2 or not all(_PART.fullmatch(p) for p in parts):
            raise RigNameError(f"a rig's name is LAB/RIG, two parts of letters, digits, - and _ (e.g. lab/knee), "
                             f"not {name!r}")
        return cls(*parts)

    @classmethod
    def from_alive(cls, key: str) -> RigKeys:
        """The rig whose liveliness token is ``key`` (``rigbridge/LAB/RIG/alive``)."""
        parts = str(key).split("/")
        if len(parts) != 4 or parts[0] != PREFIX or parts[3] != "alive":
            raise ValueError(f"not a rig's liveliness token: {key!r}")
        return cls(parts[1], parts[2])

    @property
    def name(self) -> str:
        return f"{self.lab}/{self.rig}"

    @property
    def prefix(self) -> str:
        return f"{PREFIX}/{self.lab}/{self.rig}"

    @property
    def joint_states(self) -> str:
        return f"{self.prefix}/joint_states"

    @property
    def joint_trajectory(self) -> str:
        return f"{self.prefix}/joint_trajectory"

    def cmd(self, command: str) -> str:
        """``cmd/stop``, ``cmd/torque``, ``cmd/hold``, ``cmd/keepalive``."""
        return f"{self.prefix}/cmd/{command}"

    @property
    def commands(self) -> str:
        return f"{self.prefix}/cmd/*"

    @property
    def describe(self) -> str:
        return f"{self.prefix}/describe"

    @property
    def events(self) -> str:
        return f"{self.prefix}/events"

    @property
    def health(self) -> str:
        return f"{self.prefix}/health"

    @property
    def alive(self) -> str:
        return f"{self.prefix}/alive"
