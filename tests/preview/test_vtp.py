"""VTK XML PolyData (.vtp), OpenSim's bone meshes: every reference mesh, every encoding (written
here from VTK's description of its XML formats), broken files, scaling and the sketch fallback."""

from __future__ import annotations

import base64
import re
import warnings
import zlib
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest
from lxml import etree

from rigbridge.errors import FileFormatError
from rigbridge.model import Body
from rigbridge.model.joint import GraphicObject, Joint, JointType
from rigbridge.preview import Scene
from rigbridge.preview.framing import Subject
from rigbridge.preview.mesh import signed_volume
from rigbridge.preview.meshfile import load_mesh
from rigbridge.preview.scene import MeshFallbackWarning
from rigbridge.preview.shapes import SHAPES, shape_mesh

GEOMETRY = Path(__file__).resolve().parents[2].parent / "shared" / "reference" / "opensim" / "geometry"
REFERENCE_MESHES = sorted(GEOMETRY.glob("*.vtp"))


# ---- what a file says, read independently of the reader -----------------------------------


def _ascii_arrays(path: Path) -> dict[str, np.ndarray]:
    """The ascii arrays of a reference file by role (points, poly/strip connectivity and offsets)."""
    piece = etree.parse(str(path)).getroot().find("PolyData/Piece")
    out = {"points": np.array(piece.find("Points/DataArray").text.split(), dtype=np.float64).reshape(-1, 3)}
    for tag in ("Polys", "Strips"):
        for array in piece.findall(f"{tag}/DataArray"):
            out[f"{tag.lower()}_{array.get('Name')}"] = np.array((array.text or "").split(), dtype=np.int64)
    return out


def _triangles_of(offsets: np.ndarray) -> int:
    sizes = np.diff(np.concatenate([[0], offsets]))
    return int(np.maximum(sizes - 2, 0).sum())


@pytest.mark.parametrize("path", REFERENCE_MESHES, ids=lambda p: p.name)
def test_every_reference_mesh_loads_with_the_files_own_counts(path):
    piece = etree.parse(str(path)).getroot().find("PolyData/Piece")
    arrays = _ascii_arrays(path)
    mesh = load_mesh(path)
    assert len(mesh.positions) == int(piece.get("NumberOfPoints"))
    assert len(arrays["polys_offsets"]) == int(piece.get("NumberOfPolys"))
    expected = _triangles_of(arrays["polys_offsets"]) + _triangles_of(arrays.get("strips_offsets", np.zeros(0)))
    assert len(mesh.triangles) == expected
    assert np.allclose(mesh.positions, arrays["points"], atol=1e-6)
    assert np.allclose(np.linalg.norm(mesh.normals, axis=1), 1.0, atol=1e-5)


def test_the_reference_quads_become_fans():
    assert len(REFERENCE_MESHES) >= 30, f"the OpenSim meshes are missing from {GEOMETRY}"
    quads = [p for p in REFERENCE_MESHES
             if len(load_mesh(p).triangles) > int(etree.parse(str(p)).getroot().find("PolyData/Piece")
                                                  .get("NumberOfPolys"))]
    assert quads  # some polygons have four corners: the fans are tested, not only triangles


# ---- a writer of VTK XML PolyData, from the format's description ------------------------------


@dataclass
class Style:
    mode: str  # ascii, binary, binary-joined (header and data in one base64), raw, base64 (appended)
    zlib: bool = False
    header: str = "UInt32"
    order: str = "LittleEndian"
    point_type: str = "Float32"
    index_type: str = "Int32"
    block: int = 256  # uncompressed bytes a zlib block: small, so that arrays span several blocks


_NP = {"Float32": "f4", "Float64": "f8", "Int32": "i4", "Int64": "i8", "UInt32": "u4", "UInt64": "u8", "UInt8": "u1"}


