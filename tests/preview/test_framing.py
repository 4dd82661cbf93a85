"""Framing (rigbridge.preview.framing): what a picture shows, where the camera looks, where the
ground lies, checked in pixels.

The measures, on pick-id renders (each bone drawn in its own id) unless a test says otherwise:

- coverage of a bone set: the bounding box of its pixels as a share of the picture's width and
  of its height (the larger of the two is how well it fills the frame: a hanging hand is tall,
  the frame wide), and the share of the picture's pixels it covers;
- the ground's gap: the lowest vertex of the drawn bones minus the ground's height, in mm.

Before this framing, the arm's default picture showed the hand 104 x 24 px in 1280 x 720
(0.08 W, 0.03 H, 0.1 % of the pixels) and the knee's leg filled 0.69 of the height with the
grid 104 mm below the tibia; the thresholds below sit well above those numbers.
"""

from __future__ import annotations

import json
import os
import re
import shlex
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from rigbridge.model import Body
from rigbridge.model.joint import GraphicObject, Joint, JointType
from rigbridge.preview import Camera, Overlays, Scene
from rigbridge.preview.camera import view_direction
from rigbridge.preview.framing import (
    CONTEXT,
    GROUND_PITCH_DEG,
    MARGIN,
    PIVOT_TILT_DEG,
    SUBJECT,
    FramingError,
    Subject,
    shoot,
)
from rigbridge.preview.output import render_image, render_video
from rigbridge.preview.render import BACKGROUND, Renderer
from rigbridge.preview.scene import EFFECTIVE, STATIC_RANGE

from .xvfb import xvfb_display

PROJECT = Path(__file__).resolve().parents[2]
RIGBRIDGE = [sys.executable, "-m", "rigbridge"]
SIZE = (640, 480)
THORAX = ("world_thorax.thorax",)


def aimed(body, values, size=SIZE, overlays=None, view=None, **subject):
    scene = Scene(body, subject=Subject(**subject))
    shot = shoot(scene, values, view=view, overlays=overlays, aspect=size[0] / size[1])
    scene.ground = shot.ground
    return scene, shot


def ids_of(gl, scene, shot, values, size=SIZE) -> np.ndarray:
    with Renderer(scene, size, ctx=gl) as renderer:
        return renderer.render_ids(scene.frame(values), shot.camera)


def coverage(ids: np.ndarray, scene: Scene, keys) -> tuple[float, float, float]:
    """(bounding box width / picture width, height / picture height, share of the pixels)."""
    mask = np.isin(ids, [scene.pick_id(k) for k in keys])
    if not mask.any():
        return 0.0, 0.0, 0.0
    rows, cols = np.nonzero(mask)
    height, width = ids.shape
    return (cols.max() - cols.min() + 1) / width, (rows.max() - rows.min() + 1) / height, float(mask.mean())


def wrist_at(arm, flexion: float) -> np.ndarray:
    return arm.posture().set_value("wrist.flexion", flexion).values


def axis_of(body, values, dof: str) -> np.ndarray:
    placed, _ = body.dof_frames(values)
    i = body.dof_index(dof)
    axis = placed[i][:3, :3] @ np.asarray(body.dof(dof).axis, dtype=float)
    return axis / np.linalg.norm(axis)


# ---- the camera fits points ---------------------------------------------------------------------


@pytest.mark.parametrize("direction", [(1, 0, 0), (0.3, 0.9, -0.2), (-0.5, -0.2, 0.8), (0, 0, 1)])
@pytest.mark.parametrize("aspect", [16 / 9, 0.6])
def test_a_framing_camera_holds_every_point_and_touches_the_margin(direction, aspect):
    points = np.random.default_rng(7).normal(size=(400, 3)) * [40, 300, 80] + [100, 900, -20]
    camera = Camera.framing(points, np.array(direction, dtype=float), aspect=aspect)
    clip = np.c_[points, np.ones(len(points))] @ (camera.projection(aspect) @ camera.view_matrix()).T
    ndc = clip[:, :3] / clip[:, 3:4]
    reach = np.abs(ndc[:, :2]).max(axis=0)
    assert np.all(reach <= 1 / MARGIN + 1e-9) and np.all(np.abs(ndc[:, 2]) < 1)
    assert reach.max() == pytest.approx(1 / MARGIN, abs=1e-6)  # as near as it can be
    low, high = ndc[:, :2].min(axis=0), ndc[:, :2].max(axis=0)
    assert np.all(np.abs(low + high) < 0.01)  # and centred both ways (exactly in the tighter one)
    assert np.allclose(camera.direction, np.array(direction) / np.linalg.norm(direction))


