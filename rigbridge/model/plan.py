"""PosturePlan: ``Body.resolve`` for one posture, in plain Python floats.

A rig resolves one posture per control tick, hundreds of times a second. On rows of a few
numbers numpy's fixed cost per call is most of ``Body.resolve``'s time, so a plan compiles the
body once into tuples of floats and scalar curve evaluators (``Curve.at``) and then runs the
same steps as ``Body.resolve``, Dof by Dof in the same dependency order, with the same IEEE
operations in the same order: the two agree to the last bit, NaN where the batch gives NaN. The
steps run as generated functions of straight-line code (rigbridge.model.plan_source): the whole
resolution, and the guard's and the rig's narrower questions (``values``, ``inside``,
``within``, ``segment``), each resolving only what it reads.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING, NamedTuple

from rigbridge.errors import PostureError
from rigbridge.model.dof import CurveInput
from rigbridge.model.plan_source import (
    Segment,
    Within,
    compile_inside,
    compile_resolver,
    compile_segment,
    compile_values,
    compile_within,
)

if TYPE_CHECKING:
    from rigbridge.model.body import Body

NAN = float("nan")
# A Dof in a box (static range, no Coupling) stays inside along a straight segment whose ends are
# inside, to within rounding: a few ulps, far below any tolerance of at least BOX_TOLERANCE for
# values up to BOX_SPAN.
BOX_TOLERANCE = 1e-6
BOX_SPAN = 1e6
ScalarCurve = Callable[[float], float]


class _BoundStep(NamedTuple):
    """One Modifier of a Dof: what it reads and its bounds (None where it has none)."""

    source: int
    reads_param: bool
    min_at: ScalarCurve | None
    max_at: ScalarCurve | None


class _DriveStep(NamedTuple):
    """The Coupling that drives a Dof."""

    source: int
    reads_param: bool
    curve_at: ScalarCurve


class _DofStep(NamedTuple):
    """Everything resolving one Dof needs, in the order ``PosturePlan.resolve`` reads it."""

    dof: int
    static_min: float
    static_max: float
    bounds: tuple[_BoundStep, ...]
    drive: _DriveStep | None


class OnePosture:
    """One resolved posture: lists of floats in ``body.dof_names`` order, like one row of
    ``Resolved``. A value is NaN where a parameter (or a clamp) met an empty range."""

    __slots__ = ("inside", "lower", "params", "upper", "values")

    def __init__(self, values: list[float], params: list[float], lower: list[float], upper: list[float],
                 inside: bool):
        self.values = values
        self.params = params
        self.lower = lower
        self.upper = upper
        self.inside = inside  # every value within its effective range (``all_within``), as resolved

    def feasible(self, i: int) -> bool:
        """Whether Dof i's effective range is non-empty (False where a bound is NaN)."""
        return self.lower[i] <= self.upper[i]

    def within_limits(self, i: int) -> bool:
        return self.lower[i] <= self.values[i] <= self.upper[i]

    def all_feasible(self) -> bool:
        return all(lo <= hi for lo, hi in zip(self.lower, self.upper))

    def all_within(self) -> bool:
        return self.inside

    def __repr__(self) -> str:
        return (f"OnePosture(values={self.values}, params={self.params}, "
                f"lower={self.lower}, upper={self.upper})")


