"""The mesh files an OpenSim model draws its bodies with, and where they are on disk.

OpenSim 4.x attaches ``<Mesh>`` geometry to a frame: a body, or a PhysicalOffsetFrame of one
(``socket_frame`` names it, usually ``..``: the frame that holds the geometry). OpenSim 3.x
lists ``<DisplayGeometry>`` in a body's ``<VisibleObject>``, each with its ``transform``
(rx ry rz tx ty tz: body-fixed x-y-z radians, then metres) and ``scale_factors``. Either way a
mesh is a file, a 3 x 3 scale and a frame in its body's frame (metres). Drawing only: a mesh
element that cannot be read is left out, never a reason to refuse a model.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from lxml import etree

from rigbridge.errors import FileFormatError

# (owner path, socket path, element) -> (the socket's body, the frame in the body's frame,
# metres); raises FileFormatError.
Resolve = Callable[[str, str, etree._Element], tuple[str, np.ndarray]]
Offset = Callable[[np.ndarray, np.ndarray], np.ndarray]


@dataclass(frozen=True)
class OsimMesh:
    """A mesh of body ``body``: ``file`` as the model names it, drawn at ``frame`` (4x4 in the
    body's frame, metres), its coordinates (metres) times ``scale``."""

    name: str
    body: str
    file: str
    scale: tuple[float, float, float]
    frame: np.ndarray = field(compare=False, repr=False)


def _numbers(element: etree._Element | None, count: int, default: tuple[float, ...]) -> tuple[float, ...]:
    if element is None:
        return default
    values = tuple(float(v) for v in (element.text or "").split())  # ValueError: the caller skips it
    if len(values) != count or not all(np.isfinite(values)):
        raise ValueError(f"<{element.tag}> needs {count} finite numbers")
    return values


def _scale(element: etree._Element) -> tuple[float, float, float]:
    x, y, z = _numbers(element.find("scale_factors"), 3, (1.0, 1.0, 1.0))
    if 0.0 in (x, y, z):
        raise ValueError("a zero scale factor flattens the mesh")  # a body file refuses it too
    return x, y, z


def meshes_4(holders: Iterable[tuple[str, etree._Element]], resolve: Resolve) -> Iterator[OsimMesh]:
    """The Meshes attached to each (frame path, frame element) of a 4.x model."""
    for path, holder in holders:
        for mesh in holder.findall("attached_geometry/Mesh"):
            name = mesh.get("name", "")
            socket = (mesh.findtext("socket_frame") or "..").strip()
            file = (mesh.findtext("mesh_file") or "").strip()
            try:
                # The socket is resolved from the Mesh itself, which lives at <frame>/<name>.
                body, frame = resolve(f"{path}/{name}", socket, mesh)
                scale = _scale(mesh)
            except (FileFormatError, ValueError):
                continue
            if file:
                yield OsimMesh(name, body, file, scale, frame)


def meshes_3(body: etree._Element, offset: Offset) -> Iterator[OsimMesh]:
    """The DisplayGeometry (and bare geometry_files) of a 3.x body's VisibleObject."""
    name = body.get("name", "")
    for visible in body.findall("VisibleObject"):
        try:
            base, base_scale = _transform(visible, offset), np.asarray(_scale(visible))
        except ValueError:
            continue
        for k, file in enumerate((visible.findtext("geometry_files") or "").split()):
            yield OsimMesh(f"{name}_geom_{k + 1}", name, file, _triple(base_scale), base)
        for k, geometry in enumerate(visible.iterfind("GeometrySet/objects/DisplayGeometry")):
            file = (geometry.findtext("geometry_file") or "").strip()
            try:
                frame, scale = base @ _transform(geometry, offset), base_scale * np.asarray(_scale(geometry))
            except ValueError:
                continue
            if file:
                yield OsimMesh(geometry.get("name") or f"{name}_display_{k + 1}", name, file, _triple(scale), frame)


def _transform(element: etree._Element, offset: Offset) -> np.ndarray:
    rx, ry, rz, tx, ty, tz = _numbers(element.find("transform"), 6, (0.0,) * 6)
    return offset(np.array([tx, ty, tz]), np.array([rx, ry, rz]))


def _triple(values: np.ndarray) -> tuple[float, float, float]:
    x, y, z = (float(v) for v in values)
    return x, y, z


class MeshFinder:
    """Finds mesh files as OpenSim does: beside the model, in ``Geometry/`` beside it, then in
    each extra folder (``--geometry``); remembers the files found nowhere."""

    def __init__(self, model_path: Path, extra: Iterable[str | Path] = ()):
        here = model_path.resolve().parent
        self.folders = [here, here / "Geometry", *(Path(d).resolve() for d in extra)]
        self.missing: list[str] = []

    def find(self, file: str) -> Path | None:
        for folder in self.folders:
            candidate = folder / file
            if candidate.is_file():
                return candidate
        if file not in self.missing:
            self.missing.append(file)
        return None

    def missing_note(self) -> str | None:
        """The one line that says which mesh files were not found, or None."""
        if not self.missing:
            return None
        n = len(self.missing)
        return (f"{n} mesh file{'s' if n != 1 else ''} not found beside the model, in its Geometry folder or in "
                f"--geometry: {', '.join(self.missing)}; {'their' if n != 1 else 'its'} bodies are drawn as sketches")