# ---- what is drawn ---------------------------------------------------------------------------------


def test_a_focus_is_the_joint_what_it_moves_and_pale_what_it_sits_in(knee, arm):
    roles = Scene(knee, subject=Subject("femur_tibia")).selection.roles
    assert roles == {"femur_tibia.tibia": SUBJECT, "femur_menisci.medial_meniscus": SUBJECT,
                     "femur_menisci.lateral_meniscus": SUBJECT,
                     "femur_patella.patella": SUBJECT,  # driven by femur_tibia.flexion (a Coupling)
                     "world_femur.femur": CONTEXT}
    wrist = Scene(arm, subject=Subject("wrist")).selection
    assert wrist.roles == {"wrist.hand": SUBJECT, "radioulnar.radius": CONTEXT, "elbow.ulna": CONTEXT}
    assert wrist.overlay_joints == {"wrist"}
    shoulder = Scene(arm, subject=Subject("shoulder")).selection.roles
    assert shoulder["world_thorax.scapula"] == CONTEXT and "world_thorax.thorax" not in shoulder


def test_the_arm_is_drawn_without_its_ribcage_unless_the_thorax_is_the_subject(arm):
    default = Scene(arm).selection.roles
    assert "world_thorax.thorax" not in default and default["world_thorax.scapula"] == SUBJECT
    assert Scene(arm, subject=Subject("world_thorax")).selection.roles["world_thorax.thorax"] == SUBJECT
    assert "world_thorax.thorax" in Scene(arm, subject=Subject(only=("world_thorax",))).selection.roles


def test_a_body_that_is_only_its_fixed_root_draws_the_roots_bones(gl):
    """The rule above leaves out a fixed root's bones that no child touches (the thorax, an
    imported model's ground plate); a body with no other joint to draw keeps them, or the
    picture would be empty (before: a blank PNG, and no ground)."""
    femur = GraphicObject("femur", shape="femur", size_mm=(400.0, 60.0, 80.0))
    bone = Body(name="femur_only", joints=(Joint("base", JointType.FIXED, graphics=(femur,)),))
    assert not bone.dof_names
    scene, shot = aimed(bone, bone.rest_values)
    assert scene.selection.roles == {"base.femur": SUBJECT}
    _, height, share = coverage(ids_of(gl, scene, shot, bone.rest_values), scene, ["base.femur"])
    assert height >= 0.85 and share >= 0.02  # the bone fills the frame
    assert shot.ground is not None


def test_hide_and_only_take_joints_bones_out(arm, knee):
    assert set(Scene(arm, subject=Subject("wrist", only=("wrist",))).selection.roles) == {"wrist.hand"}
    hidden = Scene(knee, subject=Subject(hide=("femur_patella", "femur_menisci"))).selection
    assert set(hidden.roles) == {"world_femur.femur", "femur_tibia.tibia"}
    assert hidden.overlay_joints == {"world_femur", "femur_tibia"}
    assert set(Scene(knee, subject=Subject(only="femur_tibia,femur_patella")).selection.roles) == {
        "femur_tibia.tibia", "femur_patella.patella"}


@pytest.mark.parametrize("subject, message", [
    (Subject("hand"), "no joint 'hand'; its joints are world_thorax, shoulder, elbow, radioulnar, wrist"),
    (Subject("wrist.twist"), "joint 'wrist' has no Dof 'twist'; its Dofs are flexion, abduction"),
    (Subject(hide=("thorax",)), "no joint 'thorax'"),
    (Subject(only=("elbow", "hand")), "no joint 'hand'"),
])
def test_a_wrong_name_is_refused_with_the_names_there_are(arm, subject, message):
    with pytest.raises(FramingError, match=re.escape(message)):
        Scene(arm, subject=subject)


