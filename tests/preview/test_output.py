"""Images and videos as files, the preview command, and what happens without GL."""

from __future__ import annotations

import signal
import subprocess
import sys
import time

import numpy as np
import pytest
from PIL import Image

from rigbridge import data
from rigbridge.errors import RigbridgeError
from rigbridge.formats import load_motion
from rigbridge.motion import Trajectory
from rigbridge.preview import context
from rigbridge.preview.caption import caption_text
from rigbridge.preview.output import parse_size, render_image, render_video
from rigbridge.preview.scene import OUTSIDE, Scene

RIGBRIDGE = [sys.executable, "-m", "rigbridge"]


def test_an_image_is_a_png_of_the_size_asked(gl, knee, tmp_path):
    path = render_image(knee, knee.rest_values, tmp_path / "knee.png", size=(400, 300), view="front")
    with Image.open(path) as image:
        assert image.format == "PNG" and image.size == (400, 300)
        assert len(np.unique(np.asarray(image).reshape(-1, 3), axis=0)) > 50  # shaded, not flat


def test_a_gif_has_a_frame_per_step_of_the_motion(gl, knee, tmp_path):
    motion = load_motion(data.path("knee_flexion_cycle"), knee)
    seen = []
    path = render_video(Trajectory(motion, knee), tmp_path / "knee.gif", fps=5, size=(160, 90),
                        progress=lambda done, total: seen.append((done, total)))
    with Image.open(path) as gif:
        assert gif.n_frames == 21  # 4 s at 5 frames a second, both ends
    assert seen[-1] == (21, 21)


def test_an_mp4_holds_the_motion(gl, knee, tmp_path):
    imageio = pytest.importorskip("imageio.v2", reason="MP4 needs the preview extra (imageio-ffmpeg)")
    motion = load_motion(data.path("knee_flexion_cycle"), knee)
    path = render_video(Trajectory(motion, knee), tmp_path / "knee.mp4", fps=10, size=(160, 96))
    frames = imageio.mimread(path, memtest=False)
    assert len(frames) == 41 and frames[0].shape == (96, 160, 3)
    assert np.abs(frames[0].astype(int) - frames[20].astype(int)).max() > 50  # flexed halfway: it moved


def test_a_video_is_written_whole_or_not_at_all(gl, knee, tmp_path):
    motion = load_motion(data.path("knee_flexion_cycle"), knee)

    def interrupt(done, total):
        if done == 3:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        render_video(Trajectory(motion, knee), tmp_path / "knee.gif", fps=5, size=(64, 64), progress=interrupt)
    assert list(tmp_path.iterdir()) == []


def test_sigterm_while_a_video_is_written_leaves_no_file_and_exits_130(gl, tmp_path):
    """SIGTERM (a `timeout`, a service stopping) is handled as Ctrl-C: the temporary beside the
    video is removed and the command says it was interrupted (before: a stray hidden file)."""
    out = tmp_path / "knee.gif"
    process = subprocess.Popen([*RIGBRIDGE, "preview", "knee", "--motion", "knee_flexion_cycle", "--video", str(out),
                                "--fps", "1000", "--size", "64x64"], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                               text=True)
    deadline = time.monotonic() + 60
    while not list(tmp_path.iterdir()) and time.monotonic() < deadline:  # the temporary is being written
        time.sleep(0.02)
    assert list(tmp_path.iterdir()), "no temporary appeared"
    process.send_signal(signal.SIGTERM)
    _, err = process.communicate(timeout=60)
    assert process.returncode == 130, err
    assert err.strip().splitlines()[-1] == "rigbridge: interrupted"
    assert list(tmp_path.iterdir()) == []


def test_sizes_are_read_and_checked():
    assert parse_size("1280x720") == (1280, 720)
    for bad in ("1280", "0x10", "axb", "100000x10"):
        with pytest.raises(ValueError, match="is not a size"):
            parse_size(bad)


def test_without_gl_the_error_names_what_to_install(monkeypatch):
    import moderngl

    def no_egl(**options):
        raise Exception("libEGL.so.1: cannot open shared object file")

    monkeypatch.setattr(moderngl, "create_standalone_context", no_egl)
    with pytest.raises(context.PreviewUnavailable, match="apt install libegl1 libgl1 libgl1-mesa-dri") as caught:
        context.create_context()
    assert isinstance(caught.value, RigbridgeError) and "libEGL.so.1" in str(caught.value)


