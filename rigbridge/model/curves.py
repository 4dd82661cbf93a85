"""Scalar curves of one input, and Curve3, a path in space made of three of them.

Curves describe everything in the model that varies with another quantity: a sliding axis
(the paper's "evoluta"), a Modifier's bound, a Coupling. Every curve evaluates a float or a
numpy array of any shape and returns the same shape, so a whole trajectory is one call.

Outside its knots a curve extrapolates linearly, as OpenSim's SimmSpline does: a posture a
little beyond the data gets a plausible value instead of an error or a cubic blow-up.

``at`` evaluates one float in plain Python, for the one-posture path (model/plan.py) where
numpy's cost per call would dominate. It repeats the IEEE operations of ``__call__`` in the
same order, so the two agree to the last bit, NaN and infinities included.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from bisect import bisect_right
from dataclasses import dataclass, field

import numpy as np

from rigbridge.errors import ModelError

ArrayLike = float | np.ndarray


def _as_input(x: ArrayLike) -> np.ndarray:
    return np.asarray(x, dtype=float)


def _as_output(x: ArrayLike, y: np.ndarray) -> ArrayLike:
    """Give a float back for a scalar input, an array for an array input."""
    if np.ndim(x) == 0:
        return float(y)
    return y


class Curve(ABC):
    """A function of one real input. Subclasses are frozen dataclasses, compared by value."""

    @abstractmethod
    def __call__(self, x: ArrayLike) -> ArrayLike:
        """Evaluate at x (float or array)."""

    def at(self, x: float) -> float:
        """Evaluate at one float without numpy. Every curve here overrides this fallback."""
        return float(self(x))

    def at_source(self, x: str, out: str, names: dict[str, object], key: str) -> list[str] | None:
        """``out = self.at(x)`` as lines of Python for generated code (rigbridge.generated), the
        same operations on the same floats; the tables it reads go into ``names`` under names
        made from ``key``. None: call ``at``."""
        return None

    def rescaled(self, x_factor: float, y_factor: float) -> Curve:
        """The same curve with its input and output in other units.

        If this curve maps u to v, the result maps u * x_factor to v * y_factor: it is how a
        file's radians and metres become the model's degrees and millimetres.
        """
        return self.reparametrised(x_factor, 0.0, y_factor, 0.0)

    @abstractmethod
    def reparametrised(self, x_factor: float, x_offset: float = 0.0,
                       y_factor: float = 1.0, y_offset: float = 0.0) -> Curve:
        """The same curve read through straight-line changes of input and output.

        If this curve maps u to v, the result maps u * x_factor + x_offset to
        v * y_factor + y_offset, exactly (``x_factor`` may be negative, not zero). Units are
        the case without offsets; an OpenSim coordinate that moves an axis through a
        LinearFunction, or a CoordinateCouplerConstraint, is the general one.
        """


@dataclass(frozen=True)
class Constant(Curve):
    value: float

    def __call__(self, x: ArrayLike) -> ArrayLike:
        return _as_output(x, np.full(np.shape(x), float(self.value)))

    def at(self, x: float) -> float:
        return float(self.value)

    def reparametrised(self, x_factor: float, x_offset: float = 0.0,
                       y_factor: float = 1.0, y_offset: float = 0.0) -> Constant:
        return Constant(self.value * y_factor + y_offset)


@dataclass(frozen=True)
class Linear(Curve):
    slope: float
    intercept: float = 0.0

    def __call__(self, x: ArrayLike) -> ArrayLike:
        return _as_output(x, self.slope * _as_input(x) + self.intercept)

    def at(self, x: float) -> float:
        return float(self.slope * x + self.intercept)

    def at_source(self, x: str, out: str, names: dict[str, object], key: str) -> list[str] | None:
        return [f"{out} = float({self.slope!r} * {x} + {self.intercept!r})"]

    def reparametrised(self, x_factor: float, x_offset: float = 0.0,
                       y_factor: float = 1.0, y_offset: float = 0.0) -> Linear:
        _check_factor(x_factor)
        slope = self.slope * y_factor / x_factor
        return Linear(slope, self.intercept * y_factor - slope * x_offset + y_offset)


@dataclass(frozen=True)
class Polynomial(Curve):
    """Coefficients highest order first, as OpenSim's PolynomialFunction and numpy.polyval."""

    coefficients: tuple[float, ...]

    def __post_init__(self) -> None:
        if not self.coefficients:
            raise ModelError("a polynomial needs at least one coefficient")
        object.__setattr__(self, "coefficients", tuple(float(c) for c in self.coefficients))

    def __call__(self, x: ArrayLike) -> ArrayLike:
        return _as_output(x, np.polyval(self.coefficients, _as_input(x)))

    def at(self, x: float) -> float:
        # Horner's rule from 0, as np.polyval runs it: 0 * x first, so x = inf gives NaN there too.
        y = 0.0
        for c in self.coefficients:
            y = y * x + c
        return y

    def reparametrised(self, x_factor: float, x_offset: float = 0.0,
                       y_factor: float = 1.0, y_offset: float = 0.0) -> Polynomial:
        _check_factor(x_factor)
        degree = len(self.coefficients) - 1
        # Scaling alone is exact coefficient by coefficient; a shift needs the composition.
        scaled = [c * y_factor / x_factor ** (degree - i) for i, c in enumerate(self.coefficients)]
        if x_offset:
            scaled = list(np.poly1d(scaled)(np.poly1d([1.0, -x_offset])).coeffs)
            scaled = [0.0] * (degree + 1 - len(scaled)) + scaled  # poly1d drops leading zeros
        scaled[-1] += y_offset
        return Polynomial(tuple(scaled))