def test_a_sliding_dof_cannot_choose_the_view(knee):
    with pytest.raises(FramingError, match="slides"):
        Scene(knee, subject=Subject("femur_menisci.translation"))


# ---- the view ---------------------------------------------------------------------------------------


def test_the_wrist_is_seen_along_the_axis_of_the_dof_that_matters(arm):
    values = wrist_at(arm, 60)
    _, palm_on = aimed(arm, values, focus="wrist")  # abduction: the Dof the Figure 8 Modifier limits
    assert abs(palm_on.camera.direction @ axis_of(arm, values, "wrist.abduction")) > 0.999
    _, side_on = aimed(arm, values, focus="wrist.flexion")
    assert abs(side_on.camera.direction @ axis_of(arm, values, "wrist.flexion")) > 0.999
    _, named = aimed(arm, values, focus="wrist", view="side")  # --view overrides
    assert np.allclose(named.camera.direction, view_direction("side"))
    # from the same end of the axis at every posture: the picture does not flip palm for back
    directions = [aimed(arm, wrist_at(arm, f), focus="wrist")[1].camera.direction
                  @ axis_of(arm, wrist_at(arm, f), "wrist.abduction") for f in (-70, 5, 80)]
    assert np.allclose(directions, directions[0], atol=1e-6)


def test_a_pivot_is_seen_off_its_axis_not_end_on(arm):
    values = arm.rest_values
    _, shot = aimed(arm, values, focus="radioulnar")
    angle = np.degrees(np.arccos(abs(shot.camera.direction @ axis_of(arm, values, "radioulnar.pronation"))))
    assert angle == pytest.approx(PIVOT_TILT_DEG, abs=0.5)


def test_over_the_ground_the_eye_stays_above_the_horizon(knee):
    _, shot = aimed(knee, knee.rest_values, focus="femur_tibia")  # the flexion axis is level
    assert shot.ground is not None and shot.camera.pitch_deg >= GROUND_PITCH_DEG - 1e-6


def test_an_edge_on_arc_is_left_out(arm):
    scene = Scene(arm, subject=Subject("wrist"))
    values = wrist_at(arm, 5)
    everything = scene.frame(values, Overlays(limits=True))
    palm_on = scene.frame(values, Overlays(limits=True), facing=axis_of(arm, values, "wrist.abduction"))
    static = [c for _, c in everything.segments].count(STATIC_RANGE)
    assert static == 2  # flexion's and abduction's
    assert [c for _, c in palm_on.segments].count(STATIC_RANGE) == 1  # flexion's is a line from there
    assert EFFECTIVE in [c for _, c in palm_on.segments]


# ---- in pixels ---------------------------------------------------------------------------------------


def test_with_focus_wrist_the_hand_fills_the_frame_and_nothing_of_the_thorax_is_drawn(gl, arm):
    values = wrist_at(arm, 60)
    scene, shot = aimed(arm, values, overlays=Overlays(limits=True), focus="wrist")
    ids = ids_of(gl, scene, shot, values)
    width, height, share = coverage(ids, scene, ["wrist.hand"])
    assert max(width, height) >= 0.75 and share >= 0.04  # before: 0.08 W, 0.03 H, 0.1 %
    assert scene.pick_id("world_thorax.thorax") not in ids and scene.pick_id("shoulder.humerus") not in ids
    assert shot.ground is None  # a hand floats


def test_with_only_wrist_no_pixel_is_another_bone(gl, arm):
    values = wrist_at(arm, 60)
    scene, shot = aimed(arm, values, focus="wrist", only=("wrist",))
    ids = ids_of(gl, scene, shot, values)
    assert set(np.unique(ids)) == {0, scene.pick_id("wrist.hand")}
    # and the thorax is there to be seen from this camera when it is drawn: it is not merely off screen
    everything = Scene(arm, subject=Subject(only=tuple(j.name for j in arm.joints)))
    with Renderer(everything, SIZE, ctx=gl) as renderer:
        thorax = renderer.render_ids(everything.frame(values), Camera.looking_from(
            arm.gims(values)[0][:3, 3] + [0, 200, 0], view_direction("iso"), 1600.0))
    assert (thorax == everything.pick_id("world_thorax.thorax")).sum() > 1000


