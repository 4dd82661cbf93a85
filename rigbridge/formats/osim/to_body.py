"""An OsimModel's joints -> a rigbridge Body (degrees, millimetres), exactly.

How OpenSim's pieces land (docs/importing-opensim.md has the user's view):

- A coordinate becomes a Dof on the axis that follows it linearly (its *carrier*, usually
  rotation1 with LinearFunction 1 0): the Dof turns about that axis by the coordinate's value.
- Every other axis that is a function of a coordinate becomes a driven Dof, its function a
  Coupling from the coordinate's Dof; translations of the coordinate carried by the joint's
  first rotation become that Dof's sliding curve instead (OpenSim translates in the parent
  frame before it rotates, which is exactly a sliding curve's place). A CoordinateCouplerConstraint
  is a Coupling too; a coordinate that moves no axis linearly is followed through its constraint.
- Constant axes fold into the fixed placements: translations into the joint's placement,
  rotations into the next Dof's placement or, after the last Dof, into what hangs from the joint.
- The offset frames of a joint are the placement of the joint (parent side) and of the child
  body's drawing and children (child side): X_parent_child = F . motion . inverse(M).
"""

from __future__ import annotations

import math
import re
from collections import Counter
from dataclasses import dataclass, field

import numpy as np

from rigbridge.errors import ModelError, RigbridgeError
from rigbridge.formats.osim.document import GROUND, Axis, Coordinate, OsimJoint, OsimModel
from rigbridge.model import (
    Body,
    Constant,
    Coupling,
    Curve,
    Curve3,
    CurveInput,
    Dof,
    DofKind,
    GraphicObject,
    Joint,
    JointType,
    Linear,
    SlidingCurve,
)
from rigbridge.preview.shapes import SHAPES

DEG_PER_RAD = 180.0 / math.pi
MM_PER_M = 1000.0
_NAME = re.compile(r"[A-Za-z_][A-Za-z0-9_\-]*")
# Margin added around the range a Coupling's curve sweeps, so that a driven Dof's own limits
# never clip its curve between the sampled points (a fraction of the span).
_DRIVEN_MARGIN = 1e-3
_SAMPLES = 2001


class OsimImportError(RigbridgeError):
    """A request the model cannot satisfy: an unknown joint, joints that do not connect."""


@dataclass(frozen=True)
class CoordinateDof:
    """Which Dof an OpenSim coordinate became, and its value for a coordinate value q (radians or
    metres): ``scale * q + shift``, or ``curve(q)`` when the Dof is the displacement of the one
    axis the coordinate moves through a curve. ``driven``: a constraint sets it."""

    dof: str
    scale: float = 1.0
    shift: float = 0.0
    curve: Curve | None = None
    driven: bool = False

    def value(self, q: float) -> float:
        return float(self.curve(q)) if self.curve is not None else self.scale * q + self.shift


@dataclass
class OsimImport:
    """What ``import_osim`` made: the body, where each OpenSim body is, and what was left out."""

    body: Body
    # OpenSim body name -> "joint.graphic": the graphic whose GIM is that body's frame.
    body_frames: dict[str, str]
    # OpenSim coordinate -> its Dof (coordinates a constraint sets through curves have none).
    coordinates: dict[str, CoordinateDof] = field(default_factory=dict)
    skipped: Counter = field(default_factory=Counter)  # what a rigbridge body cannot hold
    notes: list[str] = field(default_factory=list)
    unselected: Counter = field(default_factory=Counter)  # joints (and their constraints) not asked for

    def skipped_line(self) -> str:
        """The one summary line of what was left out, or ''."""
        def listed(counts: Counter) -> str:
            return ", ".join(_counted(n, what) for what, n in sorted(counts.items(), key=lambda kv: -kv[1]) if n)

        parts = []
        if listed(self.skipped):
            parts.append("skipped (a rigbridge body has no place for them): " + listed(self.skipped))
        if listed(self.unselected):
            parts.append("not selected: " + listed(self.unselected))
        return "; ".join(parts)


