"""4x4 homogeneous transforms, batched: every function takes arrays of any leading shape.

Angles in these kernels are radians; the rest of the model speaks degrees.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
import numpy.typing as npt


def translation(offset_mm: npt.ArrayLike) -> np.ndarray:
    """T(offset): shape (..., 3) -> (..., 4, 4)."""
    offset_mm = np.asarray(offset_mm, dtype=float)
    out = np.broadcast_to(np.eye(4), (*offset_mm.shape[:-1], 4, 4)).copy()
    out[..., :3, 3] = offset_mm
    return out


def rodrigues(axis: Sequence[float] | np.ndarray, cos: Any, sin: Any) -> tuple[Any, ...]:
    """The nine entries of R(axis, angle), row by row, from the angle's cosine and sine.

    Plain arithmetic, so it takes floats (the one-posture kinematics) or arrays alike.
    """
    x, y, z = axis
    c, s = cos, sin
    t = 1.0 - c
    return (
        c + x * x * t, x * y * t - z * s, x * z * t + y * s,
        y * x * t + z * s, c + y * y * t, y * z * t - x * s,
        z * x * t - y * s, z * y * t + x * s, c + z * z * t,
    )


def rotation(axis: npt.ArrayLike, angle_rad: npt.ArrayLike) -> np.ndarray:
    """R(axis, angle) by Rodrigues' formula: unit axis (3,), angles (...) -> (..., 4, 4)."""
    angle_rad = np.asarray(angle_rad, dtype=float)
    entries = rodrigues(np.asarray(axis, dtype=float), np.cos(angle_rad), np.sin(angle_rad))
    out = np.zeros((*angle_rad.shape, 4, 4))
    for k, entry in enumerate(entries):
        out[..., k // 3, k % 3] = entry
    out[..., 3, 3] = 1.0
    return out


def placement(translation_mm: tuple[float, float, float], rotation_xyz_deg: tuple[float, float, float]) -> np.ndarray:
    """Static frame: translate, then rotate body-fixed about x, y, z (OpenSim's orientation)."""
    m = translation(np.asarray(translation_mm, dtype=float))
    for axis, angle_deg in zip(np.eye(3), rotation_xyz_deg):
        if angle_deg:
            m = m @ rotation(axis, np.radians(angle_deg))
    return m