def test_the_wrist_picture_shows_its_limit_arcs_in_orange(gl, arm, tmp_path):
    """In the PNG's colours: at 5 degrees of flexion the Figure 8 Modifier closes ulnar deviation
    (the orange arc, abduction's effective range 0..20, beside the grey -35..20)."""
    path = render_image(arm, wrist_at(arm, 5), tmp_path / "wrist.png", size=SIZE, overlays=Overlays(limits=True),
                        focus="wrist")
    image = np.asarray(Image.open(path)).astype(int)
    orange = np.all(np.abs(image - np.round(np.array(EFFECTIVE[:3]) * 255)) < 40, axis=2)
    assert orange.sum() >= 150  # a visible arc, not a speck (before: a few pixels)
    drawn = np.any(np.abs(image - np.round(np.array(BACKGROUND) * 255)) > 12, axis=2)
    rows = np.nonzero(drawn)[0]
    assert (rows.max() - rows.min()) / SIZE[1] >= 0.85  # bones and arcs from top to bottom


def test_the_knee_fills_the_frame_standing_right_on_the_ground(gl, knee):
    size = (1280, 720)  # the PNG's default
    leg = list(Scene(knee).names)
    scene, shot = aimed(knee, knee.rest_values, size=size)
    ids = ids_of(gl, scene, shot, knee.rest_values, size)
    height = coverage(ids, scene, leg)[1]
    assert height >= 0.85  # before: 0.69 of the height, the rest empty above and below
    lowest = scene.points(knee.rest_values, leg)[:, 1].min()
    assert shot.ground is not None and abs(lowest - shot.ground.y_mm) < 1.0  # before: 104 mm below the tibia
    # and in the picture: the grid's lines reach the tibia's lowest pixels
    with Renderer(scene, size, ctx=gl) as renderer:
        image = renderer.render(scene.frame(knee.rest_values), shot.camera).astype(int)
    rows, cols = np.nonzero(ids == scene.pick_id("femur_tibia.tibia"))
    foot = (rows.max(), int(cols[rows == rows.max()].mean()))
    window = image[foot[0] - 15:foot[0] + 15, foot[1] - 60:foot[1] + 60]
    background = np.round(np.array(BACKGROUND) * 255)
    grid = np.all(np.abs(window - background) > 8, axis=2) & (ids[foot[0] - 15:foot[0] + 15,
                                                                   foot[1] - 60:foot[1] + 60] == 0)
    assert grid.sum() > 20


@pytest.mark.parametrize("body_name, focus, ground", [
    ("knee", "femur_tibia", True), ("knee", "femur_patella", False), ("arm", "wrist", False),
    ("arm", "elbow", False), ("skeleton", "knee_r", True), ("skeleton", "wrist_r", False),
    ("skeleton", None, True), ("arm", None, True),
])
def test_the_ground_is_under_what_the_body_stands_on(request, body_name, focus, ground):
    body = request.getfixturevalue(body_name)
    scene, shot = aimed(body, body.rest_values, focus=focus)
    assert (shot.ground is not None) == ground
    if ground:
        drawn = list(scene.selection.roles)
        assert shot.ground.y_mm == pytest.approx(scene.points(body.rest_values, drawn)[:, 1].min())


def test_a_film_keeps_the_hand_in_frame_at_every_posture(gl, arm, tmp_path):
    from rigbridge import data
    from rigbridge.formats import load_motion
    from rigbridge.motion import Trajectory

    trajectory = Trajectory(load_motion(data.path("wrist_circumduction"), arm), arm)
    postures = trajectory.resolve(np.linspace(trajectory.start_s, trajectory.end_s, 41)).values
    scene, shot = aimed(arm, postures, size=(640, 360), focus="wrist")
    for values in postures:
        hand = scene.points(values, ["wrist.hand"])
        clip = np.c_[hand, np.ones(len(hand))] @ (shot.camera.projection(16 / 9) @ shot.camera.view_matrix()).T
        assert np.abs(clip[:, :2] / clip[:, 3:4]).max() <= 1.0
    with Renderer(scene, (640, 360), ctx=gl) as renderer:
        widths = [coverage(renderer.render_ids(scene.frame(v), shot.camera), scene, ["wrist.hand"])[0] * 640
                  for v in postures[::10]]
    assert min(widths) >= 80  # pixels across, every frame (before: 20 to 50)
    path = render_video(trajectory, tmp_path / "wrist.gif", fps=4, size=(160, 90), focus="wrist")
    assert path.stat().st_size > 1000