def _check_factor(x_factor: float) -> None:
    if not (np.isfinite(x_factor) and x_factor != 0):
        raise ModelError(f"a curve's input cannot be scaled by {x_factor!r}")


def _checked_knots(x: tuple[float, ...], y: tuple[float, ...], minimum: int) -> None:
    if len(x) != len(y):
        raise ModelError(f"a curve needs as many x as y values (got {len(x)} x and {len(y)} y)")
    if len(x) < minimum:
        raise ModelError(f"a curve of this kind needs at least {minimum} knots, got {len(x)}")
    if not (np.all(np.isfinite(x)) and np.all(np.isfinite(y))):
        raise ModelError("a curve's knots must be finite numbers")
    steps = np.diff(np.asarray(x, dtype=float))
    if np.any(steps <= 0):
        bad = int(np.argmax(steps <= 0))
        raise ModelError(
            f"knots must be strictly increasing in x: x[{bad}] = {x[bad]:g} is followed by "
            f"x[{bad + 1}] = {x[bad + 1]:g}"
        )


@dataclass(frozen=True)
class _KnotCurve(Curve):
    """Shared storage of a curve through knots (x strictly increasing)."""

    x: tuple[float, ...]
    y: tuple[float, ...]
    _x: np.ndarray = field(init=False, repr=False, compare=False)
    _y: np.ndarray = field(init=False, repr=False, compare=False)

    MIN_KNOTS = 2

    def __post_init__(self) -> None:
        object.__setattr__(self, "x", tuple(float(v) for v in self.x))
        object.__setattr__(self, "y", tuple(float(v) for v in self.y))
        _checked_knots(self.x, self.y, self.MIN_KNOTS)
        object.__setattr__(self, "_x", np.asarray(self.x))
        object.__setattr__(self, "_y", np.asarray(self.y))

    def _segment(self, x: np.ndarray) -> np.ndarray:
        """Index k of the segment [x_k, x_k+1] that holds x, clipped to the end segments."""
        return np.clip(np.searchsorted(self._x, x, side="right") - 1, 0, len(self._x) - 2)

    def _segment_at(self, x: float) -> int:
        """``_segment`` of one float (a NaN, like searchsorted's, lands in the last segment)."""
        return min(max(bisect_right(self.x, x) - 1, 0), len(self.x) - 2)

    def reparametrised(self, x_factor: float, x_offset: float = 0.0,
                       y_factor: float = 1.0, y_offset: float = 0.0) -> _KnotCurve:
        # The curves through knots are unchanged by a straight-line change of x (a mirror
        # included, with the knots reversed so that x rises again): same knots, same curve.
        _check_factor(x_factor)
        x = [v * x_factor + x_offset for v in self.x]
        y = [v * y_factor + y_offset for v in self.y]
        if x_factor < 0:
            x, y = x[::-1], y[::-1]
        return type(self)(tuple(x), tuple(y))


