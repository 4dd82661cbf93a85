"""The live window under Xvfb: it opens, a slider moves the body, a screenshot is saved."""

from __future__ import annotations

import os
import subprocess
import sys
import time

import numpy as np
import pytest

from rigbridge.preview.scene import Overlays

from .xvfb import xvfb_display


@pytest.fixture(scope="module")
def display():
    """A virtual X display of our own (Xvfb), so the test needs no screen."""
    with xvfb_display(90 + os.getpid() % 200, "1600x1000x24") as name:
        previous = os.environ.get("DISPLAY")
        os.environ["DISPLAY"] = name
        yield name
        if previous is None:
            os.environ.pop("DISPLAY", None)
        else:
            os.environ["DISPLAY"] = previous


@pytest.fixture
def window_of(display, gl):
    from rigbridge.preview.window import PreviewWindow

    opened = []

    def open_window(body, **options):
        window = PreviewWindow(body, size=(480, 360), **options)
        window.root.update()
        opened.append(window)
        return window

    yield open_window
    for window in opened:
        window.close()


def test_the_window_opens_with_a_slider_per_dof_and_shows_the_body(knee, window_of, display):
    window = window_of(knee)
    assert window.root.winfo_viewable()
    assert list(window.sliders) == ["femur_tibia.flexion"]  # the knee's only Dof that is not driven
    from PIL import ImageGrab

    screen = np.asarray(ImageGrab.grab(xdisplay=display))
    x, y = window.view.winfo_rootx(), window.view.winfo_rooty()
    shown = screen[y:y + 360, x:x + 480, :3]
    assert shown.shape == (360, 480, 3)
    assert np.abs(shown.astype(int) - window.image.astype(int)).mean() < 3  # what the window shows is the render


def test_a_slider_moves_the_body_and_a_screenshot_is_saved(knee, window_of, tmp_path):
    window = window_of(knee)
    before = window.image.copy()
    window.set_param("femur_tibia.flexion", 0.75)  # 90 degrees
    window.root.update()
    assert window.posture.value("femur_tibia.flexion") == pytest.approx(90)
    assert np.any(np.abs(window.image.astype(int) - before.astype(int)) > 40, axis=2).mean() > 0.01
    assert window.readouts["femur_tibia.flexion"].cget("text") == "90.0 deg"
    path = window.save_screenshot(tmp_path / "shot.png")
    from PIL import Image

    with Image.open(path) as shot:
        assert shot.size == (480, 360)
        assert np.array_equal(np.asarray(shot), window.image)


def test_the_figure_8_envelope_moves_while_the_flexion_slider_drags(arm, window_of):
    window = window_of(arm, overlays=Overlays(limits=True))
    lows = []
    for param in (0.0, 0.25, 0.47, 0.75, 1.0):
        window.set_param("wrist.flexion", param)
        lows.append(window.posture.limits("wrist.abduction")[0])
    assert lows[0] == pytest.approx(-35) and lows[-1] == pytest.approx(-35) and max(lows) > -5


def test_overlay_toggles_and_the_mouse_change_the_picture(knee, window_of):
    window = window_of(knee, overlays=Overlays())
    plain = window.image.copy()
    window.toggles["frames"].set(True)
    window.redraw()
    assert not np.array_equal(window.image, plain)
    framed = window.image.copy()
    window.orbit(30, 0)
    assert not np.array_equal(window.image, framed)
    distance = window.camera.distance_mm
    window.view.event_generate("<Button-5>")  # the wheel, as X reports it
    window.root.update()
    assert window.camera.distance_mm > distance


def pump(window, seconds: float) -> None:
    """Run the window's event loop for a while, as mainloop would."""
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline:
        window.root.update()
        time.sleep(0.005)


def test_with_a_rig_the_sliders_drive_the_servos_and_the_ghost_follows(knee, window_of):
    """``rigbridge preview knee --window --bus sim:knee``, through the command's own rig opening:
    the virtual knee on the real clock, driven by the window's stream."""
    from rigbridge.cli import build_parser
    from rigbridge.cli.rigopt import open_rig

    args = build_parser().parse_args(["preview", "knee", "--window", "--bus", "sim:knee"])
    with open_rig(args, knee) as rig:
        window = window_of(knee, rig=rig)
        window.set_param("femur_tibia.flexion", 0.5)  # 60 degrees
        pump(window, 2.0)
        assert rig.read()["femur_tibia.flexion"] == pytest.approx(60, abs=1.0)
        assert window.ghost[knee.dof_index("femur_tibia.flexion")] == pytest.approx(60, abs=2.0)
        time.sleep(0.6)  # the window stalls (it is starting, a slow frame): the rig's stream does not
        window.set_param("femur_tibia.flexion", 0.25)  # 30 degrees
        pump(window, 2.0)
        assert rig.read()["femur_tibia.flexion"] == pytest.approx(30, abs=1.0)
        assert window.stream.fault is None and rig.watchdog_trips == 0
        window.stream.stop()