# ---- the command line, the window, the docs' pictures ---------------------------------------------------


def test_the_command_takes_focus_hide_and_only(gl, tmp_path):
    out = tmp_path / "wrist.png"
    result = subprocess.run([*RIGBRIDGE, "preview", "arm", "--focus", "wrist", "--hide", "radioulnar,elbow",
                             "--png", str(out), "--size", "160x120"], capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stderr
    bad = subprocess.run([*RIGBRIDGE, "preview", "arm", "--focus", "hand", "--png", str(out)],
                         capture_output=True, text=True, timeout=120)
    assert bad.returncode == 2 and "its joints are world_thorax, shoulder" in bad.stderr


WINDOW_SCRIPT = """
import json
from rigbridge import data, load_body
from rigbridge.preview.window import PreviewWindow
import numpy as np
arm = load_body(data.path("arm"))
window = PreviewWindow(arm, size=(480, 360), focus="wrist", posture=arm.posture().set_value("wrist.flexion", 5))
window.root.update()
ids = window.renderer.render_ids(window.scene.frame(window.posture.values), window.camera)
rows, cols = np.nonzero(ids == window.scene.pick_id("wrist.hand"))
print(json.dumps({"width": int(cols.max() - cols.min() + 1) / 480, "height": int(rows.max() - rows.min() + 1) / 360,
                  "thorax": bool((ids == window.scene.pick_id("world_thorax.thorax")).any()),
                  "viewable": bool(window.root.winfo_viewable())}))
window.close()
"""


def test_the_window_aims_at_its_focus(gl):
    """In a process of its own on an Xvfb of its own (Tk must leave the display before it goes)."""
    with xvfb_display(600 + os.getpid() % 200) as display:
        result = subprocess.run([sys.executable, "-c", WINDOW_SCRIPT], capture_output=True, text=True, timeout=120,
                                env={**os.environ, "DISPLAY": display})
    assert result.returncode == 0, result.stderr
    seen = json.loads(result.stdout.strip().splitlines()[-1])
    assert seen["viewable"] and not seen["thorax"]
    assert max(seen["width"], seen["height"]) >= 0.75


FRAMING = (PROJECT / "docs" / "preview.md").read_text().split("## Framing", 1)[1].split("\n## ", 1)[0]
PICTURES = re.findall(r"^(rigbridge preview .*--png (docs/figures/\S+\.png).*)$", FRAMING, re.M)


def test_the_framing_section_has_its_pictures():
    assert len(PICTURES) >= 3
    for _, picture in PICTURES:
        assert (PROJECT / picture).exists(), picture
        assert f"]({picture.removeprefix('docs/')})" in FRAMING  # shown on the page


@pytest.mark.parametrize("line, picture", PICTURES)
def test_the_pictures_commands_make_them(gl, tmp_path, line, picture):
    args = shlex.split(line)[1:]
    args[args.index(picture)] = str(tmp_path / "out.png")
    result = subprocess.run([*RIGBRIDGE, *args], capture_output=True, text=True, timeout=120, cwd=PROJECT)
    assert result.returncode == 0, result.stderr
    with Image.open(tmp_path / "out.png") as made, Image.open(PROJECT / picture) as committed:
        assert made.size == committed.size


def test_the_pages_framing_example_runs(gl, tmp_path, monkeypatch):
    block = re.findall(r"```python\n(.*?)```", (PROJECT / "docs" / "preview.md").read_text(), re.S)[1]
    monkeypatch.chdir(tmp_path)
    namespace: dict = {}
    exec(compile(block, "docs/preview.md", "exec"), namespace)
    assert (tmp_path / "wrist.png").exists() and namespace["shot"].ground is None
    assert set(namespace["scene"].selection.roles) == {"wrist.hand"}