@dataclass(frozen=True)
class PiecewiseLinear(_KnotCurve):
    """Straight segments between knots; the end segments continue outside the knots."""

    def __call__(self, x: ArrayLike) -> ArrayLike:
        u = _as_input(x)
        k = self._segment(u)
        x0, x1 = self._x[k], self._x[k + 1]
        y0, y1 = self._y[k], self._y[k + 1]
        return _as_output(x, y0 + (u - x0) * (y1 - y0) / (x1 - x0))

    def at(self, x: float) -> float:
        xs = self.x
        k = bisect_right(xs, x) - 1  # _segment_at, inline: one call less on every tick
        k = 0 if k < 0 else len(xs) - 2 if k > len(xs) - 2 else k
        x0, y0 = xs[k], self.y[k]
        return y0 + (x - x0) * (self.y[k + 1] - y0) / (self.x[k + 1] - x0)

    def at_source(self, x: str, out: str, names: dict[str, object], key: str) -> list[str] | None:
        xs, ys, last = f"xs_{key}", f"ys_{key}", len(self.x) - 2
        names[xs], names[ys], names["bisect_right"] = self.x, self.y, bisect_right
        # Locals with a leading underscore: the generated code around these lines has its own names.
        return [f"_k = bisect_right({xs}, {x}) - 1", f"_k = 0 if _k < 0 else {last} if _k > {last} else _k",
                f"_x0 = {xs}[_k]", f"_y0 = {ys}[_k]",
                f"{out} = _y0 + ({x} - _x0) * ({ys}[_k + 1] - _y0) / ({xs}[_k + 1] - _x0)"]


@dataclass(frozen=True)
class SimmSpline(_KnotCurve):
    """The Forsythe-Malcolm-Moler cubic spline, which OpenSim calls SimmSpline.

    End conditions: the third derivative at each end matches that of the cubic through the
    four nearest knots (divided differences); with three knots the second derivative is the
    same at both ends, which gives the parabola through them. Two knots give the straight line
    through them. Outside the knots the value continues along
    the end slope. Reference: Forsythe, Malcolm & Moler, *Computer Methods for Mathematical
    Computations* (1977), routine SPLINE; OpenSim's SimmSpline uses the same algorithm.
    """

    _b: np.ndarray = field(init=False, repr=False, compare=False)
    _c: np.ndarray = field(init=False, repr=False, compare=False)
    _d: np.ndarray = field(init=False, repr=False, compare=False)
    # Per knot k, (x_k, y_k, b_k, c_k, d_k) as Python floats: what ``at`` reads.
    _pieces: tuple[tuple[float, float, float, float, float], ...] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        super().__post_init__()
        b, c, d = _fmm_coefficients(self._x, self._y)
        object.__setattr__(self, "_b", b)
        object.__setattr__(self, "_c", c)
        object.__setattr__(self, "_d", d)
        pieces = zip(self.x, self.y, b.tolist(), c.tolist(), d.tolist())
        object.__setattr__(self, "_pieces", tuple(pieces))

    def __call__(self, x: ArrayLike) -> ArrayLike:
        u = _as_input(x)
        k = self._segment(u)
        dx = u - self._x[k]
        y = self._y[k] + dx * (self._b[k] + dx * (self._c[k] + dx * self._d[k]))
        first, last = self._x[0], self._x[-1]
        y = np.where(u < first, self._y[0] + (u - first) * self._b[0], y)
        y = np.where(u > last, self._y[-1] + (u - last) * self._b[-1], y)
        return _as_output(x, y)

    def at(self, x: float) -> float:
        xs = self.x
        if x < xs[0] or x > xs[-1]:
            x0, y0, b, _, _ = self._pieces[0 if x < xs[0] else -1]
            return y0 + (x - x0) * b
        k = bisect_right(xs, x) - 1  # _segment_at, inline (x lies inside: only the last knot clips)
        x0, y0, b, c, d = self._pieces[len(xs) - 2 if k > len(xs) - 2 else k]
        dx = x - x0
        return y0 + dx * (b + dx * (c + dx * d))

    def at_source(self, x: str, out: str, names: dict[str, object], key: str) -> list[str] | None:
        xs, pieces, last = f"xs_{key}", f"pieces_{key}", len(self.x) - 2
        names[xs], names[pieces], names["bisect_right"] = self.x, self._pieces, bisect_right
        first_x, end_x = repr(self.x[0]), repr(self.x[-1])
        (x0, y0, b0, _, _), (x1, y1, b1, _, _) = self._pieces[0], self._pieces[-1]
        return [f"if {x} < {first_x}:", f"    {out} = {y0!r} + ({x} - {x0!r}) * {b0!r}",
                f"elif {x} > {end_x}:", f"    {out} = {y1!r} + ({x} - {x1!r}) * {b1!r}",
                "else:", f"    _k = bisect_right({xs}, {x}) - 1",
                f"    _x0, _y0, _b, _c, _d = {pieces}[{last} if _k > {last} else _k]",
                f"    _dx = {x} - _x0", f"    {out} = _y0 + _dx * (_b + _dx * (_c + _dx * _d))"]