def _encoded(style: Style, raw: bytes) -> tuple[bytes, bytes]:
    """(header, data) of one binary array, compressed or not."""
    order = "<" if style.order == "LittleEndian" else ">"
    htype = order + _NP[style.header]
    if not style.zlib:
        return np.array([len(raw)], dtype=htype).tobytes(), raw
    blocks = [raw[i:i + style.block] for i in range(0, len(raw), style.block)]  # none for no data
    packed = [zlib.compress(b) for b in blocks]
    last = len(blocks[-1]) % style.block if blocks else 0
    header = np.array([len(blocks), style.block, last, *map(len, packed)], dtype=htype).tobytes()
    return header, b"".join(packed)


class Writer:
    def __init__(self, style: Style):
        self.style = style
        self.appended: list[bytes] = []
        self.at = 0

    def array(self, values: np.ndarray, type_name: str, name: str | None = None, components: int = 1) -> str:
        s = self.style
        attrs = (f'Name="{name}" ' if name else "") + f'NumberOfComponents="{components}"'
        if s.mode == "ascii":
            text = " ".join(repr(v.item()) for v in values.reshape(-1))
            return f'<DataArray type="{type_name}" {attrs} format="ascii">\n{text}\n</DataArray>'
        order = "<" if s.order == "LittleEndian" else ">"
        header, data = _encoded(s, values.astype(order + _NP[type_name]).tobytes())
        if s.mode in ("binary", "binary-joined"):
            text = (base64.b64encode(header) + base64.b64encode(data) if s.mode == "binary"
                    else base64.b64encode(header + data)).decode()
            return f'<DataArray type="{type_name}" {attrs} format="binary">\n{text}\n</DataArray>'
        chunk = header + data if s.mode == "raw" else base64.b64encode(header) + base64.b64encode(data)
        offset, self.at = self.at, self.at + len(chunk)
        self.appended.append(chunk)
        return f'<DataArray type="{type_name}" {attrs} format="appended" offset="{offset}"/>'

    def file(self, points: np.ndarray, polys: list[list[int]], strips: list[list[int]],
             normals: np.ndarray | None = None) -> bytes:
        s = self.style
        index = np.dtype(_NP[s.index_type])
        parts = [f"<Points>{self.array(points, s.point_type, components=3)}</Points>"]
        if normals is not None:
            parts.append(f'<PointData Normals="N">{self.array(normals, s.point_type, "N", 3)}</PointData>')
        for tag, cells in (("Polys", polys), ("Strips", strips)):
            connectivity = np.array([i for c in cells for i in c], dtype=index)
            offsets = np.cumsum([len(c) for c in cells]).astype(index)
            parts.append(f"<{tag}>{self.array(connectivity, s.index_type, 'connectivity')}"
                         f"{self.array(offsets, s.index_type, 'offsets')}</{tag}>")
        compressor = ' compressor="vtkZLibDataCompressor"' if s.zlib else ""
        head = (f'<?xml version="1.0"?>\n<VTKFile type="PolyData" version="1.0" byte_order="{s.order}" '
                f'header_type="{s.header}"{compressor}>\n<PolyData>\n'
                f'<Piece NumberOfPoints="{len(points)}" NumberOfVerts="0" NumberOfLines="0" '
                f'NumberOfStrips="{len(strips)}" NumberOfPolys="{len(polys)}">\n'
                + "\n".join(parts) + "\n</Piece>\n</PolyData>\n")
        if s.mode not in ("raw", "base64"):
            return (head + "</VTKFile>\n").encode()
        return (head.encode() + f'<AppendedData encoding="{s.mode}">\n_'.encode() + b"".join(self.appended)
                + b"\n</AppendedData>\n</VTKFile>\n")


def _femur_twin() -> tuple[np.ndarray, list[list[int]], list[list[int]], np.ndarray]:
    """The reference femur's points and polygons, a strip added, and normals of its own (radial)
    so that the file's normals can be told from computed ones."""
    arrays = _ascii_arrays(GEOMETRY / "femur_r.vtp")
    points = arrays["points"]
    c, o = arrays["polys_connectivity"], arrays["polys_offsets"]
    polys = [c[a:b].tolist() for a, b in zip(np.concatenate([[0], o[:-1]]), o)]
    strips = [[0, 1, 2, 3, 4, 5], [6, 7, 8]]
    radial = points - points.mean(axis=0)
    return points, polys, strips, radial / np.linalg.norm(radial, axis=1, keepdims=True)