def test_the_preview_command_writes_a_png(gl, tmp_path):
    out = tmp_path / "knee.png"
    result = subprocess.run([*RIGBRIDGE, "preview", "knee", "--pose", "femur_tibia.flexion=90", "--png", str(out),
                             "--size", "320x200", "--view", "side", "--overlays", "limits"],
                            capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stderr
    assert f"wrote {out}" in result.stdout
    with Image.open(out) as image:
        assert image.size == (320, 200)


def test_a_posture_outside_the_limits_is_drawn_flagged_as_pose_flags_it_and_exits_1(gl, tmp_path):
    """The teacher's 160 degree knee: the picture is written, and the command says why it is
    impossible, in pose's words, with what set the limit."""
    out = tmp_path / "over.png"
    result = subprocess.run([*RIGBRIDGE, "preview", "knee", "--pose", "femur_tibia.flexion=160", "--png", str(out),
                             "--size", "320x200"], capture_output=True, text=True, timeout=120)
    assert result.returncode == 1
    assert out.exists() and "outside the effective limits" in result.stdout
    assert "femur_tibia.flexion is outside its effective range: 160 deg is above its max 120 deg" in result.stderr
    posed = subprocess.run([*RIGBRIDGE, "pose", "knee", "femur_tibia.flexion=160"], capture_output=True, text=True,
                           timeout=120)
    flagged = [line for line in result.stderr.splitlines() if line.startswith("rigbridge: femur_tibia")]
    assert flagged and all(line in posed.stderr for line in flagged)
    with Image.open(out) as image:
        assert red_share(np.asarray(image.convert("RGB"))) > 0.01  # the tibia, which flexion moves, in red


def red_share(picture: np.ndarray) -> float:
    """The share of the picture in the red of bones moved by a Dof outside its range (shaded:
    red well above green and blue, which bone, cartilage, grid and band never are)."""
    rgb = picture.astype(int)
    red = (rgb[..., 0] - rgb[..., 1] > 90) & (rgb[..., 0] - rgb[..., 2] > 90)
    return float(red.mean())


def test_only_the_bones_of_the_offending_joint_are_red_and_the_caption_says_outside(gl, knee, tmp_path):
    inside = knee.posture().set_value("femur_tibia.flexion", 120.0)
    assert not inside.violations()
    with Image.open(render_image(knee, inside.values, tmp_path / "in.png", size=(320, 200))) as image:
        assert red_share(np.asarray(image.convert("RGB"))) == 0.0
    beyond = knee.posture().set_value("femur_tibia.flexion", 160.0)
    assert "femur_tibia.flexion 160.0 deg (OUTSIDE its range 0..120)" in caption_text(knee, beyond.values)
    frame = Scene(knee).frame(beyond.values)
    red = {item.mesh.partition(".")[0] for item in frame.items if item.color == OUTSIDE}
    assert "femur_tibia" in red and "femur" not in red  # the thigh bone is not what broke the limit


@pytest.mark.parametrize(("args", "message"), [
    (["knee"], "say what to draw"),
    (["knee", "--video", "x.mp4"], "--video needs --motion"),
    (["knee", "--png", "x.png", "--pose", "femur_tibia.nothing=3"], "has no Dof 'femur_tibia.nothing'"),
    (["arm", "--png", "x.png", "--chart", "wrist.flexion,wrist.abduction"], "--chart goes with --window"),
    (["arm", "--window", "--chart", "wrist.flexion"], "is not DOF_X,DOF_Y"),
])
def test_the_preview_command_refuses_what_it_cannot_do(args, message):
    result = subprocess.run([*RIGBRIDGE, "preview", *args], capture_output=True, text=True, timeout=120)
    assert result.returncode == 2 and message in result.stderr


def test_the_preview_command_has_help():
    result = subprocess.run([*RIGBRIDGE, "preview", "--help"], capture_output=True, text=True, timeout=120)
    assert result.returncode == 0 and "--overlays" in result.stdout and "--window" in result.stdout
