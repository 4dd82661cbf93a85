"""OpenSim names as rigbridge names (letters, digits, _ and -, not starting with a digit)."""

from __future__ import annotations

import re

NAME = re.compile(r"[A-Za-z_][A-Za-z0-9_\-]*")


def rigbridge_name(name: str) -> str:
    """"walker knee.r" -> "walker_knee_r", "3d" -> "_3d"; a rigbridge name stays as it is."""
    safe = re.sub(r"[^A-Za-z0-9_\-]", "_", name)
    return safe if NAME.fullmatch(safe) else f"_{safe}"


def dof_key(joint: str, dof: str) -> str:
    """"joint.dof" of an OpenSim joint and coordinate (or axis), as the body names them."""
    return f"{rigbridge_name(joint)}.{rigbridge_name(dof)}"
