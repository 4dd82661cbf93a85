"""What a picture is of and how it is framed: the subject, the view, the camera, the ground. GL-free.

A picture has a *subject*, the bones it is about, drawn in bone colour and framed; *context*,
bones drawn pale beside it and left out of the framing; and hidden bones, not drawn at all.
docs/preview.md ("Framing") says the same for users.

- ``focus="wrist"`` (``--focus wrist``): the subject is the joint and what it moves: its
  bones, its descendants' bones, and the bones of the joints its Dofs drive through Couplings
  (the knee's patella follows femur_tibia.flexion). The context is what it articulates with:
  its parent's bones within ``CONTEXT_REACH_MM`` of its centre at rest (at least the nearest
  one) and any further ancestor's bones within that reach: the wrist's radius and ulna, the
  shoulder's scapula. Every other bone is hidden, the arm's thorax among them.
- Without a focus every bone is the subject, except the bones of a fixed root (a joint fixed
  in the world, without Dofs) that no child joint articulates with by the same test: they are
  hidden. That is the arm's thorax: a coil of rib hoops larger than the arm, 220 mm from the
  shoulder (the scapula is the bone the shoulder sits on and stays), moved by nothing in the
  model, and in front of the elbow from the iso view. ``--focus world_thorax`` or ``--only``
  naming the root brings it back. The knee's femur carries the tibia and stays.
- ``hide`` drops joints' bones (subject and context); ``only`` keeps those joints' bones only.

Overlays (frames, curves, limit arcs) are drawn for the subject's joints only, and a limit arc
seen edge-on (its axis within 15 degrees of the picture's plane: a line that shows no range) is
left out (``Scene.frame(facing=...)``).

The view. With a focus and no named view, the camera looks along the axis of the Dof that
matters, at the posture, so that Dof's motion and its limit arc lie in the picture's plane:
the Dof named after a dot (``wrist.flexion``: the hand side-on), else the joint's first
rotation Dof whose range a Modifier changes (the wrist's abduction, the Figure 8 arc: the hand
palm-on), else its first rotation Dof (the knee's flexion: from the side). The eye is on the
end of the axis that faces the ``iso`` view (front, right, above) at rest, the same end at every
posture. A pivot whose axis runs within ``PIVOT_DEG`` of its bones (pronation) would show them
end-on: the eye turns ``PIVOT_TILT_DEG`` off the axis, towards the iso view. When the ground is
drawn the eye stays ``GROUND_PITCH_DEG`` above the horizontal. A film looks along the axis
averaged over its postures. A joint without a rotation Dof, or a named view, keeps that view
(default ``iso``).

The framing (``Camera.framing``): the nearest camera from that direction that holds every
vertex of the subject, the context's vertices near a focused joint (within ``CONTEXT_FRAMED``
of the subject's size of its centre: the wrist shows with the end of the forearm) and every
overlay line drawn for it, at every posture of the picture
(a film: ``FRAMED_POSTURES`` of them, evenly spread), the subject reaching 1 / ``MARGIN`` of
the way to the tighter edge.

The ground lies right under the lowest bone drawn (subject or context) at those postures, a
grid around the subject's footprint. With a focus it is drawn only if the subject is what
the body stands on: the body stands on the floor (its lowest point at rest within ``STANDING``
of its height of y = 0) and the subject holds its lowest bone at rest (within ``RESTS_ON_MM``).
A hand, an elbow, the knee's patella float: no ground.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from rigbridge.errors import RigbridgeError
from rigbridge.model import Body, DofKind, JointType
from rigbridge.preview.camera import Camera, view_direction
from rigbridge.preview.mesh import Mesh

SUBJECT, CONTEXT = "subject", "context"
CONTEXT_REACH_MM = 30.0
CONTEXT_FRAMED = 0.2  # of the subject's size: how much of the context beside a focused joint is framed
MARGIN = 1.08
STANDING = 0.3
RESTS_ON_MM = 10.0
FRAMED_POSTURES = 24
PIVOT_DEG, PIVOT_TILT_DEG = 30.0, 60.0
GROUND_PITCH_DEG = 12.0
GROUND_MIN_SPAN_MM, GROUND_SPAN_FACTOR = 300.0, 1.25


class FramingError(RigbridgeError):
    """A focus, --hide or --only that names no joint (or Dof) of the body.

    Example: ``--focus hand`` on the arm, whose joint is ``wrist``; the message lists the joints.
    """


@dataclass(frozen=True)
class Subject:
    """What a picture is about: ``focus`` a joint ("wrist") or one of its rotation Dofs
    ("wrist.abduction"); ``hide`` and ``only`` joint names."""

    focus: str | None = None
    hide: tuple[str, ...] = ()
    only: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        object.__setattr__(self, "hide", _names(self.hide))
        object.__setattr__(self, "only", _names(self.only))


def _names(names: str | Sequence[str]) -> tuple[str, ...]:
    """"a,b" or ["a", "b"] -> ("a", "b")."""
    parts = names.split(",") if isinstance(names, str) else [p for n in names for p in n.split(",")]
    return tuple(p.strip() for p in parts if p.strip())


@dataclass(frozen=True)
class Ground:
    """A grid on the plane y = ``y_mm``, a square of ``span_mm`` centred on (x, z)."""

    y_mm: float
    centre_x_mm: float
    centre_z_mm: float
    span_mm: float


@dataclass(frozen=True)
class Selection:
    """A Subject resolved against a body: each drawn bone's role ("joint.graphic" -> SUBJECT or
    CONTEXT; a bone not in ``roles`` is hidden), the joints whose overlays are drawn, and the
    Dof whose axis the view looks along (its index; None: the named view)."""

    roles: Mapping[str, str]
    overlay_joints: frozenset[str]
    focus: str | None = None
    view_dof: int | None = None

    def keys(self, role: str) -> list[str]:
        return [k for k, r in self.roles.items() if r == role]


def select(body: Body, subject: Subject | None, meshes: Mapping[str, Mesh]) -> Selection:
    """Resolve ``subject`` against the body (its bones' ``meshes`` tell what touches what)."""
    subject = subject or Subject()
    joints = [j.name for j in body.joints]
    for name in (*subject.hide, *subject.only):
        if name not in joints:
            raise FramingError(f"body {body.name!r} has no joint {name!r}; its joints are " + ", ".join(joints))
    allowed = set(subject.only or joints) - set(subject.hide)
    world = _rest_vertices(body, meshes)
    focus, view_dof = _focus(body, subject.focus) if subject.focus else (None, None)
    roles: dict[str, str] = {}
    if focus is not None:
        moved = _moved_by(body, focus)
        for joint in body.joints:
            for graphic in joint.graphics:
                key = f"{joint.name}.{graphic.name}"
                if joint.name in moved:
                    roles[key] = SUBJECT
        centre = body.gims(body.rest_values)[body.joint_index(focus)][:3, 3]
        for key in _articulating(body, focus, centre, world):
            roles[key] = CONTEXT
        overlay = moved
    else:
        roles = {key: SUBJECT for key in world}
        root = body.joints[0]
        # A fixed root's bones that no child touches (an imported model's ground plate) are left
        # out, unless asked for or unless the root is all the body has to draw.
        alone = all(joint is root or not joint.graphics for joint in body.joints)
        if root.type is JointType.FIXED and not root.dofs and root.name not in subject.only and not alone:
            gims = body.gims(body.rest_values)
            touching: set[str] = set()
            for j, joint in enumerate(body.joints):
                if joint.parent == root.name:
                    touching |= _touching(root.name, gims[j][:3, 3], body, world)
            for graphic in root.graphics:
                key = f"{root.name}.{graphic.name}"
                if key not in touching:
                    roles.pop(key, None)
        overlay = set(joints)
    owner = {f"{j.name}.{g.name}": j.name for j in body.joints for g in j.graphics}
    roles = {k: r for k, r in roles.items() if owner[k] in allowed and k in meshes}  # a mesh left out: not drawn
    return Selection(roles, frozenset(overlay & allowed), focus, view_dof)


def _focus(body: Body, text: str) -> tuple[str, int | None]:
    """"wrist" or "wrist.abduction" -> (the joint, the index of the Dof the view looks along)."""
    names = [j.name for j in body.joints]
    name, _, dof_name = text.partition(".") if text not in names else (text, "", "")
    if name not in names:
        raise FramingError(f"--focus {text!r}: body {body.name!r} has no joint {name!r}; its joints are "
                           + ", ".join(names))
    joint = body.joint(name)
    if dof_name:
        dofs = [d.name for d in joint.dofs]
        if dof_name not in dofs:
            raise FramingError(f"--focus {text!r}: joint {name!r} has no Dof {dof_name!r}; its Dofs are "
                               + (", ".join(dofs) or "none"))
        if joint.dofs[dofs.index(dof_name)].kind is not DofKind.ROTATION:
            raise FramingError(f"--focus {text!r}: the view looks along a rotation Dof's axis; {text} slides")
        return name, body.dof_index(f"{name}.{dof_name}")
    rotations = [body.dof_index(f"{name}.{d.name}") for d in joint.dofs if d.kind is DofKind.ROTATION]
    modified = {body.dof_index(m.influenced) for m in body.modifiers}
    ordered = [i for i in rotations if i in modified] + [i for i in rotations if i not in modified]
    return name, (ordered[0] if ordered else None)


def _moved_by(body: Body, focus: str) -> set[str]:
    """The joint, its descendants, and the joints its Dofs drive (through Couplings), theirs too."""
    children: dict[str, list[str]] = {}
    for joint in body.joints:
        if joint.parent is not None:
            children.setdefault(joint.parent, []).append(joint.name)
    joint_of = {f"{j.name}.{d.name}": j.name for j in body.joints for d in j.dofs}
    driven: dict[str, set[str]] = {}
    for coupling in body.couplings:
        driven.setdefault(joint_of[coupling.driver], set()).add(joint_of[coupling.driven])
    moved: set[str] = set()
    todo = [focus]
    while todo:
        name = todo.pop()
        if name in moved:
            continue
        moved.add(name)
        todo += children.get(name, []) + sorted(driven.get(name, ()))
    return moved


def _rest_vertices(body: Body, meshes: Mapping[str, Mesh]) -> dict[str, np.ndarray]:
    gims = body.graphic_gims(body.rest_values)
    return {key: _apply(gims[key], meshes[key].positions) for key in gims if key in meshes}


def _touching(joint: str, centre: np.ndarray, body: Body, world: Mapping[str, np.ndarray]) -> set[str]:
    """The bones of ``joint`` that a joint centred at ``centre`` articulates with: those within
    CONTEXT_REACH_MM of it, and at least the nearest."""
    distances = {f"{joint}.{g.name}": float(np.min(np.linalg.norm(world[f"{joint}.{g.name}"] - centre, axis=1)))
                 for g in body.joint(joint).graphics if f"{joint}.{g.name}" in world}
    if not distances:
        return set()
    nearest = min(distances, key=distances.__getitem__)
    return {k for k, d in distances.items() if d <= CONTEXT_REACH_MM} | {nearest}


def _articulating(body: Body, focus: str, centre: np.ndarray, world: Mapping[str, np.ndarray]) -> set[str]:
    """The bones a focused joint articulates with: its parent's that touch it (at least the
    nearest), and every further ancestor's within CONTEXT_REACH_MM of its centre."""
    parent = body.joint(focus).parent
    found = _touching(parent, centre, body, world) if parent is not None else set()
    while parent is not None:
        for graphic in body.joint(parent).graphics:
            key = f"{parent}.{graphic.name}"
            if key in world and float(np.min(np.linalg.norm(world[key] - centre, axis=1))) <= CONTEXT_REACH_MM:
                found.add(key)
        parent = body.joint(parent).parent
    return found


def _apply(matrix: np.ndarray, points: np.ndarray) -> np.ndarray:
    return np.asarray(points, dtype=float) @ matrix[:3, :3].T + matrix[:3, 3]


# ---- the shot: camera and ground ---------------------------------------------------------------


@dataclass(frozen=True)
class Shot:
    camera: Camera
    ground: Ground | None


def spread(postures: np.ndarray, count: int = FRAMED_POSTURES) -> np.ndarray:
    """At most ``count`` of the postures (n, n_dofs), evenly spread, the first and last among them."""
    rows = np.atleast_2d(np.asarray(postures, dtype=float))
    if len(rows) <= count:
        return rows
    return rows[np.unique(np.linspace(0, len(rows) - 1, count).round().astype(int))]


def view_of(body: Body, selection: Selection, postures: np.ndarray, view: str | None) -> np.ndarray:
    """The direction from the subject towards the eye (see the module's docstring)."""
    if view is not None or selection.view_dof is None:
        return view_direction(view or "iso")
    return _mean_axis(body, selection, np.atleast_2d(postures), selection.view_dof)


def _mean_axis(body: Body, selection: Selection, rows: np.ndarray, i: int) -> np.ndarray:
    """Dof i's axis over the postures, averaged, from the end that faces the iso view at rest
    (turned off the bones' long axis for a pivot)."""
    towards = view_direction("iso")
    j = body.joint_index(selection.focus or "")
    local = np.asarray(body.dofs[i].axis, dtype=float)
    at_rest = body.dof_frames(body.rest_values)[0][i][:3, :3] @ local
    local = local if at_rest @ towards >= 0 else -local  # the end facing the iso view at rest, at every posture
    total = np.zeros(3)
    for row in rows:
        placed, _ = body.dof_frames(row)
        axis = placed[i][:3, :3] @ local
        axis = axis / np.linalg.norm(axis)
        along = body.gims(row)[j][:3, 1]  # the joint's bones hang along its -y
        if abs(float(axis @ along)) > np.cos(np.radians(PIVOT_DEG)):  # a pivot: not end-on
            across = towards - axis * float(towards @ axis)
            if np.linalg.norm(across) < 1e-6:
                across = np.cross(axis, [0.0, 0.0, 1.0] if abs(axis[2]) < 0.9 else [1.0, 0.0, 0.0])
            across = across / np.linalg.norm(across)
            tilt = np.radians(PIVOT_TILT_DEG)
            axis = np.cos(tilt) * axis + np.sin(tilt) * across
        total += axis
    if np.linalg.norm(total) < 1e-6:  # opposite ends over a film cancel out: the first posture's
        return _mean_axis(body, selection, rows[:1], i)
    return total / np.linalg.norm(total)


def shoot(scene, postures: np.ndarray, *, view: str | None = None, overlays=None, aspect: float = 16 / 9,
          fov_deg: float = 30.0, margin: float = MARGIN) -> Shot:
    """The camera and ground for a picture of ``scene`` (a rigbridge.preview.scene.Scene, with
    its Selection) at these postures (one, or (n, n_dofs) for a film)."""
    from rigbridge.preview.scene import NO_OVERLAYS

    rows = spread(postures)
    selection: Selection = scene.selection
    subject, context = selection.keys(SUBJECT), selection.keys(CONTEXT)
    framed = subject or context or list(scene.meshes)
    ground = ground_of(scene, rows, subject, context)
    direction = view_of(scene.body, selection, rows, view)
    if view is None and selection.view_dof is not None and ground is not None:
        direction = _above(direction, GROUND_PITCH_DEG)
    points = [scene.points(rows, framed)]
    if selection.focus is not None and subject and context:
        points.append(_context_near_joint(scene, rows, points[0], context, selection.focus))
    for row in rows:
        for line, _ in scene.frame(row, overlays or NO_OVERLAYS, facing=direction).segments:
            points.append(line)
    camera = Camera.framing(np.vstack(points), direction, aspect=aspect, fov_deg=fov_deg, margin=margin)
    return Shot(camera, ground)


def _context_near_joint(scene, rows: np.ndarray, subject_points: np.ndarray, context: list[str],
                        joint: str) -> np.ndarray:
    """The context's vertices within CONTEXT_FRAMED of the subject's size from the focused
    joint's centre, at each posture: framed too, so the joint shows with the end of the bone it
    turns on (the wrist with the end of the forearm), not on the picture's edge."""
    reach = CONTEXT_FRAMED * float(np.ptp(subject_points, axis=0).max())
    index = [j.name for j in scene.body.joints].index(joint)
    near = []
    for row in rows:
        centre = scene.body.gims(row)[index][:3, 3]
        around = scene.points(row, context)
        near.append(around[np.linalg.norm(around - centre, axis=1) <= reach])
    return np.vstack(near) if near else np.zeros((0, 3))


def _above(direction: np.ndarray, degrees: float) -> np.ndarray:
    """The direction raised to at least ``degrees`` above the horizontal, its azimuth kept."""
    level = np.array([direction[0], 0.0, direction[2]])
    if np.linalg.norm(level) < 1e-9 or direction[1] >= np.sin(np.radians(degrees)):
        return direction
    level = level / np.linalg.norm(level)
    return np.cos(np.radians(degrees)) * level + np.array([0.0, np.sin(np.radians(degrees)), 0.0])


def ground_of(scene, rows: np.ndarray, subject: list[str], context: list[str]) -> Ground | None:
    """Where the ground lies (see the module's docstring), or None for none."""
    drawn = subject + context
    if not drawn:
        return None
    body = scene.body
    if scene.selection.focus is not None and subject:
        everything = scene.points(body.rest_values, list(scene.meshes))
        low, high = everything.min(axis=0), everything.max(axis=0)
        stands = abs(low[1]) <= STANDING * max(high[1] - low[1], 1.0)
        rests_on = scene.points(body.rest_values, subject)[:, 1].min() <= low[1] + RESTS_ON_MM
        if not (stands and rests_on):
            return None
    y = float(scene.points(rows, drawn)[:, 1].min())
    footprint = scene.points(rows, subject or drawn)
    low, high = footprint.min(axis=0), footprint.max(axis=0)
    span = max(high[0] - low[0], high[2] - low[2], GROUND_MIN_SPAN_MM) * GROUND_SPAN_FACTOR
    return Ground(y, float(low[0] + high[0]) / 2, float(low[2] + high[2]) / 2, float(span))