STYLES = [
    Style("binary", zlib=True),
    Style("binary", header="UInt64", order="BigEndian", point_type="Float64", index_type="Int64"),
    Style("binary-joined", zlib=True, header="UInt64", index_type="UInt32"),
    Style("binary-joined", index_type="UInt64"),
    Style("raw", zlib=True, header="UInt64"),
    Style("raw", point_type="Float64", index_type="UInt32"),
    Style("raw", order="BigEndian", index_type="Int64", zlib=True),
    Style("base64", zlib=True),
    Style("base64", header="UInt64", point_type="Float64", index_type="Int64"),
]


@pytest.mark.parametrize("style", STYLES, ids=lambda s: f"{s.mode}-{'zlib' if s.zlib else 'plain'}-{s.header}-"
                         f"{s.order}-{s.point_type}-{s.index_type}")
def test_binary_and_appended_files_give_the_mesh_of_their_ascii_twin(tmp_path, style):
    points, polys, strips, normals = _femur_twin()
    kept = Style("ascii", point_type=style.point_type, index_type=style.index_type)
    twin = tmp_path / "twin.vtp"
    twin.write_bytes(Writer(kept).file(points, polys, strips, normals))
    other = tmp_path / "other.vtp"
    other.write_bytes(Writer(style).file(points, polys, strips, normals))
    if style.mode == "raw":  # raw appended bytes are not XML: the reader must not parse them as such
        with pytest.raises(etree.XMLSyntaxError):
            etree.fromstring(other.read_bytes())
    a, b = load_mesh(twin), load_mesh(other)
    assert np.array_equal(a.triangles, b.triangles)
    assert np.allclose(a.positions, b.positions, atol=1e-6) and np.allclose(a.normals, b.normals, atol=1e-6)
    assert np.allclose(a.normals, normals, atol=1e-5)  # the file's normals, not computed ones
    assert len(a.triangles) == _triangles_of(np.cumsum([len(p) for p in polys])) + 4 + 1


def test_small_types_and_computed_normals(tmp_path):
    # a unit square as two triangles of a strip: (0 1 2) and (2 1 3), both facing +z
    points = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0]], dtype=float)
    for style in (Style("ascii", index_type="UInt8"), Style("binary", zlib=True, index_type="UInt8")):
        path = tmp_path / f"square-{style.mode}.vtp"
        path.write_bytes(Writer(style).file(points, [], [[0, 1, 2, 3]]))
        mesh = load_mesh(path)
        assert mesh.triangles.tolist() == [[0, 1, 2], [2, 1, 3]]
        assert np.allclose(mesh.normals, [0, 0, 1])


def test_polygons_are_fans_and_strips_keep_their_winding(tmp_path):
    angles = np.radians(np.arange(6) * 60.0)
    hexagon = np.c_[np.cos(angles), np.sin(angles), np.zeros(6)]
    strip = np.array([[0, 0, 1], [1, 0, 1], [0, 1, 1], [1, 1, 1], [0, 2, 1], [1, 2, 1]], dtype=float)
    path = tmp_path / "flat.vtp"
    path.write_bytes(Writer(Style("ascii")).file(np.vstack([hexagon, strip]), [list(range(6))],
                                                 [list(range(6, 12))]))
    mesh = load_mesh(path)
    assert mesh.triangles[:4].tolist() == [[0, 1, 2], [0, 2, 3], [0, 3, 4], [0, 4, 5]]
    p = mesh.positions.astype(float)
    t = mesh.triangles.astype(int)
    faces = np.cross(p[t[:, 1]] - p[t[:, 0]], p[t[:, 2]] - p[t[:, 0]])
    assert len(t) == 8 and (faces[:, 2] > 0).all()  # every triangle faces +z, as the strip does


