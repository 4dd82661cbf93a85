"""Body: the joint tree with its Modifiers and Couplings; Posture: one state of it.

Everything that depends on posture is computed in one vectorized pass (``Body.resolve``):
Dofs in dependency order (influencers and drivers first), each step over all postures at
once. A single ``Posture`` is the same pass with one row.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from functools import cached_property
from graphlib import CycleError, TopologicalSorter
from typing import NamedTuple

import numpy as np

from rigbridge.errors import DependencyCycleError, InfeasiblePostureError, ModelError, PostureError
from rigbridge.model.dof import CurveInput, Dof
from rigbridge.model.joint import Joint
from rigbridge.model.kinematics import ForwardKinematics
from rigbridge.model.limits import Coupling, Modifier
from rigbridge.model.plan import PosturePlan
from rigbridge.model.sources import SourceCoordinate


class Resolved(NamedTuple):
    """Posture-dependent quantities, each of shape (n_postures, n_dofs)."""

    values: np.ndarray  # degrees or millimetres; NaN where a parameter met an empty range
    params: np.ndarray  # parameter of the value in the effective range
    lower: np.ndarray  # effective minimum
    upper: np.ndarray  # effective maximum

    @property
    def feasible(self) -> np.ndarray:
        return self.lower <= self.upper

    @property
    def within_limits(self) -> np.ndarray:
        return (self.values >= self.lower) & (self.values <= self.upper)


@dataclass(frozen=True)
class Body:
    """A joint tree. ``joints`` lists parents before children; the first is the root."""

    name: str
    joints: tuple[Joint, ...]
    modifiers: tuple[Modifier, ...] = ()
    couplings: tuple[Coupling, ...] = ()
    description: str = ""
    sources: tuple[SourceCoordinate, ...] = ()  # an imported body's coordinates and their Dofs

    # Derived indexes, built once.
    dof_names: tuple[str, ...] = field(init=False, compare=False, repr=False)
    _dof_index: dict[str, int] = field(init=False, compare=False, repr=False)
    _dofs: tuple[Dof, ...] = field(init=False, compare=False, repr=False)
    _joint_index: dict[str, int] = field(init=False, compare=False, repr=False)
    _joint_columns: tuple[slice, ...] = field(init=False, compare=False, repr=False)
    _parent_index: tuple[int, ...] = field(init=False, compare=False, repr=False)
    _order: tuple[int, ...] = field(init=False, compare=False, repr=False)
    _modifiers_of: dict[int, tuple[tuple[int, Modifier], ...]] = field(init=False, compare=False, repr=False)
    _coupling_of: dict[int, tuple[int, Coupling]] = field(init=False, compare=False, repr=False)

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        set_(self, "joints", tuple(self.joints))
        set_(self, "modifiers", tuple(self.modifiers))
        set_(self, "couplings", tuple(self.couplings))
        set_(self, "sources", tuple(self.sources))
        if not self.joints:
            raise ModelError(f"body {self.name!r} has no joints")
        set_(self, "_dofs", tuple(d for j in self.joints for d in j.dofs))  # looked up per Dof, per message
        joint_index: dict[str, int] = {}
        parents: list[int] = []
        for i, joint in enumerate(self.joints):
            if joint.name in joint_index:
                raise ModelError(f"two joints are named {joint.name!r}")
            if i == 0:
                if joint.parent is not None:
                    raise ModelError(f"the root joint {joint.name!r} cannot have a parent")
                parents.append(-1)
            elif joint.parent not in joint_index:
                raise ModelError(
                    f"joint {joint.name!r}: its parent {joint.parent!r} is not an earlier joint"
                )
            else:
                parents.append(joint_index[joint.parent])
            joint_index[joint.name] = i
        names, columns, start = [], [], 0
        for joint in self.joints:
            names += [f"{joint.name}.{dof.name}" for dof in joint.dofs]
            columns.append(slice(start, start + len(joint.dofs)))
            start += len(joint.dofs)
        set_(self, "dof_names", tuple(names))
        set_(self, "_dof_index", {n: i for i, n in enumerate(names)})
        set_(self, "_joint_index", joint_index)
        set_(self, "_joint_columns", tuple(columns))
        set_(self, "_parent_index", tuple(parents))
        for source in self.sources:
            if source.dof not in self._dof_index:
                raise ModelError(f"source coordinate {source.name!r}: {source.dof!r} is not a Dof of body "
                                 f"{self.name!r}")
        self._index_dependencies()

    def _index_dependencies(self) -> None:
        def index(name: str, role: str) -> int:
            if name not in self._dof_index:
                raise ModelError(f"{role} {name!r} is not a Dof of body {self.name!r}")
            return self._dof_index[name]

        modifiers_of: dict[int, list[tuple[int, Modifier]]] = {}
        depends_on: dict[int, set[int]] = {i: set() for i in range(len(self.dof_names))}
        for m in self.modifiers:
            target, source = index(m.influenced, "influenced Dof"), index(m.influencer, "influencer Dof")
            modifiers_of.setdefault(target, []).append((source, m))
            depends_on[target].add(source)
        coupling_of: dict[int, tuple[int, Coupling]] = {}
        for c in self.couplings:
            target, source = index(c.driven, "driven Dof"), index(c.driver, "driver Dof")
            if target in coupling_of:
                raise ModelError(f"Dof {c.driven!r} is driven by two Couplings")
            coupling_of[target] = (source, c)
            depends_on[target].add(source)
        object.__setattr__(self, "_order", tuple(self._dependency_order(depends_on)))
        object.__setattr__(self, "_modifiers_of", {k: tuple(v) for k, v in modifiers_of.items()})
        object.__setattr__(self, "_coupling_of", coupling_of)

    def _dependency_order(self, depends_on: dict[int, set[int]]) -> list[int]:
        """Dofs with every influencer and driver before them; a cycle is a ModelError."""
        try:
            return list(TopologicalSorter(depends_on).static_order())
        except CycleError as e:
            cycle = [self.dof_names[i] for i in e.args[1]]
            raise DependencyCycleError(
                "Modifiers and Couplings form a cycle: " + " -> ".join(cycle), cycle
            ) from None

    # ---- lookup -------------------------------------------------------------------------

    @property
    def dofs(self) -> tuple[Dof, ...]:
        return self._dofs

    def dof(self, name: str) -> Dof:
        return self.dofs[self.dof_index(name)]

    def dof_index(self, name: str) -> int:
        try:
            return self._dof_index[name]
        except KeyError:
            raise PostureError(
                f"body {self.name!r} has no Dof {name!r}; its Dofs are " + ", ".join(self.dof_names)
            ) from None

    def joint(self, name: str) -> Joint:
        try:
            return self.joints[self._joint_index[name]]
        except KeyError:
            raise PostureError(f"body {self.name!r} has no joint {name!r}") from None

    def is_driven(self, name: str) -> bool:
        return self.dof_index(name) in self._coupling_of

    @property
    def rest_values(self) -> np.ndarray:
        return np.array([d.rest for d in self.dofs])

    # ---- posture ------------------------------------------------------------------------

    def resolve(self, requests: np.ndarray, by_param: np.ndarray | None = None, *, clamp: bool = False) -> Resolved:
        """Resolve many postures at once.

        ``requests`` (n, n_dofs) holds, per Dof, a value or (where ``by_param`` is True for
        that column) a parameter. Driven Dofs ignore their column and follow their Coupling.
        With ``clamp``, every value is moved into its effective range before any Dof that
        depends on it is resolved, so the result lies inside the envelope wherever the ranges
        are not empty (the guard's clamp policy).
        """
        requests = np.atleast_2d(np.asarray(requests, dtype=float))
        if by_param is None:
            by_param = np.zeros(len(self.dof_names), dtype=bool)
        n = requests.shape[0]
        values = np.empty_like(requests)
        params = np.empty_like(requests)
        lower = np.empty_like(requests)
        upper = np.empty_like(requests)
        dofs = self.dofs
        for i in self._order:
            dof = dofs[i]
            lo = np.full(n, dof.min)
            hi = np.full(n, dof.max)
            for source, m in self._modifiers_of.get(i, ()):
                x = params[:, source] if m.input is CurveInput.PARAM else values[:, source]
                if m.min_curve is not None:
                    lo = np.maximum(lo, m.min_curve(x))
                if m.max_curve is not None:
                    hi = np.minimum(hi, m.max_curve(x))
            if i in self._coupling_of:
                source, c = self._coupling_of[i]
                x = params[:, source] if c.input is CurveInput.PARAM else values[:, source]
                v = np.asarray(c.curve(x), dtype=float)
            elif by_param[i]:
                v = np.where(lo <= hi, Dof.param_to_value(requests[:, i], lo, hi), np.nan)
            else:
                v = requests[:, i]
            if clamp:
                v = np.where(lo <= hi, np.clip(v, lo, np.maximum(lo, hi)), np.nan)
            values[:, i] = v
            params[:, i] = Dof.value_to_param(v, lo, hi)
            lower[:, i], upper[:, i] = lo, hi
        return Resolved(values, params, lower, upper)

    def posture(self) -> Posture:
        """A new posture at rest (driven Dofs at their Couplings' values)."""
        return Posture(self)

    # ---- kinematics ---------------------------------------------------------------------

    def _joint_lim_list(self, values: np.ndarray) -> list[np.ndarray]:
        values = np.asarray(values, dtype=float)
        return [j.lim(values[..., cols]) for j, cols in zip(self.joints, self._joint_columns)]

    def joint_lims(self, values: np.ndarray) -> np.ndarray:
        """LIM of every joint: values (..., n_dofs) -> (..., n_joints, 4, 4)."""
        return np.stack(self._joint_lim_list(values), axis=-3)

    @cached_property
    def _kinematics(self) -> ForwardKinematics:
        """The compiled forward kinematics (model/kinematics.py), compiled on first use."""
        return ForwardKinematics(self)

    def gims(self, values: np.ndarray) -> np.ndarray:
        """GIM of every joint, composed from the root: (..., n_dofs) -> (..., n_joints, 4, 4).

        By the compiled plan: one posture in plain Python floats (``gims_one``), more postures
        vectorized, each step one numpy call over all of them. The same GIMs as composing
        ``joint_lims`` from the root, which the tests hold them to.
        """
        values = np.asarray(values, dtype=float)
        if values.ndim == 1:
            return self._kinematics.gims_one(values.tolist())
        postures = math.prod(values.shape[:-1])  # not reshape(-1, n): a body without Dofs has n = 0
        flat = self._kinematics.gims_many(values.reshape(postures, values.shape[-1]))
        return flat.reshape(*values.shape[:-1], *flat.shape[1:])

    def gims_one(self, values: Sequence[float]) -> np.ndarray:
        """GIM of every joint at one posture: n_dofs floats -> (n_joints, 4, 4), without numpy
        until the one array at the end (a rig's tick, a preview frame)."""
        return self._kinematics.gims_one(values)

    def graphic_gims(self, values: np.ndarray) -> dict[str, np.ndarray]:
        """GIM of every graphic object ("joint.object" -> (..., 4, 4)): joint GIM . own LIM."""
        joint_gims = self.gims(values)
        return {key: joint_gims[..., j, :, :] @ lim for key, j, lim in self._kinematics.graphic_lims}

    def dof_frames(self, values: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """For one posture, every Dof's frame in world coordinates: (placed, moved), each
        (n_dofs, 4, 4). ``placed`` is the frame before the Dof moves (its sliding curve and axis
        live there); ``moved`` is the frame after, where the next Dof or the joint's end is."""
        values = np.asarray(values, dtype=float)
        placed = np.empty((len(self.dof_names), 4, 4))
        moved = np.empty_like(placed)
        gims: list[np.ndarray] = []
        for j, (joint, cols) in enumerate(zip(self.joints, self._joint_columns)):
            parent = self._parent_index[j]
            frame = (np.eye(4) if parent < 0 else gims[parent]) @ joint.placement()
            for k, dof in zip(range(cols.start, cols.stop), joint.dofs):
                placed[k] = frame @ dof.placement()
                frame = placed[k] @ dof.motion(values[k])
                moved[k] = frame
            gims.append(frame)
        return placed, moved

    def joint_index(self, name: str) -> int:
        self.joint(name)
        return self._joint_index[name]

    # ---- one posture at a time ----------------------------------------------------------

    @cached_property
    def plan(self) -> PosturePlan:
        """``resolve`` for one posture in plain Python (model/plan.py), compiled on first use."""
        return PosturePlan(self)


class DofReport(NamedTuple):
    value: float
    param: float
    min: float
    max: float
    comfort: bool
    within_limits: bool
    feasible: bool


class Posture:
    """One posture of a body: set Dofs by value or parameter, read back what follows.

    Setting never moves a value silently: a value outside its effective range stays as asked
    and shows up in ``violations()``; an empty effective range shows up in ``infeasible()``.
    """

    def __init__(self, body: Body):
        self.body = body
        self._requests = body.rest_values.copy()
        self._by_param = np.zeros(len(body.dof_names), dtype=bool)
        self._resolved: Resolved | None = None

    def copy(self) -> Posture:
        other = Posture(self.body)
        other._requests = self._requests.copy()
        other._by_param = self._by_param.copy()
        return other

    def _independent(self, name: str) -> int:
        i = self.body.dof_index(name)
        if self.body.is_driven(name):
            raise PostureError(f"Dof {name!r} is driven by a Coupling and cannot be set")
        return i

    def set_value(self, name: str, value: float) -> Posture:
        i = self._independent(name)
        if not math.isfinite(value):  # NaN would pass every limit test unnoticed, inf every clamp
            raise PostureError(f"value of {name!r} must be a finite number, got {value}")
        self._requests[i], self._by_param[i] = float(value), False
        self._resolved = None
        return self

    def set_param(self, name: str, param: float) -> Posture:
        i = self._independent(name)
        if not 0.0 <= param <= 1.0:
            raise PostureError(f"parameter of {name!r} must lie in 0..1, got {param:g}")
        self._requests[i], self._by_param[i] = float(param), True
        self._resolved = None
        return self

    def update(
        self, values: Mapping[str, float] | None = None, params: Mapping[str, float] | None = None
    ) -> Posture:
        for name, v in (values or {}).items():
            self.set_value(name, v)
        for name, p in (params or {}).items():
            self.set_param(name, p)
        return self

    def requests(self) -> tuple[np.ndarray, np.ndarray]:
        """What this posture asks, per Dof (a value, or a parameter where the mask is True), as
        ``Body.resolve`` and the rig's guard take it; copies."""
        return self._requests.copy(), self._by_param.copy()

    @property
    def resolved(self) -> Resolved:
        if self._resolved is None:
            self._resolved = self.body.resolve(self._requests[None, :], self._by_param)
        return self._resolved

    @property
    def values(self) -> np.ndarray:
        """Values of all Dofs in ``body.dof_names`` order, as the kinematics wants them."""
        return self.resolved.values[0]

    def value(self, name: str) -> float:
        i = self.body.dof_index(name)
        v = float(self.resolved.values[0, i])
        if np.isnan(v):
            lo, hi = self.limits(name)
            raise InfeasiblePostureError(
                f"Dof {name!r} has no feasible range at this posture (effective min {lo:g} > max {hi:g})"
            )
        return v

    def param(self, name: str) -> float:
        return float(self.resolved.params[0, self.body.dof_index(name)])

    def limits(self, name: str) -> tuple[float, float]:
        i = self.body.dof_index(name)
        return float(self.resolved.lower[0, i]), float(self.resolved.upper[0, i])

    def in_comfort(self, name: str) -> bool:
        dof = self.body.dof(name)
        lo, hi = self.limits(name)
        v = self.resolved.values[0, self.body.dof_index(name)]
        return bool(max(dof.comfort_min, lo) <= v <= min(dof.comfort_max, hi))

    def report(self, name: str) -> DofReport:
        i = self.body.dof_index(name)
        r = self.resolved
        return DofReport(
            float(r.values[0, i]), float(r.params[0, i]), float(r.lower[0, i]), float(r.upper[0, i]),
            self.in_comfort(name), bool(r.within_limits[0, i]), bool(r.feasible[0, i]),
        )

    def infeasible(self) -> list[str]:
        """Dofs whose effective range is empty at this posture."""
        return [n for n, ok in zip(self.body.dof_names, self.resolved.feasible[0]) if not ok]

    def violations(self) -> list[str]:
        """Dofs whose value lies outside their (non-empty) effective range."""
        r = self.resolved
        bad = r.feasible[0] & ~r.within_limits[0]
        return [n for n, b in zip(self.body.dof_names, bad) if b]

    def gims(self) -> dict[str, np.ndarray]:
        gims = self.body.gims(self.values)
        return {j.name: gims[i] for i, j in enumerate(self.body.joints)}

    def lims(self) -> dict[str, np.ndarray]:
        lims = self.body.joint_lims(self.values)
        return {j.name: lims[i] for i, j in enumerate(self.body.joints)}
