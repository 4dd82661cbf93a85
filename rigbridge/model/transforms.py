"""4x4 homogeneous transforms, batched: every function takes arrays of any leading shape.

Angles in these kernels are radians; the rest of the model speaks degrees.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt


def translation(offset_mm: npt.ArrayLike) -> np.ndarray:
    """T(offset): shape (..., 3) -> (..., 4, 4)."""
    offset_mm = np.asarray(offset_mm, dtype=float)
    out = np.broadcast_to(np.eye(4), (*offset_mm.shape[:-1], 4, 4)).copy()
    out[..., :3, 3] = offset_mm
    return out


def rotation(axis: npt.ArrayLike, angle_rad: npt.ArrayLike) -> np.ndarray:
    """R(axis, angle) by Rodrigues' formula: unit axis (3,), angles (...) -> (..., 4, 4)."""
    angle_rad = np.asarray(angle_rad, dtype=float)
    x, y, z = np.asarray(axis, dtype=float)
    c, s = np.cos(angle_rad), np.sin(angle_rad)
    t = 1.0 - c
    out = np.zeros((*angle_rad.shape, 4, 4))
    out[..., 0, 0] = c + x * x * t
    out[..., 0, 1] = x * y * t - z * s
    out[..., 0, 2] = x * z * t + y * s
    out[..., 1, 0] = y * x * t + z * s
    out[..., 1, 1] = c + y * y * t
    out[..., 1, 2] = y * z * t - x * s
    out[..., 2, 0] = z * x * t - y * s
    out[..., 2, 1] = z * y * t + x * s
    out[..., 2, 2] = c + z * z * t
    out[..., 3, 3] = 1.0
    return out


def placement(translation_mm: tuple[float, float, float], rotation_xyz_deg: tuple[float, float, float]) -> np.ndarray:
    """Static frame: translate, then rotate body-fixed about x, y, z (OpenSim's orientation)."""
    m = translation(np.asarray(translation_mm, dtype=float))
    for axis, angle_deg in zip(np.eye(3), rotation_xyz_deg):
        if angle_deg:
            m = m @ rotation(axis, np.radians(angle_deg))
    return m
