"""import-osim keeps OpenSim's meshes: each becomes a graphic with its file, its scale (mm per
mesh unit) and its frame, over the sketch the import draws when the file cannot be read."""

from __future__ import annotations

import math
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from rigbridge.formats import load_body, save_body
from rigbridge.formats.osim import import_osim
from tests.conftest import REFERENCE

FIXTURES = Path(__file__).resolve().parents[2] / "data" / "osim"
OPENSIM = REFERENCE / "opensim"

# A frame of the tibia with a turn about every axis: its orientation is body-fixed x-y-z, radians.
FRAME_T_M = (0.01, -0.02, 0.03)
FRAME_R_RAD = (0.3, -0.5, 0.7)

MESHES_4 = {
    "femur_r": """<attached_geometry><Mesh name="femur_geom"><socket_frame>..</socket_frame>
        <scale_factors>1 1 1</scale_factors><mesh_file>femur.vtp</mesh_file></Mesh></attached_geometry>""",
    "tibia_r": f"""<attached_geometry>
        <Mesh name="tibia_geom"><socket_frame>..</socket_frame><mesh_file>tibia.vtp</mesh_file></Mesh>
        <Mesh name="lost_geom"><socket_frame>..</socket_frame><mesh_file>nowhere.vtp</mesh_file></Mesh>
      </attached_geometry>
      <components><PhysicalOffsetFrame name="fibula_frame"><socket_parent>..</socket_parent>
        <translation>{' '.join(map(str, FRAME_T_M))}</translation>
        <orientation>{' '.join(map(str, FRAME_R_RAD))}</orientation>
        <attached_geometry><Mesh name="fibula_geom"><socket_frame>..</socket_frame>
          <scale_factors>0.9 1 1.1</scale_factors><mesh_file>fibula.vtp</mesh_file></Mesh></attached_geometry>
      </PhysicalOffsetFrame></components>""",
}

MESHES_3 = {
    "femur_r": """<VisibleObject><geometry_files>femur.vtp</geometry_files></VisibleObject>""",
    "tibia_r": f"""<VisibleObject><GeometrySet><objects>
        <DisplayGeometry name="tibia_geom"><geometry_file>tibia.vtp</geometry_file></DisplayGeometry>
        <DisplayGeometry name="lost_geom"><geometry_file>nowhere.vtp</geometry_file></DisplayGeometry>
        <DisplayGeometry name="fibula_geom"><geometry_file>fibula.vtp</geometry_file>
          <transform>{' '.join(map(str, FRAME_R_RAD + FRAME_T_M))}</transform>
          <scale_factors>0.9 1 1.1</scale_factors></DisplayGeometry>
      </objects></GeometrySet><scale_factors>1 1 1</scale_factors></VisibleObject>""",
}


def model_with_meshes(folder: Path, layout: int) -> Path:
    """gait2392's knee with meshes: femur.vtp beside the model, tibia.vtp in Geometry/,
    fibula.vtp in extra/ (for --geometry), nowhere.vtp nowhere."""
    text = (FIXTURES / f"gait2392_knee_{layout}0000.osim").read_text()
    for body, geometry in (MESHES_4 if layout == 4 else MESHES_3).items():
        start = text.index(f'<Body name="{body}">')
        at = text.index("<mass_center>", start)
        text = text[:at] + geometry + "\n" + text[at:]
    (folder / "Geometry").mkdir()
    (folder / "extra").mkdir()
    for place, name in (("", "femur.vtp"), ("Geometry", "tibia.vtp"), ("extra", "fibula.vtp")):
        (folder / place / name).write_text("<VTKFile/>")  # found is all the import asks of it
    path = folder / "knee.osim"
    path.write_text(text)
    return path


def rx(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


def ry(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])


