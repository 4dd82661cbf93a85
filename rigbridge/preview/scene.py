"""The scene of a body at a posture: what to draw and where, GL-free (the renderer draws it).

Bones are the body's graphic objects, each at its GIM: a procedural shape (rigbridge.preview
.shapes) or a mesh file the body names (relative to the body file). Overlays, each switchable:

- ``frames``: the axes of every joint frame and every Dof frame (x red, y green, z blue);
- ``curves``: each sliding Dof's curve (the path its axis slides along) with the point where
  the axis is now;
- ``limits``: for each rotation Dof an arc over its static range, the comfortable part in
  green, the effective range (after Modifiers, at this posture) in orange, and a spoke at the
  present angle: drag an influencer and the orange arc of the Dof it limits moves.

A posture the model forbids shows where: the bones of a joint with a Dof outside its effective
range (or with none) are drawn in OUTSIDE red. Overlays are drawn for the joints of the
picture's subject only. A ghost (the measured posture
of a rig) is drawn translucent beside the commanded one, outlined (the renderer draws its
rim in GHOST_OUTLINE) so that it shows where it lies exactly in the bones.

What is drawn is the scene's Selection (rigbridge.preview.framing): the subject's bones in bone
colour, its context pale, the rest hidden; with no Subject, every bone but a fixed root's bones
that no joint articulates with (the arm's thorax).
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from rigbridge.errors import FileFormatError, RigbridgeWarning
from rigbridge.model import Body, DofKind
from rigbridge.model.dof import CurveInput
from rigbridge.preview.framing import CONTEXT, Ground, Selection, Subject, select
from rigbridge.preview.mesh import Mesh
from rigbridge.preview.meshfile import load_mesh
from rigbridge.preview.shapes import SHAPES, shape_mesh

RGBA = tuple[float, float, float, float]
BONE: RGBA = (0.91, 0.87, 0.76, 1.0)
CARTILAGE: RGBA = (0.86, 0.62, 0.60, 1.0)  # menisci
OUTSIDE: RGBA = (0.88, 0.22, 0.16, 1.0)  # the bones a Dof outside its effective range moves
CONTEXT_FADE = 0.6  # context bones (beside the subject) are drawn this much of the way to the background
GHOST: RGBA = (0.35, 0.55, 1.0, 0.35)
GHOST_OUTLINE: RGBA = (0.15, 0.35, 0.95, 1.0)  # its rim, out of the bones it lies in
AXES: tuple[RGBA, RGBA, RGBA] = ((0.9, 0.2, 0.2, 1.0), (0.2, 0.75, 0.25, 1.0), (0.25, 0.4, 0.95, 1.0))
STATIC_RANGE: RGBA = (0.55, 0.55, 0.6, 1.0)
COMFORT: RGBA = (0.2, 0.75, 0.3, 1.0)
EFFECTIVE: RGBA = (1.0, 0.55, 0.1, 1.0)
NOW: RGBA = (0.12, 0.12, 0.16, 1.0)  # dark: it must show on bone and on OUTSIDE red alike
CURVE: RGBA = (0.75, 0.2, 0.8, 1.0)
JOINT_AXES_MM, DOF_AXES_MM = 60.0, 35.0
ARC_SAMPLES, CURVE_SAMPLES = 48, 64
EDGE_ON = float(np.sin(np.radians(15.0)))  # an arc whose axis is this near the picture's plane is a line
CARTILAGE_SHAPES = ("meniscus",)
OVERLAYS = ("frames", "curves", "limits")


@dataclass(frozen=True)
class Overlays:
    frames: bool = False
    curves: bool = False
    limits: bool = False

    @classmethod
    def parse(cls, text: str) -> Overlays:
        """"frames,limits" -> Overlays(frames=True, limits=True); "all", "none" too."""
        names = {n.strip() for n in text.split(",") if n.strip()}
        if names == {"all"}:
            names = set(OVERLAYS)
        names.discard("none")
        unknown = names - set(OVERLAYS)
        if unknown:
            raise ValueError(f"unknown overlay {sorted(unknown)[0]!r}; overlays: {', '.join(OVERLAYS)}, all, none")
        return cls(**{n: True for n in names})


NO_OVERLAYS = Overlays()
LIMITS_ONLY = Overlays(limits=True)


@dataclass(frozen=True)
class Item:
    """One mesh to draw: which (``mesh`` key), where (4x4), in which colour; ``pick`` tells
    objects apart in an id render (0 is nothing)."""

    mesh: str
    matrix: np.ndarray
    color: RGBA
    pick: int
    fade: float = 0.0  # towards the background: context bones are pale
    ghost: bool = False  # a rig's measured posture: drawn outlined and translucent


@dataclass
class Frame:
    """Everything to draw for one posture: meshes, then line segments (pairs of points)."""

    items: list[Item] = field(default_factory=list)
    segments: list[tuple[np.ndarray, RGBA]] = field(default_factory=list)  # (2k, 3) points, colour
    ground: Ground | None = None  # where the renderer lays the grid; None: no grid

    def line(self, points: np.ndarray, color: RGBA) -> None:
        """A polyline as segments."""
        points = np.asarray(points, dtype=float)
        if len(points) >= 2:
            self.segments.append((np.repeat(points, 2, axis=0)[1:-1], color))


class Scene:
    """The meshes of a body (built once) and the frame of any posture. ``subject`` says what the
    pictures are about (rigbridge.preview.framing.Subject: a focus, joints hidden or kept);
    ``ground`` is where the grid lies (``preview.framing.shoot`` sets it for a picture; by
    default right under the lowest drawn bone at rest)."""

    def __init__(self, body: Body, base_dir: str | Path | None = None, detail: int = 1,
                 subject: Subject | None = None):
        self.body = body
        self.meshes: dict[str, Mesh] = {}
        self.names: list[str] = []  # pick id - 1 -> "joint.graphic"
        self._colors: dict[str, RGBA] = {}
        self._ground: Ground | None = None
        self._ground_set = False
        for joint in body.joints:
            for graphic in joint.graphics:
                key = f"{joint.name}.{graphic.name}"
                mesh = self._mesh_of(joint.name, graphic, base_dir, detail)
                if mesh is None:
                    continue  # a mesh file that cannot be read, and no sketch: left out, said once
                self.meshes[key] = mesh
                self.names.append(key)
                self._colors[key] = CARTILAGE if graphic.shape in CARTILAGE_SHAPES else BONE
        self.selection: Selection = select(body, subject, self.meshes)
        self._dof_joint = [joint.name for joint in body.joints for _ in joint.dofs]
        self._fades = {key: CONTEXT_FADE if role == CONTEXT else 0.0 for key, role in self.selection.roles.items()}

    @property
    def ground(self) -> Ground | None:
        """The grid every frame carries (None: no grid). By default under the drawn bones at rest."""
        if not self._ground_set:
            drawn = list(self.selection.roles) or list(self.meshes)
            low, high = self.bounds(self.body.rest_values, drawn)
            span = max(high[0] - low[0], high[2] - low[2], 400.0) * 1.5
            self._ground = Ground(self.ground_y_mm, float(low[0] + high[0]) / 2, float(low[2] + high[2]) / 2, span)
            self._ground_set = True
        return self._ground

    @ground.setter
    def ground(self, ground: Ground | None) -> None:
        self._ground, self._ground_set = ground, True

    def shows_overlays_of(self, dof_index: int) -> bool:
        return self._dof_joint[dof_index] in self.selection.overlay_joints

    @staticmethod
    def _mesh_of(joint_name: str, graphic, base_dir: str | Path | None, detail: int) -> Mesh | None:
        """The graphic's mesh; its sketch (shape) if the mesh file cannot be read; None if it has
        no sketch either (an imported body's extra bone, such as Rajagopal's fibula, opened where
        its meshes are not): both said once a file."""
        if graphic.mesh:
            path = Path(graphic.mesh)
            path = path if path.is_absolute() or base_dir is None else Path(base_dir) / path
            try:
                return _scaled(load_mesh(path), graphic.mesh_scale)
            except FileFormatError as e:
                _warn_sketch(path, graphic.shape, e)  # the shape is the sketch the body gave for this case
                if not graphic.shape:
                    return None
        # Left limbs and lateral menisci are the mirror images of the shapes' right/medial ones.
        left = joint_name.endswith(("_l", "_left")) or graphic.name.endswith(("_l", "_left"))
        mirror = left != ("lateral" in graphic.name)
        shape = graphic.shape or "box"
        if shape not in SHAPES:  # a body file may name a shape this version does not draw
            _warn_shape(f"{joint_name}.{graphic.name}", shape)
            shape = "box"
        return shape_mesh(shape, graphic.size_mm, mirror=mirror, detail=detail)

    def pick_id(self, name: str) -> int:
        return self.names.index(name) + 1

    # ---- one posture --------------------------------------------------------------------

    def frame(self, values: np.ndarray, overlays: Overlays = NO_OVERLAYS, ghost: np.ndarray | None = None,
              facing: np.ndarray | None = None) -> Frame:
        """What to draw at this posture. ``facing`` (the direction towards the camera): limit
        arcs seen edge-on from there, lines that show no range, are left out."""
        values = np.asarray(values, dtype=float)
        out = Frame(ground=self.ground)
        drawn = self.selection.roles
        outside = self.joints_outside(values)
        for key, matrix in self.body.graphic_gims(values).items():
            if key in drawn:
                color = OUTSIDE if key.partition(".")[0] in outside else self._colors[key]
                out.items.append(Item(key, matrix, color, self.pick_id(key), self._fades[key]))
        if ghost is not None:
            ghost = np.where(np.isfinite(ghost), ghost, values)
            for key, matrix in self.body.graphic_gims(ghost).items():
                if key in drawn:
                    out.items.append(Item(key, matrix, GHOST, 0, ghost=True))
        if overlays.frames or overlays.curves or overlays.limits:
            placed, moved = self.body.dof_frames(values)
            if overlays.frames:
                self._frames(out, values, moved)
            if overlays.curves:
                self._curves(out, values, placed)
            if overlays.limits:
                self._limits(out, values, placed, facing)
        return out

    def joints_outside(self, values: np.ndarray) -> set[str]:
        """The joints with a Dof outside its effective range at this posture, or with none
        (what Posture.violations and Posture.infeasible name)."""
        r = self.body.plan.resolve(np.asarray(values, dtype=float).tolist())  # one posture: the plain-float plan
        return {self._dof_joint[i] for i, (v, lo, hi) in enumerate(zip(r.values, r.lower, r.upper))
                if not (lo <= hi and lo <= v <= hi)}

    @property
    def ground_y_mm(self) -> float:
        """Where the default ground lies: right under the lowest drawn bone at rest (rounded
        down to 10 mm), not on a floor the body does not reach (the knee's tibia ends 104 mm up)."""
        low, _ = self.bounds(self.body.rest_values, list(self.selection.roles) or None)
        return float(np.floor(low[1] / 10.0) * 10.0)

    def points(self, values: np.ndarray, keys: list[str]) -> np.ndarray:
        """The vertices (n, 3) of these bones at this posture (or these postures: (n, n_dofs))."""
        rows = np.atleast_2d(np.asarray(values, dtype=float))
        gims = self.body.graphic_gims(rows)
        out = []
        for key in keys:
            positions = self.meshes[key].positions.astype(float)
            for m in gims[key]:
                out.append(positions @ m[:3, :3].T + m[:3, 3])
        return np.vstack(out) if out else np.zeros((0, 3))

    def view_bounds(self, values: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """What a camera should show: the drawn meshes and the ground beneath them (the box
        ``Camera.fitted`` takes; ``preview.framing.shoot`` frames the subject more tightly)."""
        low, high = self.bounds(values, list(self.selection.roles) or None)
        low, high = low.copy(), high.copy()
        if self.ground is not None:
            low[1] = min(low[1], self.ground.y_mm)
        return low, high

    def bounds(self, values: np.ndarray, keys: list[str] | None = None) -> tuple[np.ndarray, np.ndarray]:
        """The box around every mesh (or these: "joint.graphic") at this posture (or these
        postures: (n, n_dofs))."""
        rows = np.atleast_2d(np.asarray(values, dtype=float))
        lows, highs = [], []
        for row in rows:
            for key, matrix in self.body.graphic_gims(row).items():
                if keys is not None and key not in keys:
                    continue
                low, high = self.meshes[key].bounds()
                corners = np.array([[x, y, z, 1.0] for x in (low[0], high[0]) for y in (low[1], high[1])
                                    for z in (low[2], high[2])])
                world = corners @ matrix.T
                lows.append(world[:, :3].min(axis=0))
                highs.append(world[:, :3].max(axis=0))
        if not lows:
            return np.full(3, -100.0), np.full(3, 100.0)
        return np.min(lows, axis=0), np.max(highs, axis=0)

    # ---- overlays -----------------------------------------------------------------------

    def _frames(self, out: Frame, values: np.ndarray, moved: np.ndarray) -> None:
        for joint, gim in zip(self.body.joints, self.body.gims(values)):
            if joint.name in self.selection.overlay_joints:
                _axes(out, gim, JOINT_AXES_MM)
        for i, frame in enumerate(moved):
            if self.shows_overlays_of(i):
                _axes(out, frame, DOF_AXES_MM)

    def _curves(self, out: Frame, values: np.ndarray, placed: np.ndarray) -> None:
        for i, dof in enumerate(self.body.dofs):
            if dof.sliding is None or not self.shows_overlays_of(i):
                continue
            if dof.sliding.input is CurveInput.PARAM:
                s, now = np.linspace(0.0, 1.0, CURVE_SAMPLES), float(dof.static_param(values[i]))
            else:
                s, now = np.linspace(dof.min, dof.max, CURVE_SAMPLES), values[i]
            path = np.asarray(dof.sliding.path(s), dtype=float).reshape(-1, 3)
            out.line(_apply(placed[i], path), CURVE)
            point = _apply(placed[i], np.asarray(dof.sliding.path(np.array([now])), dtype=float).reshape(1, 3))[0]
            _cross(out, point, 6.0, CURVE)

    def _limits(self, out: Frame, values: np.ndarray, placed: np.ndarray, facing: np.ndarray | None = None) -> None:
        resolved = self.body.resolve(values[None, :])
        for i, dof in enumerate(self.body.dofs):
            if dof.kind is not DofKind.ROTATION or dof.max <= dof.min or not self.shows_overlays_of(i):
                continue
            centre, axis, spoke = self._arc_basis(placed[i], dof, values[i])
            if facing is not None and abs(float(axis @ facing)) < EDGE_ON:
                continue
            radius = self._arc_radius(i)
            arc = _ArcDrawer(out, centre, axis, spoke, radius)
            arc.draw(dof.min, dof.max, STATIC_RANGE, 1.0)
            if dof.comfort_min > dof.min or dof.comfort_max < dof.max:  # else comfort is the whole range
                arc.draw(dof.comfort_min, dof.comfort_max, COMFORT, 1.04)
            low, high = float(resolved.lower[0, i]), float(resolved.upper[0, i])
            if low <= high and (low > dof.min + 1e-9 or high < dof.max - 1e-9):
                arc.draw(low, high, EFFECTIVE, 1.08)
            arc.spoke(values[i], NOW)

    def _arc_basis(self, placed: np.ndarray, dof, value: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Where the axis passes (after sliding), its direction, and the direction of angle 0."""
        offset = np.zeros(3)
        if dof.sliding is not None:
            s = value if dof.sliding.input is CurveInput.VALUE else float(dof.static_param(value))
            offset = np.asarray(dof.sliding.path(np.array([s])), dtype=float).reshape(3)
        centre = _apply(placed, offset[None, :])[0]
        axis = placed[:3, :3] @ np.asarray(dof.axis)
        down = placed[:3, :3] @ np.array([0.0, -1.0, 0.0])  # bones hang along -y
        spoke = down - axis * float(down @ axis)
        if np.linalg.norm(spoke) < 1e-6:
            spoke = placed[:3, :3] @ np.array([1.0, 0.0, 0.0])
            spoke = spoke - axis * float(spoke @ axis)
        return centre, axis, spoke / np.linalg.norm(spoke)

    def _arc_radius(self, dof_index: int) -> float:
        """A third of the length of the bones the Dof moves, so arcs sit beside them."""
        name = self.body.dof_names[dof_index].split(".")[0]
        lengths = [g.size_mm[0] for g in self.body.joint(name).graphics if g.shape]
        return float(np.clip(max(lengths, default=150.0) / 3, 25.0, 120.0))


class _ArcDrawer:
    def __init__(self, out: Frame, centre: np.ndarray, axis: np.ndarray, zero: np.ndarray, radius: float):
        self.out, self.centre, self.axis, self.zero, self.radius = out, centre, axis, zero, radius
        self.ninety = np.cross(axis, zero)

    def _point(self, angle_deg: np.ndarray | float, scale: float) -> np.ndarray:
        a = np.radians(np.atleast_1d(angle_deg))[:, None]
        return self.centre + self.radius * scale * (np.cos(a) * self.zero + np.sin(a) * self.ninety)

    def draw(self, low: float, high: float, color: RGBA, scale: float) -> None:
        if high > low:
            self.out.line(self._point(np.linspace(low, high, ARC_SAMPLES), scale), color)

    def spoke(self, angle: float, color: RGBA) -> None:
        self.out.line(np.vstack([self.centre, self._point(angle, 1.12)]), color)


class MeshFallbackWarning(RigbridgeWarning):
    """A mesh file could not be read: its graphic's shape is drawn in its place, or, without
    one, the graphic is left out; or a shape has no built-in mesh: a box is drawn."""


_warned: set[str] = set()  # mesh files and shape names already reported: one message each a process


def _warn_once(key: str, message: str) -> None:
    if key not in _warned:
        _warned.add(key)
        warnings.warn(message, MeshFallbackWarning, stacklevel=4)


def _warn_sketch(path: Path, shape: str | None, error: FileFormatError) -> None:
    instead = f"drawing the {shape!r} sketch in place of" if shape else "leaving out (it has no sketch)"
    _warn_once(f"mesh {path.resolve()}", f"{instead} the mesh {error}")


def _warn_shape(key: str, shape: str) -> None:
    _warn_once(f"shape {shape}", f"{key}: no built-in shape {shape!r}: drawing a box in its place (the shapes: "
               f"{', '.join(SHAPES)})")


def _scaled(mesh: Mesh, scale) -> Mesh:
    """The mesh with its coordinates times ``scale`` (x, y, z): millimetres in the object's frame."""
    factors = np.asarray(scale, dtype=np.float64).reshape(3)
    if np.array_equal(factors, np.ones(3)):
        return mesh
    return mesh.transformed(np.diag([*factors, 1.0]))


def _apply(matrix: np.ndarray, points: np.ndarray) -> np.ndarray:
    return points @ matrix[:3, :3].T + matrix[:3, 3]


def _axes(out: Frame, frame: np.ndarray, length: float) -> None:
    origin = frame[:3, 3]
    for k, color in enumerate(AXES):
        out.line(np.vstack([origin, origin + frame[:3, k] * length]), color)


def _cross(out: Frame, point: np.ndarray, size: float, color: RGBA) -> None:
    for k in range(3):
        step = np.zeros(3)
        step[k] = size
        out.line(np.vstack([point - step, point + step]), color)