def _counted(n: int, plural: str) -> str:
    """"2 markers", "1 marker"; "1 contact geometry (...)": the noun before any brackets."""
    if n != 1:
        return f"{n} {plural}"
    noun, bracket, rest = plural.partition(" (")
    noun = noun[:-3] + "y" if noun.endswith("ies") else noun.removesuffix("s")
    return f"1 {noun}{bracket}{rest}"


# ---- small geometry --------------------------------------------------------------------------

def _rotation3(axis, angle_rad: float) -> np.ndarray:
    x, y, z = np.asarray(axis, dtype=float) / np.linalg.norm(axis)
    c, s, t = math.cos(angle_rad), math.sin(angle_rad), 1 - math.cos(angle_rad)
    return np.array([[c + x * x * t, x * y * t - z * s, x * z * t + y * s],
                     [y * x * t + z * s, c + y * y * t, y * z * t - x * s],
                     [z * x * t - y * s, z * y * t + x * s, c + z * z * t]])


def _homogeneous(rotation: np.ndarray | None = None, translation=None) -> np.ndarray:
    m = np.eye(4)
    if rotation is not None:
        m[:3, :3] = rotation
    if translation is not None:
        m[:3, 3] = translation
    return m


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
    return tuple(_clean(math.degrees(v)) for v in (a, b, c))


def _clean(value: float) -> float:
    """Drop round-off dust (1e-15 of a degree) so that files read as they mean."""
    return 0.0 if abs(value) < 1e-12 else value


def _placement_mm(m: np.ndarray) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
    """A 4x4 in metres -> (translation_mm, rotation_deg) of a rigbridge placement."""
    return tuple(_clean(float(v)) for v in m[:3, 3] * MM_PER_M), xyz_degrees(m[:3, :3])


def _unit_axis(direction) -> tuple[int, float] | None:
    """(component, sign) when ``direction`` lies along x, y or z; None for an oblique one."""
    d = np.asarray(direction, dtype=float) / np.linalg.norm(direction)
    k = int(np.argmax(np.abs(d)))
    return (k, float(np.sign(d[k]))) if abs(abs(d[k]) - 1.0) < 1e-12 else None


# ---- how each coordinate becomes a Dof ---------------------------------------------------------

@dataclass(frozen=True)
class _Carried:
    """A coordinate q with a Dof: Dof value = scale * q + shift (model units)."""

    dof: str  # "joint.dof"
    scale: float
    shift: float


@dataclass(frozen=True)
class _Followed:
    """A coordinate with no carrier, set by a constraint: q = function(driver's coordinate)."""

    driver: str  # the driver coordinate's name (a carried one)
    function: Curve
    element: object


