"""Dof: one degree of freedom of a joint, as the paper defines it (section 4.2).

A Dof has an axis, a rest position, minimal and maximal limits, a comfortable range, and a
normalized parameter that maps 0 to the minimum and 1 to the maximum. Rotations are in
degrees, translations in millimetres.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum

import numpy as np

from rigbridge.errors import ModelError
from rigbridge.model import transforms
from rigbridge.model.curves import ArrayLike, Curve3

Vector3 = tuple[float, float, float]


class DofKind(str, Enum):
    ROTATION = "rotation"
    TRANSLATION = "translation"


class CurveInput(str, Enum):
    """What a curve of a Dof reads: its value (degrees or millimetres) or its parameter."""

    VALUE = "value"
    PARAM = "param"


@dataclass(frozen=True)
class SlidingCurve:
    """The path (millimetres) along which a Dof's frame slides as the Dof moves (Figure 5).

    With ``input=PARAM`` the curve reads the Dof's parameter over its static range, so the
    geometry of the joint depends on its angle alone, never on what a Modifier allows.
    """

    path: Curve3
    input: CurveInput = CurveInput.VALUE


@dataclass(frozen=True, init=False)
class Dof:
    """One degree of freedom. ``min``/``max``/``rest``/comfort are degrees or millimetres.

    ``rest`` and the comfort range may be given as None: rest is then 0 clipped into the range,
    the comfort range the whole range. A Dof made holds all three as floats.

    ``translation_mm``/``rotation_deg`` place the Dof's frame relative to the previous Dof of
    its joint (or the joint frame for the first one) before it moves.
    """

    name: str
    kind: DofKind
    axis: Vector3
    min: float
    max: float
    rest: float
    comfort_min: float
    comfort_max: float
    translation_mm: Vector3 = (0.0, 0.0, 0.0)
    rotation_deg: Vector3 = (0.0, 0.0, 0.0)
    sliding: SlidingCurve | None = None
    description: str = ""
    # How fast a rig may move this Dof, in its unit per second (per second squared); None = no
    # limit of its own. The guard spreads a faster command over several control ticks.
    max_velocity_per_s: float | None = None
    max_acceleration_per_s2: float | None = None

    def __init__(self, name: str, kind: DofKind, axis: Vector3, min: float, max: float,
                 rest: float | None = None, comfort_min: float | None = None, comfort_max: float | None = None,
                 translation_mm: Vector3 = (0.0, 0.0, 0.0), rotation_deg: Vector3 = (0.0, 0.0, 0.0),
                 sliding: SlidingCurve | None = None, description: str = "",
                 max_velocity_per_s: float | None = None, max_acceleration_per_s2: float | None = None) -> None:
        # Written out: rest and comfort may be given as None, which a generated __init__ would
        # make their fields' type too. __post_init__ gives a None its default: a Dof holds floats.
        given = {"name": name, "kind": kind, "axis": axis, "min": min, "max": max, "rest": rest,
                 "comfort_min": comfort_min, "comfort_max": comfort_max, "translation_mm": translation_mm,
                 "rotation_deg": rotation_deg, "sliding": sliding, "description": description,
                 "max_velocity_per_s": max_velocity_per_s, "max_acceleration_per_s2": max_acceleration_per_s2}
        for key, value in given.items():
            object.__setattr__(self, key, value)
        self.__post_init__()

    def __post_init__(self) -> None:
        numbers = {"min": self.min, "max": self.max, "rest": self.rest, "comfort_min": self.comfort_min,
                   "comfort_max": self.comfort_max, "max_velocity_per_s": self.max_velocity_per_s,
                   "max_acceleration_per_s2": self.max_acceleration_per_s2}
        for label, number in numbers.items():
            if number is not None and not np.isfinite(number):
                raise ModelError(f"Dof {self.name!r}: {label} must be a finite number, got {number}")
        for label in ("max_velocity_per_s", "max_acceleration_per_s2"):
            limit = numbers[label]
            if limit is not None and not limit > 0:
                raise ModelError(f"Dof {self.name!r}: {label} must be positive, got {limit:g}")
        axis = np.asarray(self.axis, dtype=float)
        if axis.shape != (3,) or not np.all(np.isfinite(axis)):
            raise ModelError(f"Dof {self.name!r}: its axis {tuple(self.axis)} must be three finite numbers")
        length = float(np.linalg.norm(axis))
        if not length > 1e-12:
            raise ModelError(f"Dof {self.name!r}: its axis {tuple(self.axis)} has zero length")
        object.__setattr__(self, "axis", tuple(float(a) for a in axis / length))
        object.__setattr__(self, "kind", DofKind(self.kind))
        if self.min > self.max:
            raise ModelError(f"Dof {self.name!r}: min {self.min:g} is greater than max {self.max:g}")
        rest = self.rest if self.rest is not None else float(np.clip(0.0, self.min, self.max))
        comfort_min = self.min if self.comfort_min is None else self.comfort_min
        comfort_max = self.max if self.comfort_max is None else self.comfort_max
        object.__setattr__(self, "rest", float(rest))
        object.__setattr__(self, "comfort_min", float(comfort_min))
        object.__setattr__(self, "comfort_max", float(comfort_max))
        if not self.min <= rest <= self.max:
            raise ModelError(
                f"Dof {self.name!r}: rest {rest:g} lies outside its range {self.min:g}..{self.max:g}"
            )
        if not self.min <= comfort_min <= comfort_max <= self.max:
            raise ModelError(
                f"Dof {self.name!r}: comfort range {comfort_min:g}..{comfort_max:g} must lie "
                f"inside its range {self.min:g}..{self.max:g}, lowest first"
            )

    @property
    def unit(self) -> str:
        return "deg" if self.kind is DofKind.ROTATION else "mm"

    # The paper's forward-linear mapping (Figure 2): 0 -> lower limit, 1 -> upper limit.
    @staticmethod
    def param_to_value(param: ArrayLike, lower: ArrayLike, upper: ArrayLike) -> ArrayLike:
        return lower + np.asarray(param) * (np.asarray(upper) - lower)

    @staticmethod
    def value_to_param(value: ArrayLike, lower: ArrayLike, upper: ArrayLike) -> ArrayLike:
        span = np.asarray(upper, dtype=float) - lower
        safe = np.where(span > 0, span, 1.0)
        return np.where(span > 0, (np.asarray(value) - lower) / safe, 0.0)

    def static_param(self, value: ArrayLike) -> ArrayLike:
        """Parameter of ``value`` over the static range (what sliding curves read)."""
        return self.value_to_param(value, self.min, self.max)

    def placement(self) -> np.ndarray:
        return transforms.placement(self.translation_mm, self.rotation_deg)

    def motion(self, value: ArrayLike) -> np.ndarray:
        """T(c(s)) . R(axis, angle) or T(c(s)) . T(axis * d), batched over value's shape."""
        value = np.asarray(value, dtype=float)
        if self.kind is DofKind.ROTATION:
            moved = transforms.rotation(self.axis, np.radians(value))
        else:
            moved = transforms.translation(value[..., None] * np.asarray(self.axis))
        if self.sliding is None:
            return moved
        s = value if self.sliding.input is CurveInput.VALUE else self.static_param(value)
        slide = transforms.translation(self.sliding.path(s))
        return slide @ moved

    def lim(self, value: ArrayLike) -> np.ndarray:
        """The Dof's LIM: its static placement times its motion."""
        if not any(self.translation_mm) and not any(self.rotation_deg):
            return self.motion(value)  # no placement: skip a product by the identity
        return self.placement() @ self.motion(value)
