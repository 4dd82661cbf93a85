"""Built-in bone shapes for the preview: procedural meshes at teaching scale. numpy only, no GL.

Every shape is drawn in its graphic object's own frame, as docs/body-format.md describes it: the
origin at the joint, the bone hanging from it along -y. ``size_mm`` is (length along -y, width
along x, depth along z). The bundled bodies use OpenSim's frames, x anterior, y superior, z to the
right, so for a right limb +z is lateral and -z medial; every shape is a RIGHT bone (and the
meniscus the medial one of a right knee) unless ``mirror=True``.

Fitting the box. Each shape is designed in millimetres at a reference size and then scaled along
each axis so that it fills its box: its largest |x| is width / 2 and its largest |z| is depth / 2
(the box is centred on the joint's y axis), and its lowest y is -length. Bones whose joint sits in
a ball head (femur, humerus) or behind a hook (ulna) reach a little above y = 0: at most
``OVERHANG`` x length (6 %). The meniscus is the one shape that does not hang: see ``meniscus``.

Frames that the bundled bodies turn. The foot bones (talus, calcaneus, toes) are placed rotated
90 degrees about z, so in their own frames -y points forwards (anterior) and +x upwards: their
width is their height. The clavicle is turned so that its -y runs laterally, +x stays anterior
and +z points up. The radius and the hand hang from the radioulnar joint, whose frame is turned
to the anatomical position: +x is palmar (volar) and +z radial (the thumb's side).

Two shapes are not bones: ``box`` (a plain box filling its size, for a graphic with neither shape
nor mesh) and ``forearm`` (ulna and radius side by side in the anatomical position, +z lateral,
as docs/body-format.md's example draws the forearm as one graphic).

Build. A shape is a union of closed parts: sweeps (a cross-section carried along a spline, the
general case of a surface of revolution), ellipsoids, capsules and hoops (tubes along closed
curves). Parts overlap; each one is closed, wound counter-clockwise seen from outside (positive
volume) and carries smooth, area-weighted outward normals. ``detail`` multiplies the number of
segments around and along every part (triangle counts grow as detail squared).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import numpy as np

from rigbridge.preview.mesh import Mesh, signed_volume, vertex_normals

__all__ = ["OVERHANG", "SHAPES", "shape_mesh"]

OVERHANG = 0.06  # the most a shape rises above y = 0, as a fraction of its length


# ---- building blocks ------------------------------------------------------------------------


class _Q:
    """Segment counts at a level of detail."""

    def __init__(self, detail: int):
        self.detail = detail

    def k(self, base: int) -> int:  # around a part
        return max(6, base * self.detail)

    def n(self, base: int) -> int:  # along a part
        return max(3, base * self.detail)


def _part(positions: np.ndarray, triangles: np.ndarray) -> Mesh:
    """A closed part: wound outwards (flipped if its volume came out negative), smooth normals."""
    positions = np.asarray(positions, dtype=np.float64)
    triangles = np.asarray(triangles, dtype=np.int64)
    centred = Mesh(positions - positions.mean(axis=0), np.zeros_like(positions), triangles)
    if signed_volume(centred) < 0:
        triangles = triangles[:, [0, 2, 1]]
    return Mesh(positions, vertex_normals(positions, triangles), triangles)


def _grid(rings: np.ndarray, start: np.ndarray | None = None, end: np.ndarray | None = None,
          closed: bool = False) -> Mesh:
    """Rings (n, k, 3) joined by quads; fans close the ends at the poles ``start`` and ``end``
    (default: each end ring's centroid, a flat cap). ``closed``: the last ring joins the first
    (a hoop) and there are no poles."""
    n, k, _ = rings.shape
    points = [rings.reshape(-1, 3)]
    i, j = (grid.ravel() for grid in np.meshgrid(np.arange(n if closed else n - 1), np.arange(k), indexing="ij"))
    a = i * k + j
    b = i * k + (j + 1) % k
    c = ((i + 1) % n) * k + (j + 1) % k
    d = ((i + 1) % n) * k + j
    tris = [np.c_[a, b, c], np.c_[a, c, d]]
    if not closed:
        s = rings[0].mean(axis=0) if start is None else np.asarray(start, float)
        e = rings[-1].mean(axis=0) if end is None else np.asarray(end, float)
        ps, pe = n * k, n * k + 1
        points += [s[None], e[None]]
        jj = np.arange(k)
        tris += [np.c_[np.full(k, ps), (jj + 1) % k, jj], np.c_[(n - 1) * k + jj, (n - 1) * k + (jj + 1) % k,
                                                               np.full(k, pe)]]
    return _part(np.concatenate(points), np.concatenate(tris))


def _spline(points: Sequence, n: int) -> np.ndarray:
    """n samples of a Catmull-Rom spline through the rows of ``points`` (uniform in the row index)."""
    p = np.asarray(points, dtype=np.float64)
    if p.ndim == 1:
        p = p[:, None]
    m = len(p)
    if m == 1:
        return np.repeat(p, n, axis=0)
    ext = np.vstack([2 * p[0] - p[1], p, 2 * p[-1] - p[-2]])
    s = np.linspace(0.0, m - 1, n)
    i = np.minimum(s.astype(int), m - 2)
    t = (s - i)[:, None]
    p0, p1, p2, p3 = ext[i], ext[i + 1], ext[i + 2], ext[i + 3]
    return 0.5 * (2 * p1 + (p2 - p0) * t + (2 * p0 - 5 * p1 + 4 * p2 - p3) * t**2 + (3 * p1 - p0 - 3 * p2 + p3) * t**3)


def _outline(k: int, a=1.0, b=1.0, power: float = 2.0, bumps: Sequence[tuple[float, float, float]] = ()) -> np.ndarray:
    """k points (k, 2) of a closed section, counter-clockwise from +u: a superellipse with
    semi-axes a, b (``power`` 2 an ellipse, larger squarer), its radius scaled by Gaussian bumps
    (angle in degrees from +u towards +v, width in degrees, relative amplitude)."""
    theta = np.linspace(0.0, 2 * math.pi, k, endpoint=False)
    c, s = np.cos(theta), np.sin(theta)
    e = 2.0 / power
    xy = np.c_[a * np.sign(c) * np.abs(c) ** e, b * np.sign(s) * np.abs(s) ** e]
    scale = np.ones(k)
    for angle, width, amp in bumps:
        d = (theta - math.radians(angle) + math.pi) % (2 * math.pi) - math.pi
        scale += amp * np.exp(-0.5 * (d / math.radians(width)) ** 2)
    return xy * scale[:, None]


def _smooth_polygon(corners: Sequence[tuple[float, float]], k: int, passes: int = 6) -> np.ndarray:
    """k points around a polygon (counter-clockwise corners), its corners rounded."""
    c = np.asarray(corners, dtype=np.float64)
    edges = np.roll(c, -1, axis=0) - c
    lengths = np.linalg.norm(edges, axis=1)
    s = np.linspace(0.0, lengths.sum(), k, endpoint=False)
    cum = np.r_[0.0, np.cumsum(lengths)]
    idx = np.minimum(np.searchsorted(cum, s, side="right") - 1, len(c) - 1)
    pts = c[idx] + edges[idx] * ((s - cum[idx]) / lengths[idx])[:, None]
    for _ in range(passes * max(1, k // 24)):
        pts = 0.25 * np.roll(pts, 1, axis=0) + 0.5 * pts + 0.25 * np.roll(pts, -1, axis=0)
    return pts


def _frames(path: np.ndarray, ref, closed: bool) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Tangent t and section axes u (``ref`` made perpendicular to t) and v = t x u at each point."""
    if closed:
        t = np.roll(path, -1, axis=0) - np.roll(path, 1, axis=0)
    else:
        t = np.gradient(path, axis=0)
    t /= np.linalg.norm(t, axis=1, keepdims=True)
    ref = np.broadcast_to(np.asarray(ref, dtype=np.float64), path.shape)
    u = ref - np.einsum("ij,ij->i", ref, t)[:, None] * t
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    return t, u, np.cross(t, u)


def _sweep(path, a, b, k: int, *, ref=(1.0, 0.0, 0.0), outline: Callable[[int], np.ndarray] | None = None,
           ends: tuple[float, float] = (1.0, 1.0), closed: bool = False) -> Mesh:
    """A section carried along ``path`` (n, 3): at point i the section ``outline(i)`` (k, 2;
    default a unit circle) scaled by a[i] along u and b[i] along v. ``ends``: how far each end
    cap reaches beyond its last ring, as a fraction of that ring's mean radius; 0 is flat,
    1 a half ellipsoid, negative a shallow dish. ``closed``: a hoop, no ends."""
    path = np.asarray(path, dtype=np.float64)
    n = len(path)
    a = np.broadcast_to(np.asarray(a, dtype=np.float64), (n,))
    b = np.broadcast_to(np.asarray(b, dtype=np.float64), (n,))
    t, u, v = _frames(path, ref, closed)
    circle = _outline(k)
    rings = np.empty((n, k, 3))
    for i in range(n):
        o = circle if outline is None else outline(i)
        rings[i] = path[i] + (a[i] * o[:, :1]) * u[i] + (b[i] * o[:, 1:]) * v[i]
    if closed:
        return _grid(rings, closed=True)
    caps = []
    for end, ring, centre, tangent, r in ((0, rings[0], path[0], -t[0], (a[0] + b[0]) / 2),
                                           (1, rings[-1], path[-1], t[-1], (a[-1] + b[-1]) / 2)):
        reach = ends[end] * r
        extra = []
        if ends[end] > 0.2:
            m = max(2, k // 8)
            for phi in np.linspace(0, math.pi / 2, m + 1)[1:-1]:
                extra.append(centre + (ring - centre) * math.cos(phi) + tangent * reach * math.sin(phi))
        caps.append((extra, centre + tangent * reach))
    (start_rings, start_pole), (end_rings, end_pole) = caps
    all_rings = np.concatenate([np.array(start_rings[::-1]).reshape(-1, k, 3), rings,
                                np.array(end_rings).reshape(-1, k, 3)])
    return _grid(all_rings, start_pole, end_pole)


def _rotation(axis, degrees: float) -> np.ndarray:
    axis = np.asarray(axis, dtype=np.float64)
    x, y, z = axis / np.linalg.norm(axis)
    c, s = math.cos(math.radians(degrees)), math.sin(math.radians(degrees))
    return np.array([[c + x * x * (1 - c), x * y * (1 - c) - z * s, x * z * (1 - c) + y * s],
                     [y * x * (1 - c) + z * s, c + y * y * (1 - c), y * z * (1 - c) - x * s],
                     [z * x * (1 - c) - y * s, z * y * (1 - c) + x * s, c + z * z * (1 - c)]])


def _ellipsoid(centre, radii, q: _Q, *, rotation: np.ndarray | None = None, k: int = 16) -> Mesh:
    """An ellipsoid: semi-axes ``radii`` along x, y, z, turned by ``rotation``, at ``centre``."""
    kk = q.k(k)
    lat = np.linspace(0.0, math.pi, kk // 2 + 1)[1:-1]
    lon = np.linspace(0.0, 2 * math.pi, kk, endpoint=False)
    st, ct = np.sin(lat)[:, None], np.cos(lat)[:, None]
    unit = np.stack([st * np.cos(lon), np.broadcast_to(ct, (len(lat), kk)), st * np.sin(lon)], axis=-1)
    rot = np.eye(3) if rotation is None else rotation
    r = np.asarray(radii, dtype=np.float64)
    c = np.asarray(centre, dtype=np.float64)
    rings = (unit * r) @ rot.T + c
    return _grid(rings, rot @ (r * [0, 1, 0]) + c, rot @ (r * [0, -1, 0]) + c)


def _capsule(p0, p1, r0: float, r1: float | None, q: _Q, *, k: int = 12, ref=(1.0, 0.0, 0.0)) -> Mesh:
    """A rod from p0 to p1, radius r0 tapering to r1, with rounded ends."""
    r1 = r0 if r1 is None else r1
    n = 4
    path = np.linspace(np.asarray(p0, float), np.asarray(p1, float), n)
    r = np.linspace(r0, r1, n)
    d = np.asarray(p1, float) - np.asarray(p0, float)
    if abs(np.dot(d / np.linalg.norm(d), ref)) > 0.95:
        ref = (0.0, 0.0, 1.0) if abs(d[2]) < 0.9 * np.linalg.norm(d) else (0.0, 1.0, 0.0)
    return _sweep(path, r, r, q.k(k), ref=ref)


def _stations(rows: Sequence[Sequence[float]], n: int) -> np.ndarray:
    """Rows of numbers (a shaft's stations) interpolated smoothly to n rows."""
    return _spline(rows, n)


def _shaft(rows, q: _Q, *, n: int, k: int = 16, power_col: int | None = None, bumps=(), ends=(1.0, 1.0),
           ref=(1.0, 0.0, 0.0)) -> Mesh:
    """A sweep through stations (x, y, z, a, b, extra columns...). ``bumps`` are (angle, width,
    column) triples whose amplitude is read from that column at each station; ``power_col``
    names a column holding the superellipse power."""
    s = _stations(rows, q.n(n))
    kk = q.k(k)

    def outline(i: int) -> np.ndarray:
        power = s[i, power_col] if power_col is not None else 2.0
        return _outline(kk, 1.0, 1.0, power, [(ang, w, s[i, col]) for ang, w, col in bumps])

    return _sweep(s[:, :3], s[:, 3], s[:, 4], kk, outline=outline, ends=ends, ref=ref)


def _blob(centre, outline2d: np.ndarray, axes, depth_front: float, depth_back: float, q: _Q, *,
          n: int = 8, power: float = 2.0, wedge_back: float = 0.0) -> Mesh:
    """A flat bone: an outline (k, 2) in the plane of ``axes`` = (u, v, w) (w its normal), as
    thick as ``depth_front`` towards +w and ``depth_back`` towards -w, its rim rounded by a
    superellipse of ``power``. ``wedge_back`` narrows the back towards a ridge along v."""
    u, v, w = (np.asarray(x, dtype=np.float64) for x in axes)
    c = np.asarray(centre, dtype=np.float64)
    m = q.n(n)
    levels = np.linspace(-1.0, 1.0, 2 * m + 1)[1:-1]
    rings = []
    for lvl in levels:
        scale = (1.0 - abs(lvl) ** power) ** (1.0 / power)
        su = scale * (1.0 - wedge_back * abs(lvl)) if lvl < 0 else scale
        depth = lvl * (depth_front if lvl > 0 else depth_back)
        rings.append(c + su * outline2d[:, :1] * u + scale * outline2d[:, 1:] * v + depth * w)
    return _grid(np.array(rings), c - depth_back * w, c + depth_front * w)


# ---- the bones ----------------------------------------------------------------------------------
# Each builder returns parts in millimetres at its reference size; shape_mesh scales them into
# the box. Right side: +z lateral, -z medial.


def _femur(q: _Q) -> list[Mesh]:
    # reference: 400 long, 60 anterior-posterior (x), 80 medio-lateral (z)
    head = (2.0, 0.0, -13.0)
    parts = [
        _ellipsoid(head, (21, 21, 21), q, k=22),
        # neck: from the head down and laterally to the shaft, waisted
        _shaft([(1.5, -3, -9, 12, 12), (0.5, -17, 0, 10.5, 9.5), (-0.5, -32, 10, 12.5, 11), (-1, -44, 17, 15, 14)],
               q, n=6, k=16, ref=(1, 0, 0), ends=(0.5, 0.5)),
        # greater trochanter: lateral, its top below the head's centre
        _ellipsoid((-5, -30, 25), (15, 24, 12), q, k=16, rotation=_rotation((1, 0, 0), 12)),
        # lesser trochanter: posteromedial knob
        _ellipsoid((-11, -70, 3), (7, 9, 7), q, k=12, rotation=_rotation((1, 0, 0), -25)),
        # shaft: oblique (lateral above, over the knee below), bowed forward, linea aspera behind;
        # it flares into the distal metaphysis
        _shaft([(-2, -30, 19, 17, 19, 0.0), (1, -90, 14, 13.5, 14, 0.08), (3, -200, 9, 13, 13, 0.12),
                (2, -290, 5, 14, 16, 0.1), (-2, -335, 2, 18, 25, 0.02), (-3, -362, 1, 22, 31, 0.0)],
               q, n=16, k=20, bumps=[(180, 18, 5)], ends=(0.6, 0.5)),
        # condyles: posterior and distal, the notch between them; medial one the larger
        _ellipsoid((-8, -377, -19), (24, 23, 14), q, k=20),
        _ellipsoid((-7, -378, 20), (23, 22, 13), q, k=20),
        # epicondyles
        _ellipsoid((-6, -362, -31), (9, 11, 6), q, k=10),
        _ellipsoid((-6, -364, 31), (8, 9, 6), q, k=10),
    ]
    # trochlea: anterior, a swept section across (along z) whose forward reach dips in the groove;
    # the lateral ridge stands higher
    zs = [-27, -19, -9, 1, 9, 18, 27]
    reach = [7, 14, 13, 10, 14, 17, 8]
    s = _stations([(z, r) for z, r in zip(zs, reach)], q.n(12))
    kk = q.k(16)
    path = np.c_[np.full(len(s), 9.0), np.full(len(s), -370.0), s[:, 0]]
    parts.append(_sweep(path, s[:, 1], np.full(len(s), 19.0) * np.sqrt(np.clip(s[:, 1] / 14.0, 0.3, 1.2)), kk,
                        ref=(1, 0, 0), ends=(0.6, 0.6)))
    return parts


def _tibia(q: _Q) -> list[Mesh]:
    # reference: 400 long, 60 AP (x), 75 ML (z)
    # the plateau: a flat, bean-shaped slab (the intercondylar area notched behind), rounded rim
    outline = _outline(q.k(32), 37.0, 27.0, 2.6, [(-90, 14, -0.16), (90, 25, -0.04)])  # columns (z, x)
    plateau = _blob((-3, -9, 0), outline, ((0, 0, 1), (1, 0, 0), (0, 1, 0)), 8.0, 17.0, q, n=5, power=2.4)
    # the shaft below it. Columns: x, y, z, a (AP), b (ML), power, crest (anterior), back (posterior)
    rows = [
        (-3, -12, 0, 25, 34, 2.5, 0.0, -0.1),
        (-1, -35, 0, 22, 28, 2.3, 0.04, -0.04),
        (1, -70, -0.5, 17, 19, 2.1, 0.15, 0.0),
        (2, -110, -1, 14, 15, 2.0, 0.28, 0.0),
        (3, -180, -1, 12.5, 12.5, 2.0, 0.3, 0.0),
        (3, -260, -2, 12, 12.5, 2.0, 0.22, 0.0),
        (1, -330, -2, 13.5, 15, 2.1, 0.1, 0.0),
        (0, -362, -2, 16.5, 20, 2.4, 0.0, 0.0),
        (0, -376, -2, 17.5, 21.5, 2.6, 0.0, 0.0),
    ]
    shaft = _shaft(rows, q, n=20, k=20, power_col=5, bumps=[(0, 22, 6), (180, 30, 7)], ends=(0.3, 0.35))
    return [
        plateau,
        shaft,
        # intercondylar eminence between the two condylar surfaces
        _ellipsoid((-4, -2.5, 0), (9, 4.5, 4.5), q, k=12),
        # tibial tuberosity, anterior, a little below the plateau
        _ellipsoid((17, -52, 1), (7, 16, 9), q, k=12),
        # distal articular end and the medial malleolus
        _ellipsoid((0, -377, -2), (17.5, 8, 21.5), q, k=16),
        _ellipsoid((1, -386, -18), (10, 15, 6), q, k=14),
    ]


def _fibula(q: _Q) -> list[Mesh]:
    # reference: 360 long, 15 x 15
    return [
        _ellipsoid((0, -6, 0.5), (7, 8, 7), q, k=14),
        _shaft([(0, -8, 0.5, 4.5, 4.5), (-0.5, -60, 0, 3.5, 3.5), (0, -180, -0.5, 3.2, 3.2), (0.5, -300, 0, 3.6, 3.6),
                (0, -335, 1, 4.5, 4.5)], q, n=10, k=10),
        _ellipsoid((-0.5, -343, 1.5), (6, 16, 5.5), q, k=14),  # lateral malleolus
    ]


def _patella(q: _Q) -> list[Mesh]:
    # reference: 45 tall, 20 AP (x), 40 ML (z); apex down, convex in front, a vertical ridge behind
    kk = q.k(28)
    outline = _smooth_polygon([(0, -23), (19, 7), (14, 19), (-14, 19), (-19, 7)], kk, passes=8)
    # outline columns: (z, y)
    return [_blob((0, -21, 0), outline, ((0, 0, 1), (0, 1, 0), (1, 0, 0)), 8.5, 11.5, q, n=6, power=2.2,
                  wedge_back=0.55)]


def _meniscus(q: _Q) -> list[Mesh]:
    # reference: 40 AP (x), 8 tall (y, from 0 up), 25 ML (z); a C opening towards +z
    n = q.n(28)
    k = q.k(10)
    phi = np.radians(np.linspace(38.0, 322.0, n))
    rx, rz = 15.0, 8.0
    centre = np.c_[rx * np.sin(phi), np.zeros(n), rz * np.cos(phi)]
    # outward direction of the ellipse, horizontal
    normal = np.c_[np.sin(phi) / rx, np.zeros(n), np.cos(phi) / rz]
    normal /= np.linalg.norm(normal, axis=1, keepdims=True)
    width = 9.0 + 3.0 * np.clip(-np.sin(phi), 0, 1)  # the posterior horn is wider
    taper = np.clip(np.minimum(phi - phi[0], phi[-1] - phi) / math.radians(40), 0.0, 1.0) ** 0.5
    taper = 0.45 + 0.55 * taper
    wedge = _smooth_polygon([(0.5, 0.0), (0.5, 1.0), (-0.5, 0.08)], k, passes=3)  # (outward, up)
    up = np.array([0.0, 1.0, 0.0])
    rings = np.empty((n, k, 3))
    for i in range(n):
        w = width[i] * taper[i]
        h = 8.0 * (0.4 + 0.6 * taper[i])
        rings[i] = centre[i] + (wedge[:, :1] * w) * normal[i] + (wedge[:, 1:] * h) * up
    # the horns end in rounded tips a little beyond their last sections
    tips = []
    for ring, inward, beyond in ((rings[0], centre[1], centre[0]), (rings[-1], centre[-2], centre[-1])):
        along = beyond - inward
        tips.append(ring.mean(axis=0) + 1.5 * along / np.linalg.norm(along))
    return [_grid(rings, tips[0], tips[1])]


def _humerus(q: _Q) -> list[Mesh]:
    # reference: 300 long, 30 x 30. Head at the joint, facing medially, up and back.
    return [
        _ellipsoid((-1.5, -1, -3), (13, 13, 13), q, k=20),
        _ellipsoid((1, -10, 6), (8, 11, 7.5), q, k=14),  # greater tubercle, lateral
        _ellipsoid((8, -15, -2), (5, 6.5, 5), q, k=10),  # lesser tubercle, anterior
        _shaft([(0, -8, 2, 11, 11), (0.5, -45, 1.5, 9, 9), (0, -110, 1, 7.8, 7.8), (0.5, -190, 0, 7.5, 8),
                (1.5, -245, -1, 7, 11), (2.5, -268, -2, 6.5, 14), (3.5, -280, -3, 5.5, 13)], q, n=16, k=16,
               ends=(0.6, 0.3)),
        _ellipsoid((1, -120, 6.5), (4, 18, 3.5), q, k=10),  # deltoid tuberosity
        # trochlea (medial spool) and capitulum (lateral, anterior knob)
        _shaft([(4, -284, -14, 6.5, 6.5), (4, -284, -11, 7.5, 7.5), (4, -284, -7, 5.5, 5.5),
                (4, -284, -3, 6.8, 6.8), (4, -284, -1, 6, 6)], q, n=8, k=16, ref=(1, 0, 0), ends=(0.4, 0.4)),
        _ellipsoid((5.5, -283, 5), (6, 6.5, 5.5), q, k=14),
        _ellipsoid((-0.5, -276, -15.5), (4, 5.5, 4.5), q, k=10),  # medial epicondyle, prominent
        _ellipsoid((-1, -277, 11.5), (3.5, 5, 3), q, k=10),  # lateral epicondyle
    ]


def _ulna(q: _Q) -> list[Mesh]:
    # reference: 260 long, 20 x 20. The joint (trochlea's centre) at the origin: the olecranon
    # hooks behind it, the coronoid process in front, the trochlear notch between.
    n = q.n(12)
    k = q.k(14)
    angle = np.radians(np.linspace(112.0, 318.0, n))
    thick = np.interp(angle, np.radians([112, 180, 260, 318]), [4.0, 4.2, 5.5, 3.0])
    radius = 7.5 + thick
    path = np.c_[radius * np.cos(angle), radius * np.sin(angle), np.zeros(n)]
    width = np.interp(angle, np.radians([112, 200, 318]), [7.0, 8.5, 6.5])
    hook = _sweep(path, width, thick, k, ref=(0, 0, 1), ends=(0.8, 0.8))
    return [
        hook,
        _shaft([(-3, -9, 0, 8, 7.5, 0.1), (-2.5, -30, 0.5, 7, 6.5, 0.15), (-2, -100, 0.5, 4.6, 4.6, 0.18),
                (-1.5, -200, -0.5, 3.6, 3.6, 0.1), (-1.5, -245, -1, 3.8, 3.8, 0.0)], q, n=14, k=12,
               bumps=[(90, 20, 5)], ends=(0.3, 0.5)),
        _ellipsoid((-1.5, -249, -1), (5.5, 5.5, 5.5), q, k=14),  # head
        _capsule((-3, -252, -3.5), (-4.5, -258, -5), 1.8, 1.2, q, k=8),  # styloid, posteromedial
    ]


def _radius(q: _Q) -> list[Mesh]:
    # reference: 240 long, 20 x 20; +x palmar, +z radial. Origin at the centre of the radial head.
    rows = [(0, 2.5, 0, 9.0, 9.0), (0, 0.5, 0, 10, 10), (0, -4, 0, 10, 10), (0, -9, 0, 7, 7), (0, -18, 0, 6, 6),
            (0.5, -40, 0.5, 6.3, 6.3), (0.5, -100, 2, 6, 6.5), (0.5, -160, 2, 6.5, 7.5), (0, -205, 1, 7.5, 10),
            (0, -228, 0, 7.5, 10.5), (0, -233, 0, 6.5, 9.5)]
    return [
        _shaft(rows, q, n=20, k=18, ends=(-0.06, 0.15)),  # the top a shallow dish (the fovea)
        _ellipsoid((2.5, -30, -4.5), (4, 7, 3.5), q, k=10),  # radial tuberosity, anteromedial
        _ellipsoid((0, -231, 7.5), (4, 9, 3.5), q, k=12),  # styloid process, radial side
        _ellipsoid((-6.5, -220, 1.5), (2.5, 5, 2.5), q, k=8),  # dorsal (Lister's) tubercle
    ]


def _forearm(q: _Q) -> list[Mesh]:
    # the doc's example: ulna and radius together, anatomical position (+x anterior, +z lateral)
    ulna = Mesh.merge(_ulna(q))
    radius = Mesh.merge(_radius(q)).transformed(_translate(-1, -10, 16))
    return [ulna, radius]


def _hand(q: _Q) -> list[Mesh]:
    # reference: 190 long, 30 thick (x: +x palmar), 85 broad (z: +z radial, the thumb's side)
    parts = [
        # carpals: proximal row (scaphoid, lunate, triquetrum, pisiform), distal row (trapezium,
        # trapezoid, capitate, hamate)
        _ellipsoid((0, -8, 14), (7, 7, 8.5), q, k=12), _ellipsoid((0, -8, 2), (7.5, 7, 6.5), q, k=12),
        _ellipsoid((-0.5, -10, -10), (6.5, 6.5, 6.5), q, k=12), _ellipsoid((6.5, -12, -13), (4.5, 5, 4.5), q, k=10),
        _ellipsoid((2, -22, 21), (6.5, 7, 6.5), q, k=12), _ellipsoid((0, -24, 11), (6.5, 6.5, 5.5), q, k=12),
        _ellipsoid((0, -24, 1), (7.5, 9.5, 6.5), q, k=12), _ellipsoid((0, -23, -11), (7, 8, 7), q, k=12),
        _ellipsoid((6, -25, -14), (3.5, 4, 3.5), q, k=8),  # hook of the hamate
    ]
    # metacarpals and phalanges of the four fingers: index, middle, ring, little
    fingers = [  # base z, head z, metacarpal length, phalanx lengths, radius
        (12.0, 21.0, 62.0, (40.0, 24.0, 17.0), 5.2),
        (2.0, 5.0, 60.0, (44.0, 28.0, 18.0), 5.4),
        (-8.0, -11.0, 55.0, (41.0, 27.0, 18.0), 5.0),
        (-16.0, -26.0, 49.0, (33.0, 19.0, 16.0), 4.6),
    ]
    bends = (8.0, 14.0, 10.0)  # flexion at MCP, PIP, DIP: a relaxed hand, curling palmar (+x)
    for zb, zh, lm, phalanges, r in fingers:
        base = np.array([0.0, -31.0, zb])
        head = np.array([1.0, -31.0 - lm, zh])
        parts.append(_capsule(base, head, r * 1.0, r * 0.7, q))
        parts.append(_ellipsoid(head, (r * 1.05, r * 1.1, r * 1.0), q, k=12))
        d = head - base
        d /= np.linalg.norm(d)
        p = head
        for length, bend, scale in zip(phalanges, bends, (0.9, 0.75, 0.62)):
            d = _rotation((0, 0, 1), bend) @ d  # bending about z turns -y towards +x
            nxt = p + d * length
            parts.append(_capsule(p, nxt, r * scale, r * scale * 0.75, q))
            p = nxt
        parts.append(_ellipsoid(p, (r * 0.55, r * 0.6, r * 0.65), q, k=8))  # fingertip tuft
    # thumb: from the trapezium, radially and palmar; metacarpal and two phalanges
    p = np.array([3.0, -24.0, 21.0])
    for direction, length, r in (((0.3, -0.85, 0.34), 44.0, 5.6), ((0.2, -0.93, 0.2), 32.0, 5.0),
                                 ((0.12, -0.97, 0.1), 25.0, 4.4)):
        d = np.asarray(direction) / np.linalg.norm(direction)
        nxt = p + d * length
        parts.append(_capsule(p, nxt, r, r * 0.78, q))
        p = nxt
    parts.append(_ellipsoid(p, (3.0, 3.2, 3.3), q, k=8))
    return parts


def _clavicle(q: _Q) -> list[Mesh]:
    # reference: 150 long (-y lateral), 15 (x anterior), 15 (z up); S-curved in the horizontal
    # plane: convex forwards medially, concave forwards laterally; flat at the acromial end
    rows = [(0, 0, 0, 6.5, 7), (3, -30, 0, 5, 5), (3.5, -70, 0.5, 4.2, 4.2), (1, -105, 1, 4.5, 3.8),
            (-2.5, -130, 1, 6, 3.2), (-4, -145, 0.5, 6.5, 3)]
    return [_shaft(rows, q, n=14, k=12, ends=(0.8, 0.6))]


def _scapula(q: _Q) -> list[Mesh]:
    # reference: 150 tall, 20 thick (x, its back -x), 100 broad (z, +z lateral): a flat triangle
    kk = q.k(30)
    outline = _smooth_polygon([(-46, -4), (-38, -148), (30, -40), (40, -26), (22, -8)], kk, passes=5)
    blade = _blob((0, 0, 0), outline, ((0, 0, 1), (0, 1, 0), (1, 0, 0)), 2.5, 2.5, q, n=3, power=2.0)
    return [
        blade,
        # lateral border thickened
        _capsule((-1, -140, -36), (-1, -42, 28), 3.2, 4.5, q, k=10),
        # spine on the back, rising to the acromion
        _shaft([(-3, -36, -44, 2.5, 2), (-5, -30, -15, 4.5, 2.5), (-7.5, -20, 15, 5.5, 3), (-7, -12, 30, 5, 3)],
               q, n=8, k=10, ref=(1, 0, 0)),
        _ellipsoid((-3, -6, 40), (6.5, 3.5, 10), q, k=14, rotation=_rotation((0, 1, 0), -15)),  # acromion
        _ellipsoid((0.5, -31, 41), (5.5, 12, 4), q, k=14),  # glenoid, facing laterally
        _shaft([(2, -18, 24, 3.5, 3.5), (5, -16, 29, 3.2, 3.2), (8.5, -22, 34, 2.8, 2.8)], q, n=5, k=10,
               ref=(0, 1, 0)),  # coracoid, forwards
    ]


def _thorax(q: _Q) -> list[Mesh]:
    # reference: 450 tall, 200 AP (x), 300 ML (z): twelve pairs of ribs as hoops from the spine
    # (behind, -x) sloping down to the sternum (in front), the thoracic column behind
    parts = []
    kk = q.k(6)
    n = q.n(36)
    for i in range(12):
        f = i / 11.0
        y_back = -25.0 - 25.0 * i
        half_ap = 52 + 45 * math.sin(min(1.0, f * 1.5) * math.pi / 2) - 6 * max(0.0, f - 0.7) / 0.3
        half_ml = 62 + 88 * math.sin(min(1.0, f * 1.35) * math.pi / 2) - 8 * max(0.0, f - 0.75) / 0.25
        drop = 45 + 30 * f  # the front of the rib lies this much lower than the back
        if i < 10:
            phi = np.linspace(0.0, 2 * math.pi, n, endpoint=False)
        else:  # floating ribs: the back and sides only
            phi = np.linspace(math.radians(-150 + 20 * (i - 10)), math.radians(150 - 20 * (i - 10)), n)
            phi = (phi + math.pi) % (2 * math.pi)
        x = -88 + half_ap * (1 - np.cos(phi))
        z = half_ml * np.sin(phi) * (1 - 0.15 * np.cos(phi))
        y = y_back - drop * (1 - np.cos(phi)) / 2 + 8 * np.sin(phi) ** 2
        path = np.c_[x, y, z]
        if i < 10:
            parts.append(_sweep(path, 5.5, 2.8, kk, ref=(0, 1, 0), closed=True))
        else:
            parts.append(_sweep(path, 5.0, 2.6, kk, ref=(0, 1, 0)))
    # sternum: manubrium and body
    kst = q.k(48)
    stern = _smooth_polygon([(-22, -20), (22, -20), (14, -60), (13, -170), (7, -205), (-7, -205), (-13, -170),
                             (-14, -60)], kst, passes=1)
    parts.append(_blob((97, -38, 0), stern[:, [0, 1]] * [1, 1] + [0, 20], ((0, 0, 1), (0, 1, 0), (1, 0, 0)),
                       3.5, 3.5, q, n=2))
    # thoracic column: bodies and spinous processes
    count = 15
    for i in range(count):
        y = -12.0 - i * 29.0
        parts.append(_ellipsoid((-78, y, 0), (15, 11, 18 + 0.4 * i), q, k=12))
        parts.append(_capsule((-88, y, 0), (-97, y - 14, 0), 4.0, 3.0, q, k=8))
    return parts


def _pelvis(q: _Q) -> list[Mesh]:
    # reference: 200 tall, 180 AP (x), 280 ML (z). The acetabula at (0, -110, +-86).
    parts = []
    for side in (1.0, -1.0):
        # iliac wing: a flat plate above the acetabulum, its long axis from the anterior superior
        # iliac spine (front, lateral) back to the posterior one (behind, medial), flaring outwards
        wing_rot = _rotation((0, 1, 0), -side * 40) @ _rotation((1, 0, 0), side * 24)
        wing_centre = np.array([-18.0, -55.0, side * 92.0])
        parts.append(_ellipsoid(wing_centre, (64, 52, 7), q, k=22, rotation=wing_rot))
        # iliac crest along its upper rim
        phi = np.radians(np.linspace(12, 168, q.n(12)))
        crest = np.c_[64 * np.cos(phi), 52 * np.sin(phi), np.zeros_like(phi)] @ wing_rot.T + wing_centre
        parts.append(_sweep(crest, 6.0, 6.0, q.k(8), ref=wing_rot @ [0, 0, 1], ends=(0.8, 0.8)))
        # acetabulum: a cup rim around the hip, facing laterally
        phi = np.linspace(0, 2 * math.pi, q.n(20), endpoint=False)
        rim = np.c_[24 * np.cos(phi), -110 + 24 * np.sin(phi), np.full_like(phi, side * 88)]
        parts.append(_sweep(rim, 5.0, 5.0, q.k(8), ref=(0, 0, 1), closed=True))
        parts.append(_ellipsoid((0, -110, side * 78), (24, 24, 10), q, k=16))
        # obturator ring: pubic and ischial rami around the obturator foramen
        ring_rot = _rotation((0, 1, 0), side * 45)
        phi = np.linspace(0, 2 * math.pi, q.n(20), endpoint=False)
        local = np.c_[27 * np.cos(phi), 19 * np.sin(phi), np.zeros_like(phi)] @ _rotation((0, 0, 1), -35).T
        ring = local @ ring_rot.T + [30, -142, side * 60]
        parts.append(_sweep(ring, 6.5, 5.5, q.k(8), ref=(0, 0, 1), closed=True))
        # ischial tuberosity
        parts.append(_ellipsoid((-2, -168, side * 60), (12, 22, 12), q, k=14))
    # pelvic brim (inlet): from the sacral promontory round to the pubic symphysis, front lower
    phi = np.linspace(0, 2 * math.pi, q.n(32), endpoint=False)
    brim = np.c_[5 + 62 * np.cos(phi), -108 - 34 * np.cos(phi), 70 * np.sin(phi)]
    parts.append(_sweep(brim, 6.0, 6.0, q.k(8), ref=(0, 1, 0), closed=True))
    parts.append(_ellipsoid((66, -150, 0), (8, 17, 13), q, k=12))  # pubic symphysis
    return parts


def _sacrum(q: _Q) -> list[Mesh]:
    # reference: 110 long, 40 AP (x), 100 ML (z); a wedge, curved forwards below, and the coccyx
    rows = [(-2, -2, 0, 17, 48, 3.0), (-4, -25, 0, 15, 42, 2.8), (-4, -55, 0, 11, 27, 2.5), (0, -80, 0, 8, 15, 2.2),
            (7, -96, 0, 6, 9, 2.0)]
    return [
        _shaft(rows, q, n=12, k=20, power_col=5, ends=(0.25, 0.6)),
        _ellipsoid((2, -8, 0), (15, 9, 17), q, k=14),  # the body of S1 (promontory)
        _capsule((9, -100, 0), (16, -108, 0), 4.0, 2.5, q, k=8),  # coccyx
    ]


def _vertebrae(q: _Q, length: float, width: float, depth: float) -> list[Mesh]:
    # a column of vertebrae stacked along -y: bodies in front, discs between, spinous processes
    # behind (-x) and transverse processes to the sides; works in the real size directly
    count = max(2, round(length / (0.9 * min(width, depth))))
    pitch = length / count
    parts = []
    for i in range(count):
        y = -pitch * (i + 0.5)
        h = pitch * 0.36
        parts.append(_shaft([(0.15 * width, y + h, 0, 0.3 * width, 0.32 * depth),
                             (0.15 * width, y - h, 0, 0.3 * width, 0.32 * depth)], q, n=2, k=16, ref=(1, 0, 0),
                            ends=(0.15, 0.15)))
        if i:  # the disc above this body
            parts.append(_shaft([(0.15 * width, y + pitch * 0.5 + 0.1 * pitch, 0, 0.27 * width, 0.29 * depth),
                                 (0.15 * width, y + pitch * 0.5 - 0.1 * pitch, 0, 0.27 * width, 0.29 * depth)],
                                q, n=2, k=16, ref=(1, 0, 0), ends=(0.1, 0.1)))
        arch_y = y + 0.1 * pitch
        parts.append(_capsule((-0.12 * width, arch_y, 0), (-0.42 * width, arch_y - 0.35 * pitch, 0), 0.07 * width,
                              0.06 * width, q, k=8))
        for side in (1, -1):
            root = (-0.1 * width, arch_y, side * 0.1 * depth)
            tip = (-0.15 * width, arch_y, side * 0.44 * depth)
            parts.append(_capsule(root, tip, 0.06 * width, 0.05 * width, q, k=8))
    return parts


def _skull(q: _Q) -> list[Mesh]:
    # reference: 220 tall, 190 AP (x), 150 ML (z): the vault, the face, the jaw
    parts = [
        _ellipsoid((-12, -72, 0), (86, 72, 72), q, k=28),  # cranial vault
        _ellipsoid((44, -132, 0), (38, 42, 42), q, k=18),  # maxilla and face
        _capsule((70, -88, -44), (70, -88, 44), 10.0, 10.0, q, k=10),  # brow ridge
        _ellipsoid((82, -128, 0), (10, 19, 9), q, k=12),  # nose
        _ellipsoid((-30, -138, 0), (52, 30, 50), q, k=16),  # skull base
    ]
    for side in (1, -1):
        phi = np.linspace(0, 2 * math.pi, q.n(16), endpoint=False)
        orbit = np.c_[np.full_like(phi, 74.0), -108 + 18 * np.sin(phi), side * 30 + 18 * np.cos(phi)]
        parts.append(_sweep(orbit, 4.0, 4.0, q.k(8), ref=(1, 0, 0), closed=True))  # orbital rim
        parts.append(_ellipsoid((48, -128, side * 48), (14, 13, 16), q, k=12))  # cheekbone
        parts.append(_capsule((45, -130, side * 57), (-20, -132, side * 66), 5.0, 4.5, q, k=8))  # zygomatic arch
        parts.append(_ellipsoid((-32, -150, side * 60), (9, 14, 8), q, k=10))  # mastoid process
    # mandible: condyle, ramus, angle, body to the chin and back on the other side
    pts = [(-22, -132, 58), (-18, -168, 54), (-8, -192, 48), (30, -204, 36), (62, -214, 14), (70, -216, 0)]
    ctrl = pts + [(x, y, -z) for x, y, z in reversed(pts[:-1])]
    path = _spline(ctrl, q.n(26))
    ht = np.interp(np.arange(len(path)), np.linspace(0, len(path) - 1, len(ctrl)),
                   [6, 9, 10, 9, 9, 10, 9, 9, 10, 9, 6])
    parts.append(_sweep(path, ht, 4.5, q.k(10), ref=(0, 1, 0), ends=(0.8, 0.8)))
    return parts


def _talus(q: _Q) -> list[Mesh]:
    # reference: 55 long (-y forwards), 30 tall (x up), 40 broad (z, +z lateral)
    return [
        _ellipsoid((-1, -20, 0), (12, 19, 16), q, k=18),  # body
        # trochlea: the dome the tibia sits on, a saddle across (along z)
        _shaft([(2, -17, -14, 11, 15), (3, -17, -5, 12, 17), (3, -17, 3, 11.5, 16.5), (2, -17, 13, 11, 15)],
               q, n=6, k=18, ref=(0, 1, 0), ends=(0.3, 0.3)),
        _capsule((-1, -26, -2), (-2, -42, -7), 8.0, 7.5, q, k=12),  # neck, forwards and medially
        _ellipsoid((-2, -46, -8), (9, 9, 11.5), q, k=14),  # head
        _ellipsoid((-8, -20, 15), (6, 7, 5), q, k=10),  # lateral process
    ]


def _calcaneus(q: _Q) -> list[Mesh]:
    # reference: 180 long (-y forwards, heel to the metatarsal heads), 60 tall (x up), 80 broad
    # (z, +z lateral): OpenSim's calcn segment, the foot behind the toes
    parts = [
        # calcaneus: the heel block, its tuberosity at the back and bottom
        _shaft([(-14, -2, 4, 15, 14), (-10, -20, 4, 20, 15), (-4, -50, 6, 19, 14), (-2, -78, 10, 14, 12)],
               q, n=10, k=16, ends=(0.7, 0.5)),
        _ellipsoid((-3, -40, -11), (7, 9, 9), q, k=10),  # sustentaculum tali, medial
        _ellipsoid((14, -88, -12), (11, 9, 13), q, k=12),  # navicular
        _ellipsoid((3, -92, 12), (12, 12, 11), q, k=12),  # cuboid
    ]
    for z, x in ((-20, 12), (-8, 18), (3, 16)):  # cuneiforms
        parts.append(_ellipsoid((x, -104, z), (9, 8, 6.5), q, k=10))
    # metatarsals: bases high in the midfoot, heads low at the front; the first the thickest
    metas = [((12, -110, -22), (-20, -178, -29), 6.0, 8.0), ((18, -112, -9), (-20, -176, -14), 3.8, 5.2),
             ((15, -112, 2), (-21, -172, -1), 3.6, 5.0), ((10, -108, 11), (-22, -166, 12), 3.5, 4.8),
             ((2, -100, 20), (-23, -158, 24), 3.6, 4.6)]
    for base, head, r, rh in metas:
        parts.append(_capsule(base, head, r * 1.15, r * 0.85, q, k=10))
        parts.append(_ellipsoid(head, (rh, rh, rh * 0.9), q, k=10))
    parts.append(_ellipsoid((0, -100, 24), (5, 7, 5), q, k=8))  # fifth metatarsal tuberosity
    return parts


def _toes(q: _Q) -> list[Mesh]:
    # reference: 60 long (-y forwards from the metatarsal heads), 20 tall (x up), 90 broad (z)
    parts = []
    toes = [(-30, (30.0, 24.0), 6.5), (-13, (24.0, 13.0, 10.0), 4.0), (0, (21.0, 12.0, 9.0), 3.7),
            (12, (18.0, 10.0, 8.0), 3.5), (23, (15.0, 8.0, 7.0), 3.3)]
    for z, lengths, r in toes:
        p = np.array([0.0, -1.0 - r, float(z)])
        d = np.array([-0.05, -1.0, 0.04 * z / 30])
        d /= np.linalg.norm(d)
        for length, scale in zip(lengths, (1.0, 0.85, 0.75)):
            nxt = p + d * length
            parts.append(_capsule(p, nxt, r * scale, r * scale * 0.8, q, k=10))
            p = nxt
    return parts


def _box(q: _Q) -> list[Mesh]:
    # a plain box, 1 x 1 x 1 hanging from the origin (for graphics with neither shape nor mesh)
    corners = np.array([[x, y, z] for x in (-0.5, 0.5) for y in (-1.0, 0.0) for z in (-0.5, 0.5)])
    faces = [(0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4), (1, 5, 7, 3)]
    positions: list[np.ndarray] = []
    normals: list[np.ndarray] = []
    tris: list[tuple[int, int, int]] = []
    for face in faces:
        p = corners[list(face)]
        nrm = np.cross(p[1] - p[0], p[2] - p[0])
        base = len(positions)
        positions += list(p)
        normals += [nrm / np.linalg.norm(nrm)] * 4
        tris += [(base, base + 1, base + 2), (base, base + 2, base + 3)]
    mesh = Mesh(np.array(positions), np.array(normals), np.array(tris))
    if signed_volume(mesh) < 0:
        mesh = Mesh(mesh.positions, -mesh.normals.astype(np.float64), mesh.triangles[:, [0, 2, 1]])
    return [mesh]


def _translate(x: float, y: float, z: float) -> np.ndarray:
    m = np.eye(4)
    m[:3, 3] = (x, y, z)
    return m


_BUILDERS: dict[str, Callable[[_Q], list[Mesh]]] = {
    "box": _box,
    "calcaneus": _calcaneus,
    "clavicle": _clavicle,
    "femur": _femur,
    "fibula": _fibula,
    "forearm": _forearm,
    "hand": _hand,
    "humerus": _humerus,
    "meniscus": _meniscus,
    "patella": _patella,
    "pelvis": _pelvis,
    "radius": _radius,
    "sacrum": _sacrum,
    "scapula": _scapula,
    "skull": _skull,
    "talus": _talus,
    "thorax": _thorax,
    "tibia": _tibia,
    "toes": _toes,
    "ulna": _ulna,
}

SHAPES: tuple[str, ...] = tuple(sorted([*_BUILDERS, "vertebrae"]))


def shape_mesh(shape: str, size_mm: tuple[float, float, float], *, mirror: bool = False, detail: int = 1) -> Mesh:
    """The mesh of a built-in shape, fitted to ``size_mm`` = (length along -y, width along x,
    depth along z), in the graphic object's frame (see the module's docstring).

    ``mirror=True`` negates z (positions and normals; the winding is flipped so that it stays
    counter-clockwise from outside): a right bone becomes a left one, and the meniscus, which
    opens towards +z, opens towards -z. ``detail`` (1, 2, ...) multiplies the segment counts.

    The meniscus does not hang: it is a horizontal C-shaped wedge, ``size_mm`` its height along
    y, then its extents along x and z as for every shape; its base on y = 0 and its rim rising
    to +height, its thick outer rim round the outside and its opening (the C's gap) towards +z.

    Raises ValueError for a shape not in SHAPES (naming the known ones), a size that is not three
    positive finite numbers, or a detail below 1.
    """
    if shape not in SHAPES:
        raise ValueError(f"unknown shape {shape!r}; the built-in shapes are: {', '.join(SHAPES)}")
    try:
        size = tuple(float(s) for s in size_mm)
    except (TypeError, ValueError):
        raise ValueError(f"size_mm must be three numbers, not {size_mm!r}") from None
    if len(size) != 3 or not all(math.isfinite(s) and s > 0 for s in size):
        raise ValueError(f"size_mm must be three positive finite numbers, not {size_mm!r}")
    if isinstance(detail, bool) or not isinstance(detail, int) or detail < 1:
        raise ValueError(f"detail must be an integer of at least 1, not {detail!r}")
    q = _Q(detail)
    length, width, depth = size
    if shape == "vertebrae":
        mesh = Mesh.merge(_vertebrae(q, length, width, depth))
    else:
        mesh = Mesh.merge(_BUILDERS[shape](q))
    lo, hi = mesh.bounds()
    sx = (width / 2) / max(abs(lo[0]), abs(hi[0]))
    sz = (depth / 2) / max(abs(lo[2]), abs(hi[2]))
    if shape == "meniscus":
        # It lies on the plateau: its height is the "length", and its base stays on y = 0.
        sy = length / (hi[1] - lo[1])
        matrix = np.diag([sx, sy, sz, 1.0]) @ _translate(0.0, -lo[1], 0.0)
    else:
        sy = length / -lo[1]
        matrix = np.diag([sx, sy, sz, 1.0])
    if mirror:
        matrix = np.diag([1.0, 1.0, -1.0, 1.0]) @ matrix
    return mesh.transformed(matrix)