class _Converter:
    def __init__(self, model: OsimModel, joint_names: list[str] | None, name: str):
        self.model = model
        self.src = model.src
        self.name = name
        self.notes: list[str] = []
        self.skipped = Counter(model.skipped)
        self.unselected: Counter = Counter()
        self.joints = self.select(joint_names)
        self.coordinates: dict[str, tuple[OsimJoint, Coordinate]] = {
            c.name: (j, c) for j in self.joints for c in j.coordinates}
        self.carriers: dict[str, tuple[Axis, float, float]] = {}  # coordinate -> (axis, slope, intercept)
        for joint in self.joints:
            for coordinate in joint.coordinates:
                carrier = self.carrier_of(joint, coordinate)
                if carrier is not None:
                    self.carriers[coordinate.name] = carrier
        # A coordinate that moves a single axis, through a curve: the Dof is that axis's
        # displacement (the same poses, reached by the displacement instead of the coordinate).
        self.displaced: dict[str, Axis] = {}
        for joint in self.joints:
            for coordinate in joint.coordinates:
                users = [a for a in joint.axes if coordinate.name in a.coordinates]
                if coordinate.name not in self.carriers and len(users) == 1:
                    self.displaced[coordinate.name] = users[0]
        self.couplers = {}
        for coupler in model.couplers:
            if coupler.dependent not in self.coordinates:
                self.unselected["constraints"] += 1
                continue
            if coupler.independent not in self.coordinates:
                owner = next((j.name for j in model.joints for c in j.coordinates
                              if c.name == coupler.independent), None)
                hint = f": import joint {owner!r} too" if owner else ""
                raise self.src.error(coupler.element, f"constraint {coupler.name!r} makes {coupler.dependent!r} follow "
                                                      f"{coupler.independent!r}, which is not imported{hint}")
            self.couplers[coupler.dependent] = coupler
            self.displaced.pop(coupler.dependent, None)
        self.carried: dict[str, _Carried] = {}
        self.followed: dict[str, _Followed] = {}
        self.dofs_of: dict[str, list[Dof]] = {}
        self.couplings: list[Coupling] = []

    # -- which joints ----------------------------------------------------------------------------

    def select(self, names: list[str] | None) -> list[OsimJoint]:
        every = {j.name: j for j in self.model.joints}
        if names is None:
            chosen = list(self.model.joints)
        else:
            unknown = [n for n in names if n not in every]
            if unknown:
                raise OsimImportError(f"{self.model.path}: no joint {', '.join(map(repr, unknown))}; its joints are "
                                      + ", ".join(every))
            chosen = [every[n] for n in dict.fromkeys(names)]
        if not chosen:
            raise OsimImportError(f"{self.model.path}: the model has no joints to import")
        children = {}
        for j in chosen:
            if j.child_body in children:
                raise self.src.error(j.element, f"joint {j.name!r}: body {j.child_body!r} already hangs from joint "
                                                f"{children[j.child_body].name!r} (a closed loop cannot be imported)")
            children[j.child_body] = j
        roots = sorted({j.parent_body for j in chosen if j.parent_body not in children})
        if len(roots) != 1:
            raise OsimImportError(
                f"{self.model.path}: the joints do not form one tree: they hang from "
                + " and ".join(map(repr, roots)) + "; add the joints that connect those bodies to --joints")
        self.root_body = roots[0]
        self.unselected["joints"] += len(self.model.joints) - len(chosen)
        ordered, placed = [], {self.root_body}
        while len(ordered) < len(chosen):  # parents before children
            for j in chosen:
                if j not in ordered and j.parent_body in placed:
                    ordered.append(j)
                    placed.add(j.child_body)
        return ordered

    # -- carriers ------------------------------------------------------------------------------

    @staticmethod
    def carrier_of(joint: OsimJoint, coordinate: Coordinate) -> tuple[Axis, float, float] | None:
        """The axis that follows ``coordinate`` linearly, preferring one that follows it 1:1."""
        linear = [(a, a.function.slope, a.function.intercept) for a in joint.axes
                  if a.coordinates == (coordinate.name,) and isinstance(a.function, Linear) and a.function.slope != 0]
        exact = [c for c in linear if abs(c[1]) == 1.0 and c[2] == 0.0]
        return (exact or linear or [None])[0]

    @staticmethod
    def factor(rotation: bool) -> float:
        return DEG_PER_RAD if rotation else MM_PER_M

    def as_function_of_dof(self, coordinate: str, function: Curve, y_factor: float, what: str,
                           element) -> tuple[str, Curve]:
        """``function`` of ``coordinate`` (OpenSim units) as a curve of a Dof's value: (Dof, curve)."""
        if coordinate in self.carried:
            c = self.carried[coordinate]
            return c.dof, function.reparametrised(c.scale, c.shift, y_factor, 0.0)
        f = self.followed.get(coordinate)
        if f is None:
            raise self.src.error(element, f"{what}: coordinate {coordinate!r} moves no axis linearly and no "
                                          "constraint sets it, so no Dof can carry it (rigbridge needs one axis "
                                          "that follows each coordinate 1:1, e.g. a LinearFunction 1 0)")
        c = self.carried[f.driver]
        if isinstance(f.function, Linear):  # q = s * p + i: function(q) reads p through a line
            s, i = f.function.slope, f.function.intercept
            return c.dof, function.reparametrised(c.scale / s, c.shift - c.scale * i / s, y_factor, 0.0)
        if isinstance(function, (Linear, Constant)):  # a line of the constraint's curve
            slope = function.slope if isinstance(function, Linear) else 0.0
            intercept = function.intercept if isinstance(function, Linear) else function.value
            return c.dof, f.function.reparametrised(c.scale, c.shift, slope * y_factor, intercept * y_factor)
        raise self.src.error(element, f"{what}: a curve of {coordinate!r}, which a non-linear constraint sets from "
                                      f"{f.driver!r}: the composition of two curves has no rigbridge form")

    # -- the conversion ---------------------------------------------------------------------------

    def convert(self) -> tuple[Body, dict[str, str]]:
        # Every coordinate's Dof name is known before any joint is built: Couplings cross joints.
        for joint in self.joints:
            for coordinate in joint.coordinates:
                carrier = self.carriers.get(coordinate.name)
                if carrier is None:
                    continue
                axis, slope, intercept = carrier
                # A Dof turns the other way about the reversed axis: its value rises with q.
                k = self.factor(axis.rotation) * math.copysign(1.0, slope)
                self.carried[coordinate.name] = _Carried(_dof_key(joint.name, coordinate.name), k * slope,
                                                         k * intercept)
        for dependent, coupler in self.couplers.items():
            if dependent not in self.carried:
                if coupler.independent not in self.carried:
                    raise self.src.error(coupler.element, f"constraint {coupler.name!r}: {coupler.independent!r} moves "
                                                          "no axis linearly, so it has no Dof to follow")
                self.followed[dependent] = _Followed(coupler.independent, coupler.function, coupler.element)
        joints: list[Joint] = []
        frames: dict[str, str] = {}
        root_graphics = () if self.root_body == GROUND else (self.graphic(self.root_body, np.eye(4)),)
        root_name = rigbridge_name(self.root_body)
        root_what = "ground" if self.root_body == GROUND else f"body {self.root_body!r}"
        joints.append(Joint(root_name, JointType.FIXED, graphics=root_graphics,
                            description=f"OpenSim {root_what} of {self.model.path.name}: the frame everything "
                                        "below is placed in"))
        if root_graphics:
            frames[self.root_body] = f"{root_name}.{root_graphics[0].name}"
        # Where each body's frame sits in the frame of the rigbridge joint that carries it.
        body_in_joint: dict[str, tuple[str, np.ndarray]] = {self.root_body: (root_name, np.eye(4))}
        for osim in self.joints:
            parent_joint, body_frame = body_in_joint[osim.parent_body]
            joint, tail = self.joint(osim, parent_joint, body_frame)
            child_frame = tail @ np.linalg.inv(osim.child_offset)
            graphic = self.graphic(osim.child_body, child_frame)
            joint = Joint(joint.name, joint.type, joint.dofs, joint.parent, joint.translation_mm, joint.rotation_deg,
                          (graphic,), joint.description)
            joints.append(joint)
            frames[osim.child_body] = f"{joint.name}.{graphic.name}"
            body_in_joint[osim.child_body] = (joint.name, child_frame)
        for dependent, coupler in self.couplers.items():
            if dependent in self.carried:
                self.coupled_carrier(dependent, coupler)
        try:
            body = Body(self.name, tuple(joints), couplings=tuple(self.couplings),
                        description=f"Imported from {self.model.path.name} ({self.model.name}, OpenSim version "
                                    f"{self.model.version}) by rigbridge import-osim.")
        except ModelError as e:
            raise OsimImportError(f"{self.model.path}: the imported body is not a valid rigbridge body: {e}") from None
        return self.with_driven_ranges(body), frames

    def joint(self, osim: OsimJoint, parent: str, body_frame: np.ndarray) -> tuple[Joint, np.ndarray]:
        what = f"joint {osim.name!r}"
        rotations = [a for a in osim.axes if a.rotation]
        translations = [a for a in osim.axes if not a.rotation]
        for axis in osim.axes:
            if len(axis.coordinates) > 1:
                raise self.src.error(axis.element, f"{what}, axis {axis.name!r}: a function of "
                                                   f"{len(axis.coordinates)} coordinates has no rigbridge form")
            if not axis.coordinates and not isinstance(axis.function, Constant):
                raise self.src.error(axis.element, f"{what}, axis {axis.name!r}: a function of no coordinate "
                                                   "must be a Constant")
        for axis in osim.axes:  # a coordinate no Dof can carry is reported at its first axis
            if axis.coordinates and axis.coordinates[0] not in self.carried | self.followed | self.displaced:
                self.as_function_of_dof(axis.coordinates[0], axis.function, 1.0, f"{what}, axis {axis.name!r}",
                                        axis.element)
        # Constant translations are part of the placement (translations commute).
        # OpenSim moves along the unit vector of an axis, however long it is written.
        fixed = sum((a.function.value * _unit(a.direction) for a in translations if not a.coordinates),
                    np.zeros(3))
        placement = body_frame @ osim.parent_offset @ _homogeneous(translation=fixed)
        moving = [a for a in rotations if a.coordinates]
        first_rotation = rotations.index(moving[0]) if moving else None
        leading_fixed = any(not a.coordinates and a.function.value for a in rotations[:first_rotation or 0])
        host = None
        if moving and not leading_fixed and self.is_carrier(moving[0]):
            host = moving[0]
        dofs: list[Dof] = []
        sliding: dict[int, tuple[Curve, str]] = {}
        for axis in translations:
            if not axis.coordinates:
                continue
            (coordinate,) = axis.coordinates
            place = _unit_axis(axis.direction)
            if (host is not None and coordinate == host.coordinates[0] and place is not None
                    and place[0] not in sliding):
                _, curve = self.as_function_of_dof(coordinate, axis.function, MM_PER_M * place[1], what, axis.element)
                sliding[place[0]] = (curve, axis.name)
                continue
            dofs.append(self.dof(osim, axis, DofKind.TRANSLATION, np.eye(4)))
        pending = np.eye(4)
        for axis in rotations:
            if not axis.coordinates:
                if axis.function.value:
                    pending = pending @ _homogeneous(_rotation3(axis.direction, axis.function.value))
                continue
            dof = self.dof(osim, axis, DofKind.ROTATION, pending)
            if axis is host and sliding:
                curves = [sliding.get(k, (Constant(0.0), ""))[0] for k in range(3)]
                dof = _with_sliding(dof, SlidingCurve(Curve3(*curves), CurveInput.VALUE))
            dofs.append(dof)
            pending = np.eye(4)
        translation_mm, rotation_deg = _placement_mm(placement)
        n_rot = sum(d.kind is DofKind.ROTATION for d in dofs)
        n_trans = len(dofs) - n_rot
        kind = (JointType.FIXED if not dofs else
                JointType.PLANE if n_trans else
                (JointType.UNIAXIAL, JointType.BIAXIAL, JointType.POLYAXIAL)[n_rot - 1])
        description = f"OpenSim {osim.type} {osim.name!r}: {osim.parent_body} -> {osim.child_body}"
        try:
            joint = Joint(rigbridge_name(osim.name), kind, tuple(dofs), parent, translation_mm, rotation_deg,
                          description=description)
        except ModelError as e:
            raise self.src.error(osim.element, f"{what}: {e}") from None
        return joint, pending

    def is_carrier(self, axis: Axis) -> bool:
        carrier = self.carriers.get(axis.coordinates[0]) if axis.coordinates else None
        return carrier is not None and carrier[0] is axis

    def displacement_dof(self, osim: OsimJoint, axis: Axis, kind: DofKind, translation_mm, rotation_deg) -> Dof:
        """The Dof of a coordinate that moves only ``axis``, through a curve: its value is the
        axis's displacement, its range what the curve sweeps over the coordinate's range."""
        (coordinate,) = axis.coordinates
        _, c = self.coordinates[coordinate]
        if not all(math.isfinite(v) for v in c.range):
            raise self.src.error(c.element, f"coordinate {coordinate!r} has no finite <range>: a rig needs one")
        k = self.factor(axis.rotation)
        sweep = np.asarray(axis.function(np.linspace(*c.range, _SAMPLES)), dtype=float) * k
        rest = float(axis.function((c.locked and c.default) or min(max(c.default, c.range[0]), c.range[1]))) * k
        low, high = (rest, rest) if c.locked else (float(sweep.min()), float(sweep.max()))
        self.notes.append(f"{coordinate} moves only axis {axis.name} of {osim.name}, through a "
                          f"{type(axis.function).__name__}: its Dof is that axis's displacement "
                          f"({_unit_name(kind)}), not {coordinate} itself")
        return self.make_dof(rigbridge_name(coordinate), kind, tuple(float(v) for v in axis.direction), low, high, rest,
                             translation_mm, rotation_deg,
                             f"OpenSim coordinate {coordinate!r} moves this axis through a curve; the Dof's value is "
                             "the axis's displacement", axis)

    def dof(self, osim: OsimJoint, axis: Axis, kind: DofKind, placement: np.ndarray) -> Dof:
        what = f"joint {osim.name!r}, axis {axis.name!r}"
        (coordinate,) = axis.coordinates
        translation_mm, rotation_deg = _placement_mm(placement)
        direction = tuple(float(v) for v in axis.direction)
        if self.displaced.get(coordinate) is axis:
            return self.displacement_dof(osim, axis, kind, translation_mm, rotation_deg)
        if self.is_carrier(axis):
            _, c = self.coordinates[coordinate]
            carried = self.carried[coordinate]
            ends = sorted(carried.scale * v + carried.shift for v in c.range)
            if not all(math.isfinite(v) for v in ends):
                raise self.src.error(c.element, f"coordinate {coordinate!r} has no finite <range>: a rig needs one")
            low, high = ends
            rest = carried.scale * c.default + carried.shift
            if c.locked:
                low = high = rest
                self.notes.append(f"{coordinate} is locked in the model: its Dof is fixed at {rest:g} "
                                  f"{_unit_name(kind)}")
            elif not low <= rest <= high:
                self.notes.append(f"{coordinate}: default {rest:g} lies outside its range; rest moved into it")
                rest = min(max(rest, low), high)
            if not c.clamped and not c.locked and coordinate not in self.couplers:
                self.notes.append(f"{coordinate} is not clamped in the model; its range {low:g}..{high:g} "
                                  f"{_unit_name(kind)} is a hard limit here")
            description = f"OpenSim coordinate {coordinate!r}"
            if self.carriers[coordinate][1] < 0:  # the Dof turns about the reversed axis
                direction = tuple(-v for v in direction)
            if carried.scale != self.factor(axis.rotation) or carried.shift:
                description += f" q (radians or metres): this Dof's value is {carried.scale:g} q + {carried.shift:g}"
                self.notes.append(f"{coordinate}: its Dof's value is {carried.scale:g} q + {carried.shift:g}, not q "
                                  f"in {_unit_name(kind)} (the model moves axis {axis.name} by a LinearFunction of it)")
            return self.make_dof(rigbridge_name(coordinate), kind, direction, low, high, rest, translation_mm,
                                 rotation_deg, description, axis)
        y_factor = self.factor(axis.rotation)
        driver, curve = self.as_function_of_dof(coordinate, axis.function, y_factor, what, axis.element)
        name = rigbridge_name(axis.name)
        self.couplings.append(Coupling(_dof_key(osim.name, axis.name), driver, curve, CurveInput.VALUE))
        return self.make_dof(name, kind, direction, 0.0, 0.0, 0.0, translation_mm, rotation_deg,
                             f"OpenSim axis {axis.name!r}, a function of {coordinate!r}: driven (its range is "
                             "what the curve sweeps)", axis)

    def make_dof(self, name, kind, direction, low, high, rest, translation_mm, rotation_deg, description, axis) -> Dof:
        try:
            return Dof(name, kind, direction, low, high, rest, translation_mm=translation_mm,
                       rotation_deg=rotation_deg, description=description)
        except ModelError as e:
            raise self.src.error(axis.element, str(e)) from None

    def coupled_carrier(self, dependent: str, coupler) -> None:
        """A constraint between two coordinates that both have Dofs: a Coupling between them."""
        d, i = self.carried[dependent], self.carried.get(coupler.independent)
        if i is None:
            raise self.src.error(coupler.element, f"constraint {coupler.name!r}: {coupler.independent!r} moves no "
                                                  "axis linearly, so it has no Dof to follow")
        curve = coupler.function.reparametrised(i.scale, i.shift, d.scale, d.shift)
        self.couplings.append(Coupling(d.dof, i.dof, curve, CurveInput.VALUE))

    def with_driven_ranges(self, body: Body) -> Body:
        """Give every driven Dof the range its Coupling's curve sweeps over its driver's range
        (driven Dofs were made with 0..0, which a rig would clamp them to)."""
        couplings = {c.driven: c for c in body.couplings}
        order = [body.dof_names[i] for i in body._order]
        sweeps: dict[str, np.ndarray] = {}
        ranges: dict[str, tuple[float, float]] = {}
        for name in order:
            if name in couplings:
                c = couplings[name]
                x = sweeps[c.driver]
                y = np.asarray(c.curve(x), dtype=float)
                span = float(y.max() - y.min())
                margin = _DRIVEN_MARGIN * max(span, 1.0)
                ranges[name] = (float(y.min()) - margin, float(y.max()) + margin)
                sweeps[name] = y
            else:
                dof = body.dof(name)
                sweeps[name] = np.linspace(dof.min, dof.max, _SAMPLES)
        joints = []
        for joint in body.joints:
            dofs = []
            for dof in joint.dofs:
                key = f"{joint.name}.{dof.name}"
                if key in ranges:
                    low, high = ranges[key]
                    rest = float(np.clip(0.0, low, high))
                    dof = Dof(dof.name, dof.kind, dof.axis, low, high, rest, translation_mm=dof.translation_mm,
                              rotation_deg=dof.rotation_deg, sliding=dof.sliding, description=dof.description)
                dofs.append(dof)
            joints.append(Joint(joint.name, joint.type, tuple(dofs), joint.parent, joint.translation_mm,
                                joint.rotation_deg, joint.graphics, joint.description))
        return Body(body.name, tuple(joints), body.modifiers, body.couplings, body.description)

    def coordinate_dofs(self) -> dict[str, CoordinateDof]:
        found = {name: CoordinateDof(c.dof, c.scale, c.shift, driven=name in self.couplers)
                 for name, c in self.carried.items()}
        for name, axis in self.displaced.items():
            joint, _ = self.coordinates[name]
            found[name] = CoordinateDof(_dof_key(joint.name, name),
                                        curve=axis.function.rescaled(1.0, self.factor(axis.rotation)))
        return found

    # -- drawing --------------------------------------------------------------------------------

    def graphic(self, body: str, frame: np.ndarray) -> GraphicObject:
        """A built-in bone for an OpenSim body, placed exactly at the body's frame. OpenSim's
        own meshes (.vtp) are not read; the bone's length reaches the body's farthest joint."""
        reach = [np.linalg.norm(j.parent_offset[:3, 3]) for j in self.model.joints if j.parent_body == body]
        mass_center = self.model.mass_centers.get(body, np.zeros(3))
        length_mm = max(max(reach, default=0.0), 2.0 * float(np.linalg.norm(mass_center)), 0.03) * MM_PER_M
        shape = _shape_for(body)
        width, depth = _PROPORTIONS.get(shape, (0.14, 0.14))
        size_mm = (round(length_mm, 1), round(max(width * length_mm, 10.0), 1), round(max(depth * length_mm, 10.0), 1))
        translation_mm, rotation_deg = _placement_mm(frame)
        return GraphicObject(rigbridge_name(body), shape=shape, size_mm=size_mm, translation_mm=translation_mm,
                             rotation_deg=rotation_deg)