# ---- broken files -----------------------------------------------------------------------


def _broken(tmp_path, name: str, data: bytes) -> Path:
    path = tmp_path / name
    path.write_bytes(data)
    return path


def _reference_text() -> str:
    return (GEOMETRY / "r_pis.vtp").read_text()


@pytest.mark.parametrize("name, change, message, has_line", [
    ("truncated.vtp", lambda t: t[: len(t) // 2], "not well-formed XML", True),
    ("bad_count.vtp", lambda t: t.replace('NumberOfPoints="26"', 'NumberOfPoints="27"'), "for 27 points", True),
    ("bad_polys.vtp", lambda t: t.replace('NumberOfPolys="32"', 'NumberOfPolys="31"'), "offsets for 31 cells", True),
    ("unknown_type.vtp", lambda t: t.replace('type="Float32"', 'type="Float16"'), "'Float16' is not one of", True),
    ("not_a_number.vtp", lambda t: t.replace("0.000544", "0.0x0544", 1), "'0.0x0544' is not a number", True),
    ("extra_index.vtp", lambda t: t.replace('Name="connectivity" format="ascii">', 'Name="connectivity" '
                                            'format="ascii"> 9 ', 1), "offsets must rise", True),
    ("bad_index.vtp", lambda t: re.sub(r'(Name="connectivity" format="ascii">\s*)\d+', r"\g<1>99", t, count=1),
     "names a point outside 0..25", True),
    ("no_offsets.vtp", lambda t: t.replace('Name="offsets"', 'Name="ends"'), "named 'offsets'", True),
    ("unstructured.vtp", lambda t: t.replace('type="PolyData"', 'type="UnstructuredGrid"', 1), "not a VTK PolyData",
     True),
    ("doctype.vtp", lambda t: t.replace("<VTKFile", '<!DOCTYPE x [<!ENTITY a "b">]>\n<VTKFile', 1), "DOCTYPE",
     False),
])
def test_a_broken_file_names_itself_and_its_line(tmp_path, name, change, message, has_line):
    path = _broken(tmp_path, name, change(_reference_text()).encode())
    with pytest.raises(FileFormatError, match=message) as caught:
        load_mesh(path)
    assert caught.value.path == str(path)
    assert (caught.value.line is not None) == has_line


@pytest.mark.parametrize("style", [Style("raw", zlib=True), Style("base64"), Style("binary", zlib=True)],
                         ids=lambda s: s.mode)
def test_cut_or_corrupt_binary_data_is_an_error_naming_the_file(tmp_path, style):
    points, polys, strips, normals = _femur_twin()
    data = Writer(style).file(points, polys, strips, normals)
    if style.mode == "binary":  # a compressed block's bytes changed
        start = data.index(b'format="binary">') + 40
        data = data[:start] + (b"AAAA" if data[start:start + 4] != b"AAAA" else b"BBBB") + data[start + 4:]
    else:  # the appended data cut in the middle of the points
        data = data[: data.index(b"_", data.index(b"<AppendedData")) + 200]
    path = _broken(tmp_path, "broken.vtp", data)
    with pytest.raises(FileFormatError) as caught:
        load_mesh(path)
    assert caught.value.path == str(path) and caught.value.line is not None


# ---- in the scene: millimetres and the sketch ---------------------------------------------


def _body(*graphics: GraphicObject) -> Body:
    return Body(name="b", joints=(Joint("base", JointType.FIXED, graphics=graphics),))


def test_a_mesh_in_metres_is_drawn_in_millimetres():
    path = GEOMETRY / "femur_r.vtp"
    metres = load_mesh(path)
    body = _body(GraphicObject("femur", mesh=str(path), mesh_scale=(1000.0, 1000.0, 1000.0)))
    low, high = Scene(body).bounds(np.zeros(0))
    m_low, m_high = metres.bounds()
    assert np.allclose(low, m_low * 1000, atol=1e-3) and np.allclose(high, m_high * 1000, atol=1e-3)
    assert 350 < high[1] - low[1] < 500  # a femur is some 40 cm long


def test_a_mirroring_scale_keeps_the_mesh_outside_out(tmp_path):
    path = GEOMETRY / "r_patella.vtp"
    right = Scene(_body(GraphicObject("p", mesh=str(path), mesh_scale=(1000.0, 1000.0, 1000.0)))).meshes["base.p"]
    left = Scene(_body(GraphicObject("p", mesh=str(path), mesh_scale=(1000.0, 1000.0, -1000.0)))).meshes["base.p"]
    assert np.allclose(left.positions[:, 2], -right.positions[:, 2], atol=1e-3)
    assert signed_volume(left) == pytest.approx(signed_volume(right), rel=1e-6)


@pytest.mark.parametrize("content", [None, b"<VTKFile type='PolyData'><PolyData><Piece"], ids=["missing", "broken"])
def test_an_unreadable_mesh_falls_back_to_the_sketch_saying_so_once(tmp_path, content):
    path = tmp_path / "femur.vtp"
    if content is not None:
        path.write_bytes(content)
    graphic = GraphicObject("femur", shape="femur", mesh=str(path), size_mm=(400.0, 40.0, 40.0),
                            mesh_scale=(1000.0, 1000.0, 1000.0))
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        first, second = Scene(_body(graphic)), Scene(_body(graphic))
    messages = [str(w.message) for w in caught if issubclass(w.category, MeshFallbackWarning)]
    assert len(messages) == 1 and str(path) in messages[0] and "sketch" in messages[0]
    sketch = shape_mesh("femur", (400.0, 40.0, 40.0))
    for scene in (first, second):
        assert np.allclose(scene.meshes["base.femur"].positions, sketch.positions)


def test_without_a_shape_an_unreadable_mesh_is_left_out_saying_so_once(tmp_path):
    """An imported body's extra bone (Rajagopal's fibula has no sketch) opened where its mesh is
    not: the rest is drawn, and the one missing file is named."""
    path = _broken(tmp_path, "fibula.vtp", _reference_text()[:300].encode())
    body = _body(GraphicObject("fibula", mesh=str(path), mesh_scale=(1000.0, 1000.0, 1000.0)),
                 GraphicObject("tibia", shape="tibia", size_mm=(380.0, 40.0, 40.0)))
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        scene = Scene(body, subject=Subject(only=("base",)))  # a fixed root's bones are drawn when asked for
    messages = [str(w.message) for w in caught if issubclass(w.category, MeshFallbackWarning)]
    assert len(messages) == 1 and "leaving out" in messages[0] and str(path) in messages[0]
    assert "not well-formed XML" in messages[0]
    assert list(scene.meshes) == ["base.tibia"] and list(scene.selection.roles) == ["base.tibia"]
    assert [item.mesh for item in scene.frame(np.zeros(0)).items] == ["base.tibia"]


def test_a_shape_with_no_built_in_mesh_is_drawn_as_a_box_saying_so_once(monkeypatch):
    """A body file may name a shape this version does not draw (before: the preview stopped with a
    ValueError after ``validate`` had passed the file)."""
    monkeypatch.setattr("rigbridge.preview.scene._warned", set())  # whatever ran before
    graphic = GraphicObject("blob", shape="blob", size_mm=(100.0, 20.0, 30.0))
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        first, second = Scene(_body(graphic)), Scene(_body(graphic))
    messages = [str(w.message) for w in caught if issubclass(w.category, MeshFallbackWarning)]
    assert messages == ["base.blob: no built-in shape 'blob': drawing a box in its place (the shapes: "
                        + ", ".join(SHAPES) + ")"]
    box = shape_mesh("box", (100.0, 20.0, 30.0))
    for scene in (first, second):
        assert np.allclose(scene.meshes["base.blob"].positions, box.positions)