def rz(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


def frame_mm() -> np.ndarray:
    """The fibula frame in the tibia's, in mm, written out by hand: T . Rx . Ry . Rz."""
    m = np.eye(4)
    m[:3, :3] = rx(FRAME_R_RAD[0]) @ ry(FRAME_R_RAD[1]) @ rz(FRAME_R_RAD[2])
    m[:3, 3] = np.array(FRAME_T_M) * 1000
    return m


@pytest.mark.parametrize("layout", [4, 3])
def test_meshes_become_graphics_over_their_sketches(tmp_path, layout):
    result = import_osim(model_with_meshes(tmp_path, layout), ["knee_r"], geometry=[tmp_path / "extra"])
    femur, = result.body.joint("femur_r").graphics
    assert (femur.shape, femur.mesh, femur.mesh_scale) == ("femur", str(tmp_path / "femur.vtp"), (1000.0,) * 3)
    tibia, fibula = result.body.joint("knee_r").graphics
    # The tibia's mesh sits at the body's frame: it shares the sketch's graphic.
    assert (tibia.name, tibia.shape, tibia.mesh) == ("tibia_r", "tibia", str(tmp_path / "Geometry" / "tibia.vtp"))
    assert result.body_frames["tibia_r"] == "knee_r.tibia_r"
    assert (fibula.name, fibula.shape, fibula.mesh) == ("fibula_geom", None, str(tmp_path / "extra" / "fibula.vtp"))
    assert fibula.mesh_scale == pytest.approx((900.0, 1000.0, 1100.0))
    missing = [n for n in result.notes if "not found" in n]
    assert missing == ["1 mesh file not found beside the model, in its Geometry folder or in --geometry: "
                       "nowhere.vtp; its bodies are drawn as sketches"]


@pytest.mark.parametrize("layout", [4, 3])
def test_a_turned_frame_places_its_mesh_as_opensim_does(tmp_path, layout):
    """OpenSim's frame orientation is body-fixed x-y-z in radians, as rigbridge's rotation_deg."""
    result = import_osim(model_with_meshes(tmp_path, layout), ["knee_r"], geometry=[tmp_path / "extra"])
    q = -0.8
    posture = result.body.posture().set_value(result.coordinates["knee_angle_r"].dof,
                                              float(result.coordinates["knee_angle_r"].value(q)))
    gims = result.body.graphic_gims(posture.values)
    tibia = result.frames_at({"knee_angle_r": q})["tibia_r"]
    assert np.abs(gims["knee_r.fibula_geom"] - tibia @ frame_mm()).max() < 1e-9


def test_meshes_are_written_relative_to_the_body_file_and_read_back(tmp_path):
    result = import_osim(model_with_meshes(tmp_path, 4), ["knee_r"], geometry=[tmp_path / "extra"])
    saved = tmp_path / "out" / "knee.xml"
    saved.parent.mkdir()
    save_body(result.body, saved)
    text = saved.read_text()
    assert 'mesh="../Geometry/tibia.vtp"' in text and 'mesh_scale="900 1000 1100"' in text
    again = load_body(saved)
    for joint in result.body.joints:
        assert again.joint(joint.name).graphics == joint.graphics


def test_without_the_files_every_body_is_its_sketch(tmp_path):
    path = tmp_path / "knee.osim"
    path.write_text(model_with_meshes(tmp_path, 4).read_text())
    shutil.rmtree(tmp_path / "Geometry")
    (tmp_path / "femur.vtp").unlink()
    result = import_osim(path, ["knee_r"])
    assert [g.mesh for j in result.body.joints for g in j.graphics] == [None, None]
    assert [n for n in result.notes if "not found" in n] == [
        "4 mesh files not found beside the model, in its Geometry folder or in --geometry: femur.vtp, tibia.vtp, "
        "nowhere.vtp, fibula.vtp; their bodies are drawn as sketches"]


def test_rajagopals_knee_is_drawn_with_its_own_bones():
    result = import_osim(OPENSIM / "Rajagopal2016.osim", ["walker_knee_r", "patellofemoral_r"],
                         geometry=[OPENSIM / "geometry"])
    drawn = {f"{j.name}.{g.name}": (g.shape, Path(g.mesh).name if g.mesh else None, g.mesh_scale)
             for j in result.body.joints for g in j.graphics}
    assert drawn == {
        "femur_r.femur_r": ("femur", "r_femur.vtp", (1000.0,) * 3),
        "walker_knee_r.tibia_r": ("tibia", "r_tibia.vtp", (1000.0,) * 3),
        "walker_knee_r.tibia_r_geom_2": (None, "r_fibula.vtp", (1000.0,) * 3),
        "patellofemoral_r.patella_r": ("patella", "r_patella.vtp", (1000.0,) * 3),
    }
    assert not [n for n in result.notes if "not found" in n]


def test_the_command_line_takes_geometry_and_says_what_it_missed_once(tmp_path):
    shutil.copy(OPENSIM / "Rajagopal2016.osim", tmp_path)
    run = [sys.executable, "-m", "rigbridge", "import-osim", "Rajagopal2016.osim", "--joints",
           "walker_knee_r,patellofemoral_r", "-o", "knee.xml"]
    bare = subprocess.run(run, cwd=tmp_path, capture_output=True, text=True, timeout=120, check=True)
    assert [line for line in bare.stderr.splitlines() if "not found" in line] == [
        "rigbridge: note: 4 mesh files not found beside the model, in its Geometry folder or in --geometry: "
        "r_femur.vtp, r_tibia.vtp, r_fibula.vtp, r_patella.vtp; their bodies are drawn as sketches"]
    meshed = subprocess.run([*run, "--geometry", str(OPENSIM / "geometry")], cwd=tmp_path, capture_output=True,
                            text=True, timeout=120, check=True)
    assert "not found" not in meshed.stderr
    graphics = [g for j in load_body(tmp_path / "knee.xml").joints for g in j.graphics]
    assert [Path(g.mesh).name for g in graphics] == ["r_femur.vtp", "r_tibia.vtp", "r_fibula.vtp", "r_patella.vtp"]
    assert all(Path(g.mesh).is_file() for g in graphics)  # the relative paths the file wrote still lead there


@pytest.mark.parametrize("layout", [4, 3])
def test_a_mesh_with_a_zero_scale_factor_is_left_out_and_the_body_saves_and_loads(tmp_path, layout):
    """A zero factor would flatten the bone; a body file refuses it (docs/formats.md), so the
    import leaves that mesh out, as it does any mesh element it cannot read."""
    path = model_with_meshes(tmp_path, layout)
    path.write_text(path.read_text().replace("<scale_factors>0.9 1 1.1</scale_factors>",
                                             "<scale_factors>0.9 0 1.1</scale_factors>"))
    result = import_osim(path, ["knee_r"], geometry=[tmp_path / "extra"])
    assert [g.name for g in result.body.joint("knee_r").graphics] == ["tibia_r"]
    saved = tmp_path / "knee.xml"
    save_body(result.body, saved)
    assert [g.name for g in load_body(saved).joint("knee_r").graphics] == ["tibia_r"]