# Width and depth of a drawn bone as fractions of its length (the bundled knee's patella is
# 45 x 20 x 40 mm); other bones are drawn slender.
_PROPORTIONS = {"patella": (0.45, 0.9), "pelvis": (0.8, 1.2), "thorax": (0.6, 0.5), "skull": (0.8, 0.9),
                "hand": (0.45, 0.15), "talus": (0.8, 0.6), "calcaneus": (0.5, 0.4), "toes": (0.8, 0.3)}
_SHAPE_ALIASES = {"calcn": "calcaneus", "torso": "thorax", "head": "skull"}


def _shape_for(body: str) -> str:
    """The built-in shape an OpenSim body's name calls for (femur_r -> femur), else a box."""
    stem = re.sub(r"_(r|l|right|left)$", "", body.lower())
    stem = _SHAPE_ALIASES.get(stem, stem)
    return stem if stem in SHAPES else "box"


def rigbridge_name(name: str) -> str:
    """An OpenSim name as a rigbridge name (letters, digits, _ and -, not starting with a digit)."""
    safe = re.sub(r"[^A-Za-z0-9_\-]", "_", name)
    return safe if _NAME.fullmatch(safe) else f"_{safe}"


def _dof_key(joint: str, dof: str) -> str:
    """"joint.dof" of an OpenSim joint and coordinate (or axis), as the body names them."""
    return f"{rigbridge_name(joint)}.{rigbridge_name(dof)}"