def _fmm_coefficients(x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Coefficients b, c, d of y_k + b_k dx + c_k dx^2 + d_k dx^3 on each segment.

    Solves the symmetric tridiagonal system for the second derivatives (scaled by 1/2 here)
    with the FMM end conditions, then converts to polynomial coefficients.
    """
    n = len(x)
    h = np.diff(x)  # segment lengths
    slope = np.diff(y) / h  # first divided differences
    if n == 2:
        return np.full(2, slope[0]), np.zeros(2), np.zeros(2)

    diag = np.empty(n)
    rhs = np.empty(n)
    diag[1:-1] = 2.0 * (h[:-1] + h[1:])
    rhs[1:-1] = slope[1:] - slope[:-1]
    # End rows: -h s_0 + h s_1 = rhs_0 (and mirrored), i.e. third derivative continuity with
    # the cubic through the four end knots when n > 3; with n == 3 the rhs is 0: a parabola.
    diag[0], diag[-1] = -h[0], -h[-1]
    rhs[0] = rhs[-1] = 0.0
    if n > 3:
        second = rhs[1:-1]  # second divided differences times their spans
        left = second[1] / (x[3] - x[1]) - second[0] / (x[2] - x[0])
        right = second[-1] / (x[-1] - x[-3]) - second[-2] / (x[-2] - x[-4])
        rhs[0] = left * h[0] ** 2 / (x[3] - x[0])
        rhs[-1] = -right * h[-1] ** 2 / (x[-1] - x[-4])

    # Thomas algorithm; the off-diagonal of row i (to i+1) is h[i].
    diag = diag.copy()
    for i in range(1, n):
        factor = h[i - 1] / diag[i - 1]
        diag[i] -= factor * h[i - 1]
        rhs[i] -= factor * rhs[i - 1]
    sigma = np.empty(n)
    sigma[-1] = rhs[-1] / diag[-1]
    for i in range(n - 2, -1, -1):
        sigma[i] = (rhs[i] - h[i] * sigma[i + 1]) / diag[i]

    b = np.empty(n)
    c = 3.0 * sigma
    d = np.empty(n)
    b[:-1] = slope - h * (sigma[1:] + 2.0 * sigma[:-1])
    b[-1] = slope[-1] + h[-1] * (sigma[-2] + 2.0 * sigma[-1])
    d[:-1] = (sigma[1:] - sigma[:-1]) / h
    d[-1] = d[-2]
    return b, c, d


@dataclass(frozen=True)
class Curve3:
    """A path in 3D: three scalar curves of the same input, returning millimetres."""

    x: Curve
    y: Curve
    z: Curve

    def __call__(self, s: ArrayLike) -> np.ndarray:
        """The point (or points, shape (..., 3)) of the path at input s."""
        u = _as_input(s)
        return np.stack(
            [np.broadcast_to(c(u), u.shape) for c in (self.x, self.y, self.z)], axis=-1
        )

    def at(self, s: float) -> tuple[float, float, float]:
        """The point of the path at one float input, without numpy."""
        return self.x.at(s), self.y.at(s), self.z.at(s)

    def rescaled(self, x_factor: float, y_factor: float) -> Curve3:
        return Curve3(*(c.rescaled(x_factor, y_factor) for c in (self.x, self.y, self.z)))
