"""One Dof's servo: which servo, and how the Dof's value turns into the servo's ticks.

A linear map (a gear or a direct drive) is a reference point and a ratio::

    ticks = reference_ticks + direction * ratio * (value - reference_value) / deg_per_tick

``ratio`` is servo degrees per Dof unit (degree or millimetre). A non-linear linkage is a
measured curve instead: several (value, ticks) points, joined by straight lines, so the map
and its inverse are exact at every measured point and monotonic between them.
"""

from __future__ import annotations

import bisect
from collections.abc import Callable
from dataclasses import dataclass
from functools import cached_property
from typing import overload

import numpy as np

# Several Dof values or ticks at once (a list or tuple becomes an array).
Values = np.ndarray | list[float] | tuple[float, ...]


@dataclass(frozen=True)
class ServoMap:
    """How ``dof`` ("joint.dof") is driven by servo ``servo_id`` (a ``model``) on ``bus``.

    ``range_ticks`` is the calibrated travel (low, high): nothing outside it is ever sent.
    ``deg_per_tick`` comes from the model's firmware profile, not from the file.
    """

    dof: str
    servo_id: int
    model: str
    deg_per_tick: float
    range_ticks: tuple[float, float]
    direction: int = 1
    reference_value: float = 0.0
    reference_ticks: float = 2048.0
    ratio: float = 1.0
    points: tuple[tuple[float, float], ...] = ()  # (value, ticks) of a measured curve
    bus: str = ""

    @property
    def is_curve(self) -> bool:
        return bool(self.points)

    @cached_property
    def ticks_per_unit(self) -> float:
        """Signed ticks per Dof unit of the linear map."""
        return self.direction * self.ratio / self.deg_per_tick

    @overload
    def to_ticks(self, value: float) -> float: ...
    @overload
    def to_ticks(self, value: Values) -> np.ndarray: ...

    def to_ticks(self, value: Values | float) -> np.ndarray | float:
        """Ticks (unrounded) for Dof values; a curve extrapolates along its end segments."""
        if isinstance(value, (list, tuple)):
            value = np.asarray(value, dtype=float)
        if not self.points:  # plain arithmetic: a float stays a float (every tick, every servo)
            return self.reference_ticks + (value - self.reference_value) * self.ticks_per_unit
        if not isinstance(value, np.ndarray):  # one value (every tick): plain floats, no numpy
            return _interp_one(float(value), *self._forward_lists)
        values, ticks = self._curve()
        return _interp_extrapolated(np.asarray(value, dtype=float), values, ticks)

    @overload
    def to_value(self, ticks: float) -> float: ...
    @overload
    def to_value(self, ticks: Values) -> np.ndarray: ...

    def to_value(self, ticks: Values | float) -> np.ndarray | float:
        """Dof values for ticks: the inverse of ``to_ticks``."""
        if isinstance(ticks, (list, tuple)):
            ticks = np.asarray(ticks, dtype=float)
        if not self.points:
            return self.reference_value + (ticks - self.reference_ticks) / self.ticks_per_unit
        if not isinstance(ticks, np.ndarray):
            return _interp_one(float(ticks), *self._inverse_lists)
        values, curve_ticks = self._curve()
        if curve_ticks[0] > curve_ticks[-1]:  # np.interp needs rising abscissae
            values, curve_ticks = values[::-1], curve_ticks[::-1]
        return _interp_extrapolated(np.asarray(ticks, dtype=float), curve_ticks, values)

    @cached_property
    def scalar(self) -> tuple[Callable[[float], float], Callable[[float], float]]:
        """(to ticks, to value) of one float, as plain functions: ``to_ticks`` and ``to_value``
        with the same arithmetic, without their type checks (the guard calls them every tick)."""
        if self.points:
            forward, inverse = self._forward_lists, self._inverse_lists
            return (lambda value: _interp_one(value, *forward)), (lambda ticks: _interp_one(ticks, *inverse))
        reference_ticks, reference_value, per_unit = self.reference_ticks, self.reference_value, self.ticks_per_unit
        return ((lambda value: reference_ticks + (value - reference_value) * per_unit),
                (lambda ticks: reference_value + (ticks - reference_ticks) / per_unit))

    def scalar_source(self, names: dict[str, object], key: str) -> tuple[str, str]:
        """``scalar``'s (to ticks, to value) as Python expressions of ``{x}``, for code written
        once and run every tick: a linear map's own arithmetic with its numbers written out
        (the same operations, so the same floats); a curve calls its functions, which are put
        in ``names`` under names made from ``key``."""
        if self.points:
            names[f"to_ticks_{key}"], names[f"to_value_{key}"] = self.scalar
            return f"to_ticks_{key}({{x}})", f"to_value_{key}({{x}})"
        ticks, value, per_unit = (repr(float(n)) for n in (self.reference_ticks, self.reference_value,
                                                             self.ticks_per_unit))
        return f"({ticks} + ({{x}} - {value}) * {per_unit})", f"({value} + ({{x}} - {ticks}) / {per_unit})"

    def _curve(self) -> tuple[np.ndarray, np.ndarray]:
        points = np.array(sorted(self.points), dtype=float)
        return points[:, 0], points[:, 1]

    @cached_property
    def _forward_lists(self) -> tuple[list[float], list[float]]:
        """(values, ticks) of the curve as plain floats, values rising."""
        points = sorted(self.points)
        return [float(v) for v, _ in points], [float(t) for _, t in points]

    @cached_property
    def _inverse_lists(self) -> tuple[list[float], list[float]]:
        """(ticks, values) of the curve as plain floats, ticks rising."""
        values, ticks = self._forward_lists
        if ticks[0] > ticks[-1]:
            return ticks[::-1], values[::-1]
        return ticks, values


def _interp_one(x: float, xs: list[float], ys: list[float]) -> float:
    """``_interp_extrapolated`` of one number, with numpy's interpolation formula."""
    if x < xs[0]:
        return ys[0] + (x - xs[0]) * (ys[1] - ys[0]) / (xs[1] - xs[0])
    if x > xs[-1]:
        return ys[-1] + (x - xs[-1]) * (ys[-1] - ys[-2]) / (xs[-1] - xs[-2])
    if x == xs[-1]:
        return ys[-1]
    j = bisect.bisect_right(xs, x) - 1
    slope = (ys[j + 1] - ys[j]) / (xs[j + 1] - xs[j])
    return slope * (x - xs[j]) + ys[j]


def _interp_extrapolated(x: np.ndarray, xs: np.ndarray, ys: np.ndarray) -> np.ndarray:
    """Piecewise-linear through (xs, ys), xs rising, continued straight beyond both ends."""
    y = np.interp(x, xs, ys)
    low, high = x < xs[0], x > xs[-1]
    if low.any() or high.any():
        y = np.where(low, ys[0] + (x - xs[0]) * (ys[1] - ys[0]) / (xs[1] - xs[0]), y)
        y = np.where(high, ys[-1] + (x - xs[-1]) * (ys[-1] - ys[-2]) / (xs[-1] - xs[-2]), y)
    return y