def _unit_name(kind: DofKind) -> str:
    return "deg" if kind is DofKind.ROTATION else "mm"


def _unit(direction) -> np.ndarray:
    d = np.asarray(direction, dtype=float)
    return d / np.linalg.norm(d)


def _with_sliding(dof: Dof, sliding: SlidingCurve) -> Dof:
    return Dof(dof.name, dof.kind, dof.axis, dof.min, dof.max, dof.rest, translation_mm=dof.translation_mm,
               rotation_deg=dof.rotation_deg, sliding=sliding, description=dof.description)


def convert(model: OsimModel, joints: list[str] | None = None, name: str | None = None) -> OsimImport:
    """The joints of ``model`` (all, or those named, with the body they hang from as the root)
    as a rigbridge Body."""
    if name is not None and not _NAME.fullmatch(name):
        raise OsimImportError(f"the body name {name!r} must start with a letter or _ and go on with letters, digits, "
                              "_ or -")
    converter = _Converter(model, joints, name or rigbridge_name(model.name))
    body, frames = converter.convert()
    renamed = sorted({n for n in _names_in(converter.joints) if rigbridge_name(n) != n})
    if renamed:
        converter.notes.append("OpenSim names that are not rigbridge names were changed: "
                               + ", ".join(f"{n!r} -> {rigbridge_name(n)!r}" for n in renamed))
    return OsimImport(body, frames, converter.coordinate_dofs(), converter.skipped, converter.notes,
                      converter.unselected)


def _names_in(joints: list[OsimJoint]) -> set[str]:
    """The OpenSim names that become rigbridge names: joints, coordinates, axes, bodies."""
    names: set[str] = set()
    for j in joints:
        names |= {j.name, j.parent_body, j.child_body} | {c.name for c in j.coordinates} | {a.name for a in j.axes}
    return names