def test_a_fault_that_stops_the_rig_is_shown_in_the_window(knee, window_of, capsys):
    from rigbridge.cli import build_parser
    from rigbridge.cli.rigopt import open_rig

    args = build_parser().parse_args(["preview", "knee", "--window", "--bus", "sim:knee"])
    with open_rig(args, knee) as rig:
        window = window_of(knee, rig=rig)
        pump(window, 0.3)
        rig.bus.virtual.faults_of(2).vanished = True  # servo 2 is gone
        pump(window, 1.5)
        assert not window.stream.running
        shown = window.status.cget("text")
        assert "rig stopped" in shown and "servo 2" in shown
        assert "rigbridge: rig stopped" in capsys.readouterr().err


def test_on_a_rig_served_elsewhere_the_sliders_stream_to_its_host_and_the_ghost_is_what_it_measures(knee,
                                                                                                     window_of):
    """``rigbridge preview knee --window --bus zenoh:lab/knee``: a ``rigbridge serve`` process
    holds the virtual knee; the window's stream sends set-points to it, the host's guard checks
    them, and the ghost is the host's joint_states."""
    from rigbridge.net.stream import RemoteStream
    from tests.net.test_host import remote, serving

    with serving("knee", "lab/window") as host, remote(host) as rig:
        stream = RemoteStream(rig, knee.posture()).start()
        window = window_of(knee, stream=stream)
        window.set_param("femur_tibia.flexion", 0.5)  # 60 degrees
        pump(window, 3.0)
        assert rig.read()["femur_tibia.flexion"] == pytest.approx(60, abs=1.0)
        assert window.ghost[knee.dof_index("femur_tibia.flexion")] == pytest.approx(60, abs=2.0)
        window.set_param("femur_tibia.flexion", 1.0)  # 120 degrees, the static maximum: the host clamps past it
        pump(window, 3.0)
        assert rig.read()["femur_tibia.flexion"] <= 120.1
        assert stream.fault is None
        stream.stop()


def dot_colour(window) -> np.ndarray:
    """The chart panel's pixel at the centre of the posture's dot."""
    return window.chart_image[window.chart.dot_pixel].astype(int)


def test_the_wrist_window_has_the_figure_8_chart_with_the_posture_as_a_moving_dot(arm, window_of):
    window = window_of(arm, focus="wrist")
    assert (window.chart.dof_x, window.chart.dof_y) == ("wrist.flexion", "wrist.abduction")
    assert window.chart_view.winfo_viewable()
    before = window.chart_image.copy()
    window.set_param("wrist.flexion", 0.8)
    window.root.update()
    flexion, abduction = window.posture.value("wrist.flexion"), window.posture.value("wrist.abduction")
    assert window.chart.dot_xy == pytest.approx((flexion, abduction))
    assert not np.array_equal(window.chart_image, before)
    assert dot_colour(window).max() < 80  # the dark dot of a posture inside the limits, where it should be


def test_the_dot_is_red_outside_the_limits_and_the_chart_follows_the_other_dofs(arm, window_of):
    outside = arm.posture().set_value("wrist.flexion", 5.0).set_value("wrist.abduction", -30.0)
    assert outside.violations() == ["wrist.abduction"]
    window = window_of(arm, focus="wrist", posture=outside)
    r, g, b = dot_colour(window)
    assert r > 180 and g < 110 and b < 110
    other = next(n for n in window.sliders if not n.startswith("wrist."))
    window.set_param(other, 0.9)
    assert window.chart.stale
    pump(window, 0.8)  # the chart is drawn again a moment after
    assert not window.chart.stale
    assert window.chart.envelope.at[other] == pytest.approx(window.posture.value(other))


def test_a_window_without_a_modifier_to_show_has_no_chart_and_one_can_be_asked_for(knee, arm, window_of):
    assert window_of(knee).chart is None
    assert window_of(arm, focus="wrist", chart=None).chart is None
    chart = window_of(arm, chart=("elbow.flexion", "wrist.flexion")).chart
    assert chart is not None and chart.dof_y == "wrist.flexion"


def test_without_a_display_the_window_says_what_it_needs(gl):
    """No $DISPLAY (a server, an ssh session without -X): one line and exit 2, not Tk's traceback."""
    env = {k: v for k, v in os.environ.items() if k != "DISPLAY"}
    result = subprocess.run([sys.executable, "-m", "rigbridge", "preview", "knee", "--window"], capture_output=True,
                            text=True, env=env, timeout=60)
    assert result.returncode == 2 and "Traceback" not in result.stderr
    assert result.stderr.startswith("rigbridge: error: --window needs a display")
    assert "Xvfb" in result.stderr