class PosturePlan:
    """A body compiled for resolving one posture at a time (``body.plan`` caches one)."""

    def __init__(self, body: Body):
        self.dof_names = body.dof_names
        self._steps = tuple(_dof_step(body, i) for i in body._order)
        self._by_value = (False,) * len(body.dof_names)
        # The Dofs whose parameter a Modifier or a Coupling reads: all that ``limits`` and ``inside`` compute.
        self._param_read = frozenset(b.source for step in self._steps for b in step.bounds if b.reads_param) | \
            frozenset(step.drive.source for step in self._steps if step.drive is not None and step.drive.reads_param)
        # The steps written out as one function (rigbridge.model.plan_source): what every call runs.
        self._run = compile_resolver(self._steps, len(self.dof_names), self._param_read)
        self._inside = compile_inside(self._steps, self._param_read)
        self._values = compile_values(self._steps, len(self.dof_names), self._param_read)
        self._withins: dict[frozenset[int], Within] = {}
        self._segments: dict[tuple[float, int, int], Segment] = {}

    def resolve(self, requests: Sequence[float], by_param: Sequence[bool] | None = None,
                clamp: bool = False) -> OnePosture:
        """``Body.resolve`` of the one row ``requests``, with the same ``by_param`` and ``clamp``.

        ``requests`` holds per Dof a value or (where ``by_param`` is True) a parameter; driven
        Dofs ignore theirs and follow their Coupling.
        """
        n = len(self.dof_names)
        if by_param is None:
            by_param = self._by_value
        if len(requests) != n or len(by_param) != n:
            raise PostureError(
                f"a posture of this body has {n} Dofs; got {len(requests)} requests and "
                f"{len(by_param)} by_param flags"
            )
        return OnePosture(*self._run(requests, by_param, clamp, True))

    def values(self, requests: Sequence[float]) -> list[float]:
        """``resolve(requests).values`` (by value, unclamped): driven Dofs by their Couplings,
        the rest as asked, computing no range that no Coupling reads."""
        if len(requests) != len(self.dof_names):
            raise PostureError(f"a posture of this body has {len(self.dof_names)} Dofs; got {len(requests)} values")
        return self._values(requests)

    def within(self, dofs: Sequence[int]) -> Within:
        """A function of a posture: whether each of these Dofs' numbers in it lies within the
        effective limits that ``limits`` gives at it (Couplings ignore a driven Dof's number
        there; its limits are still compared with it). Only what those limits read is resolved."""
        key = frozenset(dofs)
        if key not in self._withins:
            self._withins[key] = compile_within(self._steps, self._param_read, key)
        return self._withins[key]

    def limits(self, values_in: Sequence[float]) -> tuple[list[float], list[float]]:
        """The effective (lower, upper) limits at the posture of these values: ``resolve``'s
        ``lower`` and ``upper``, without the parameters nothing reads."""
        _, _, lower, upper, _ = self._run(values_in, self._by_value, False, False)
        return lower, upper

    def inside(self, values_in: Sequence[float], tolerance: float) -> bool:
        """Whether the posture of these values (driven Dofs by their Couplings, as ``resolve``
        gives them) lies within every effective limit widened by ``tolerance``: ``resolve``'s
        values and limits compared, each Dof as soon as it is resolved."""
        return self._inside(values_in, tolerance)

    def segment(self, sample_step: float, most_samples: int, at_once: int) -> Segment:
        """A function ``(start, end, tolerance)``: whether every sample of the straight move
        from posture ``start`` to ``end`` is ``inside``, the samples one every ``sample_step``
        of the largest move (2 to ``most_samples``, np.linspace's fractions); None where it
        does not answer (more than ``at_once`` samples, a Dof in a box with an end outside, see
        rigbridge.model.plan_source.segment_source): only the Dofs a Modifier bounds or a
        Coupling drives are resolved at each sample."""
        key = (sample_step, most_samples, at_once)
        if key not in self._segments:
            shaped = frozenset(step.dof for step in self._steps if step.bounds or step.drive is not None)
            self._segments[key] = compile_segment(self._steps, self._param_read, shaped, sample_step=sample_step,
                                                  most_samples=most_samples, at_once=at_once, box_span=BOX_SPAN,
                                                  box_tolerance=BOX_TOLERANCE)
        return self._segments[key]


def _dof_step(body: Body, i: int) -> _DofStep:
    dof = body.dofs[i]
    bounds = tuple(
        _BoundStep(source, m.input is CurveInput.PARAM,
                   None if m.min_curve is None else m.min_curve.at,
                   None if m.max_curve is None else m.max_curve.at)
        for source, m in body._modifiers_of.get(i, ())
    )
    drive = None
    if i in body._coupling_of:
        source, c = body._coupling_of[i]
        drive = _DriveStep(source, c.input is CurveInput.PARAM, c.curve.at)
    return _DofStep(i, float(dof.min), float(dof.max), bounds, drive)
