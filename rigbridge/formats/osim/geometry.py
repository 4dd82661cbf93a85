"""Frames between OpenSim (metres, radians, 4x4 matrices) and rigbridge placements (mm, degrees)."""

from __future__ import annotations

import math

import numpy as np

from rigbridge.model import transforms

MM_PER_M = 1000.0
DEG_PER_RAD = 180.0 / math.pi


def xyz_degrees(rotation: np.ndarray) -> tuple[float, float, float]:
    """Body-fixed x-y-z angles (degrees) of a rotation: R = Rx(a) . Ry(b) . Rz(c).

    b comes from atan2, not asin, so that it stays exact near 90 degrees (Rajagopal's hand frame
    sits 0.0003 degrees from it); only at the lock itself is a + c all there is to know.
    """
    cos_b = math.hypot(rotation[1, 2], rotation[2, 2])
    b = math.atan2(rotation[0, 2], cos_b)
    if cos_b > 1e-12:
        a = math.atan2(-rotation[1, 2], rotation[2, 2])
        c = math.atan2(-rotation[0, 1], rotation[0, 0])
    else:  # gimbal lock: put it all in a
        a, c = math.atan2(rotation[2, 1], rotation[1, 1]), 0.0
    return _clean(math.degrees(a)), _clean(math.degrees(b)), _clean(math.degrees(c))


def _clean(value: float) -> float:
    """Drop round-off dust (1e-15 of a degree) so that files read as they mean."""
    return 0.0 if abs(value) < 1e-12 else value


def placement_mm(m: np.ndarray) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
    """A 4x4 in metres -> (translation_mm, rotation_deg) of a rigbridge placement."""
    x, y, z = (_clean(float(v)) for v in m[:3, 3] * MM_PER_M)
    return (x, y, z), xyz_degrees(m[:3, :3])


def rotation(direction, angle_rad: float) -> np.ndarray:
    """4x4 rotation about the unit vector of ``direction`` (OpenSim normalises its axes)."""
    return transforms.rotation(unit(direction), angle_rad)


def translation(offset) -> np.ndarray:
    return transforms.translation(np.asarray(offset, dtype=float))


def unit(direction) -> np.ndarray:
    d = np.asarray(direction, dtype=float)
    return d / np.linalg.norm(d)


def along_axis(direction) -> tuple[int, float] | None:
    """(component, sign) when ``direction`` lies along x, y or z; None for an oblique one."""
    d = unit(direction)
    k = int(np.argmax(np.abs(d)))
    return (k, float(np.sign(d[k]))) if abs(abs(d[k]) - 1.0) < 1e-12 else None
