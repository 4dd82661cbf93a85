"""The range chart (`rigbridge chart`): its data against the model, then the picture and the command.

The data tests sample what the chart draws (the Envelope: its bounds, its feasible grid, its boxes) and
hold it to the Modifier's own curves and to ``Body.resolve``; the picture is only checked to be a PNG.
"""

from __future__ import annotations

import csv
import subprocess
import sys

import numpy as np
import pytest

from rigbridge import data, load_motion
from rigbridge.charts import draw_envelope, envelope
from rigbridge.cli import main
from rigbridge.cli.chart import motion_paths, record_paths
from rigbridge.errors import FileFormatError, PostureError
from rigbridge.guard import check_motion
from rigbridge.motion import Trajectory

FLEXION, ABDUCTION = "wrist.flexion", "wrist.abduction"


def figure8_minimum(flexion: np.ndarray) -> np.ndarray:
    """arm.xml's Modifier, written out: -35 + 140 p - 140 p^2 over the flexion parameter p."""
    p = (np.asarray(flexion) + 70.0) / 150.0
    return -35.0 + 140.0 * p - 140.0 * p**2


@pytest.fixture(scope="module")
def wrist(arm):
    return envelope(arm, FLEXION, ABDUCTION)


# ---- the data ---------------------------------------------------------------------------------

def test_abduction_range_at_each_flexion_is_the_static_range_cut_by_the_modifier(arm, wrist):
    (modifier,) = arm.modifiers
    assert (modifier.influenced, modifier.influencer) == (ABDUCTION, FLEXION)
    samples = wrist.xs[::12]
    assert samples[0] == -70 and samples[-1] == 80 and len(samples) > 15
    p = (samples + 70) / 150  # the flexion parameter the Modifier reads (its input is "param")
    np.testing.assert_allclose(wrist.y_lower[::12], np.maximum(-35.0, modifier.min_curve(p)), atol=1e-9)
    np.testing.assert_allclose(wrist.y_lower[::12], np.maximum(-35.0, figure8_minimum(samples)), atol=1e-9)
    np.testing.assert_allclose(wrist.y_upper, 20.0)  # no max curve: the static maximum
    # Figure 8's numbers: -35 at both ends of flexion, 0 at 5 degrees (parameter 0.5).
    assert wrist.y_lower[0] == pytest.approx(-35) and wrist.y_lower[-1] == pytest.approx(-35)
    assert np.interp(5.0, wrist.xs, wrist.y_lower) == pytest.approx(0.0, abs=1e-9)
    assert wrist.y_lower.max() == pytest.approx(0.0, abs=1e-9)
    # Flexion's own range does not depend on abduction.
    np.testing.assert_allclose(wrist.x_lower, -70.0)
    np.testing.assert_allclose(wrist.x_upper, 80.0)


def test_the_orange_line_is_the_modifiers_curve(arm, wrist):
    (bound,) = wrist.bounds
    assert (bound.side, bound.influenced, bound.influencer) == ("min", ABDUCTION, FLEXION)
    np.testing.assert_array_equal(bound.along, wrist.xs)
    np.testing.assert_allclose(bound.bound, figure8_minimum(wrist.xs), atol=1e-9)
    assert wrist.modifiers == ("Modifier of wrist.abduction by wrist.flexion",)
    assert wrist.other_modifiers == ()
    assert bound.label == "Modifier: minimum of wrist.abduction"


def test_feasible_grid_agrees_with_resolve_posture_by_posture(arm, wrist):
    rng = np.random.default_rng(8)
    points = [(int(i), int(j)) for i, j in zip(rng.integers(0, len(wrist.xs), 12), rng.integers(0, len(wrist.ys), 12))]
    points += [(120, 0), (120, 240), (0, 0), (240, 0)]  # flexion 5 at both ends of abduction; the corners
    for i, j in points:
        x, y = wrist.xs[i], wrist.ys[j]
        posture = arm.posture().set_value(FLEXION, x).set_value(ABDUCTION, y)
        inside = not posture.violations() and not posture.infeasible()
        assert bool(wrist.feasible[j, i]) == inside, (x, y)
        assert (wrist.margin[j, i] >= 0) == inside
    assert wrist.xs[120] == pytest.approx(5.0)
    assert not wrist.feasible[0, 120] and wrist.feasible[240, 120]
    # And all of it at once: the grid is resolve's within_limits of both Dofs.
    gx, gy = np.meshgrid(wrist.xs, wrist.ys)
    requests = np.repeat(arm.rest_values[None, :], gx.size, axis=0)
    ix, iy = arm.dof_index(FLEXION), arm.dof_index(ABDUCTION)
    requests[:, ix], requests[:, iy] = gx.ravel(), gy.ravel()
    within = arm.resolve(requests).within_limits[:, [ix, iy]].all(axis=1)
    np.testing.assert_array_equal(wrist.feasible.ravel(), within)


def test_the_feasible_region_is_not_convex(wrist):
    near_bottom = 1  # abduction -34.77
    left, right, middle = 0, len(wrist.xs) - 1, 120  # flexion -70, 80 and 5
    assert wrist.feasible[near_bottom, left] and wrist.feasible[near_bottom, right]
    assert not wrist.feasible[near_bottom, middle]  # the segment between two feasible postures leaves the region


def test_static_and_comfort_boxes_are_the_dofs_ranges(arm, knee, wrist):
    assert wrist.static_x == (-70, 80) and wrist.static_y == (-35, 20)
    assert wrist.comfort_x == wrist.static_x and not wrist.has_comfort  # the arm gives no comfort ranges
    assert wrist.xs[0] == -70 and wrist.xs[-1] == 80 and wrist.ys[0] == -35 and wrist.ys[-1] == 20
    assert (wrist.unit_x, wrist.unit_y) == ("deg", "deg")
    assert (wrist.label_x, wrist.label_y) == ("wrist flexion (deg)", "wrist abduction (deg)")
    knee_chart = envelope(knee, "femur_tibia.flexion", "femur_patella.anterior")
    assert knee_chart.comfort_x == (0, 100) and knee_chart.has_comfort
    assert knee_chart.unit_y == "mm" and knee_chart.label_y == "femur_patella anterior (mm)"


def test_the_knee_has_no_modifiers_its_envelope_is_the_static_box_and_a_driven_dof_follows_its_coupling(knee):
    chart = envelope(knee, "femur_tibia.flexion", "femur_tibia.rotation", samples=61)
    assert chart.feasible.all() and chart.bounds == () and chart.modifiers == ()
    np.testing.assert_allclose(chart.y_lower, -10) and np.testing.assert_allclose(chart.y_upper, 10)
    np.testing.assert_allclose(chart.x_lower, 0) and np.testing.assert_allclose(chart.x_upper, 120)
    assert chart.driven_y and not chart.driven_x
    (coupling,) = [c for c in knee.couplings if c.driven == "femur_tibia.rotation"]
    assert chart.reachable is not None
    np.testing.assert_allclose(chart.reachable[:, 0], chart.xs)
    np.testing.assert_allclose(chart.reachable[:, 1], coupling.curve(chart.xs))
    # Two driven Dofs (both follow flexion, at rest here): one point.
    both = envelope(knee, "femur_tibia.rotation", "femur_menisci.translation", samples=5)
    assert both.reachable is not None and both.reachable.shape == (1, 2)


def test_when_the_x_dofs_limits_depend_on_y(skeleton):
    """The hamstrings: hip flexion's maximum is a curve of knee flexion (by value)."""
    chart = envelope(skeleton, "hip_r.flexion", "knee_r.flexion", samples=91)
    (modifier,) = [m for m in skeleton.modifiers if m.influenced == "hip_r.flexion"]
    np.testing.assert_allclose(chart.x_upper, np.minimum(120.0, modifier.max_curve(chart.ys)))
    np.testing.assert_allclose(chart.y_lower, 0) and np.testing.assert_allclose(chart.y_upper, 135)
    (bound,) = chart.bounds
    assert bound.side == "max" and bound.influenced == "hip_r.flexion"
    np.testing.assert_allclose(bound.bound, modifier.max_curve(chart.ys))
    for i, j in [(0, 0), (90, 0), (90, 90), (70, 10), (70, 60)]:
        posture = skeleton.posture().set_value("hip_r.flexion", chart.xs[i]).set_value("knee_r.flexion", chart.ys[j])
        assert bool(chart.feasible[j, i]) == (not posture.violations()), (chart.xs[i], chart.ys[j])


def test_at_puts_the_other_dofs_and_its_modifiers_are_named(skeleton, arm):
    chart = envelope(skeleton, "hip_r.flexion", "ankle_r.dorsiflexion", at={"knee_r.flexion": 10.0}, samples=11)
    assert chart.requests[skeleton.dof_index("knee_r.flexion")] == 10.0
    assert chart.at == {"knee_r.flexion": 10.0}
    assert chart.bounds == ()  # no Modifier relates hip and ankle; the knee bounds both
    assert set(chart.other_modifiers) == {"Modifier of ankle_r.dorsiflexion by knee_r.flexion",
                                          "Modifier of hip_r.flexion by knee_r.flexion"}
    np.testing.assert_allclose(chart.y_upper, 12.0)  # dorsiflexion's maximum at 10 degrees of knee flexion
    np.testing.assert_allclose(chart.x_upper, 85.0 + 35.0 * 10 / 90)
    moved = envelope(arm, FLEXION, ABDUCTION, at={"elbow.flexion": 90}, samples=5)
    assert moved.requests[arm.dof_index("elbow.flexion")] == 90


@pytest.mark.parametrize(("dofs", "at", "words"), [
    (("wrist.flexon", ABDUCTION), None, "has no Dof 'wrist.flexon'; its Dofs are shoulder.flexion"),
    ((FLEXION, FLEXION), None, "not 'wrist.flexion' against itself"),
    ((FLEXION, ABDUCTION), {FLEXION: 3.0}, "'wrist.flexion' is one of the two charted Dofs"),
    ((FLEXION, ABDUCTION), {"elbow": 3.0}, "has no Dof 'elbow'"),
])
def test_bad_requests_are_posture_errors(arm, dofs, at, words):
    with pytest.raises(PostureError, match=words):
        envelope(arm, *dofs, at=at)


def test_at_cannot_set_a_driven_dof(knee):
    with pytest.raises(PostureError, match="driven by a Coupling"):
        envelope(knee, "femur_tibia.flexion", "femur_patella.anterior", at={"femur_tibia.rotation": 2.0})


def test_motion_paths_are_the_trajectorys_asked_and_the_guards_clamped_path_lies_inside(arm, wrist):
    asked, given, moved = motion_paths(arm, "wrist_circumduction", FLEXION, ABDUCTION)
    trajectory = Trajectory(load_motion(data.path("wrist_circumduction"), arm), arm)
    times = np.arange(trajectory.start_s, trajectory.end_s + 1e-9, 0.01)
    requests, _ = trajectory.requests(times)
    columns = [arm.dof_index(FLEXION), arm.dof_index(ABDUCTION)]
    np.testing.assert_allclose(asked, requests[:, columns])
    np.testing.assert_allclose(given, check_motion(trajectory, 100.0).given[:, columns])
    assert moved == []  # the motion moves the wrist only
    outside = ~wrist.contains(asked[:, 0], asked[:, 1])
    assert 100 < outside.sum() < len(asked)  # about 2.35 s to 3.65 s asks for what the Modifier cuts off
    assert wrist.contains(given[:, 0], given[:, 1], tolerance=1e-6).all()
    np.testing.assert_allclose(given[~outside], asked[~outside])  # the guard changes only what is outside
    np.testing.assert_allclose(given[outside, 1], figure8_minimum(given[outside, 0]), atol=1e-9)  # onto the line


def write_recording(path, body, asked: np.ndarray, sent: np.ndarray, times: np.ndarray) -> None:
    """A recording as docs/recording-format.md lays it out: t_s, then asked, sent, measured per Dof."""
    with path.open("w", newline="", encoding="utf-8") as f:
        out = csv.writer(f)
        out.writerow(["t_s", *(f"{d}.{c}" for d in body.dof_names for c in ("asked", "sent", "measured"))])
        for k, t in enumerate(times):
            out.writerow([f"{t:.6f}", *(f"{v:.6g}" for i in range(len(body.dof_names))
                                        for v in (asked[k, i], sent[k, i], sent[k, i]))])


@pytest.fixture(scope="module")
def recording(arm, tmp_path_factory):
    trajectory = Trajectory(load_motion(data.path("wrist_circumduction"), arm), arm)
    check = check_motion(trajectory, 50.0)
    path = tmp_path_factory.mktemp("run") / "run.csv"
    write_recording(path, arm, check.asked, check.given, check.times_s)
    return path, check


def test_record_paths_read_the_asked_and_sent_columns(arm, recording):
    path, check = recording
    asked, sent = record_paths(str(path), FLEXION, ABDUCTION)
    columns = [arm.dof_index(FLEXION), arm.dof_index(ABDUCTION)]
    np.testing.assert_allclose(asked, check.asked[:, columns], rtol=1e-5, atol=1e-4)
    np.testing.assert_allclose(sent, check.given[:, columns], rtol=1e-5, atol=1e-4)
    with pytest.raises(FileFormatError, match="no column femur_tibia.flexion.asked"):
        record_paths(str(path), "femur_tibia.flexion", FLEXION)


@pytest.mark.parametrize("cell, says", [("nan", "'nan'"), ("inf", "'inf'"), ("-Infinity", "'-Infinity'"),
                                         ("x", "'x'")])
def test_a_recording_cell_that_is_no_finite_number_is_refused_at_its_line(recording, tmp_path, cell, says):
    """An empty cell is a value nobody measured; a cell of NaN or an infinity is not a recording's
    (before: matplotlib failed on the axis limits)."""
    rows = recording[0].read_text().splitlines()
    header = rows[0].split(",")
    row = rows[3].split(",")
    row[header.index(f"{ABDUCTION}.sent")] = cell
    broken = tmp_path / "broken.csv"
    broken.write_text("\n".join([*rows[:3], ",".join(row), *rows[4:]]) + "\n")
    with pytest.raises(FileFormatError, match=rf":4: {ABDUCTION}.sent is not a finite number: {says}$"):
        record_paths(str(broken), FLEXION, ABDUCTION)


def test_a_recording_that_is_not_text_is_refused(tmp_path):
    binary = tmp_path / "run.csv"
    binary.write_bytes(b"t_s,\xff\xfe\x00\x01\n")
    with pytest.raises(FileFormatError, match="not a rigbridge recording: it is not UTF-8 text"):
        record_paths(str(binary), FLEXION, ABDUCTION)


# ---- the picture and the command --------------------------------------------------------------

def is_png(path) -> bool:
    return path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_draw_envelope_writes_a_png_whole_of_the_size_asked(tmp_path, wrist):
    from PIL import Image

    picture = tmp_path / "wrist.png"
    picture.write_bytes(b"old")
    assert draw_envelope(wrist, picture, size=(800, 500)) == picture
    assert is_png(picture) and Image.open(picture).size == (800, 500)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["wrist.png"]  # written beside it, renamed over it


def test_chart_command_draws_the_wrist_with_a_motion(tmp_path, capsys):
    picture = tmp_path / "wrist.png"
    code = main(["chart", "arm", FLEXION, ABDUCTION, "--png", str(picture), "--motion", "wrist_circumduction"])
    out, err = capsys.readouterr()
    assert code == 0, err
    assert out == f"wrote {picture}\n" and err == ""
    assert is_png(picture) and picture.stat().st_size > 30_000  # a picture, not an empty frame


def test_chart_command_draws_a_recorded_run(tmp_path, capsys, recording):
    picture = tmp_path / "run.png"
    code = main(["chart", "arm", FLEXION, ABDUCTION, "--png", str(picture), "--record", str(recording[0]),
                 "--size", "900x600", "--at", "elbow.flexion=90"])
    out, err = capsys.readouterr()
    assert code == 0, err
    assert out == f"wrote {picture}\n" and is_png(picture)


def test_chart_command_charts_a_driven_dof_and_says_so(tmp_path, capsys):
    picture = tmp_path / "knee.png"
    code = main(["chart", "knee", "femur_tibia.flexion", "femur_tibia.rotation", "--png", str(picture)])
    out, err = capsys.readouterr()
    assert code == 0 and is_png(picture) and out == f"wrote {picture}\n"
    assert "femur_tibia.rotation is driven by a Coupling" in err


@pytest.mark.parametrize(("args", "words"), [
    ([FLEXION, "wrist.flexon"], "rigbridge: error: body 'arm' has no Dof 'wrist.flexon'; its Dofs are "),
    ([FLEXION, FLEXION], "rigbridge: error: chart one Dof against another, not 'wrist.flexion' against itself"),
    ([FLEXION, ABDUCTION, "--at", "elbow.flexion"], "cannot read --at 'elbow.flexion': write JOINT.DOF=VALUE"),
    ([FLEXION, ABDUCTION, "--motion", "knee_flexion_cycle"], "body 'arm' has no Dof 'femur_tibia.flexion'"),
])
def test_chart_command_refuses_bad_input_with_status_2(tmp_path, capsys, args, words):
    picture = tmp_path / "x.png"
    code = main(["chart", "arm", *args[:2], "--png", str(picture), *args[2:]])
    out, err = capsys.readouterr()
    assert code == 2 and out == ""
    assert words in err and len(err.strip().splitlines()) == 1
    assert not picture.exists()


def test_chart_command_refuses_a_bad_size_and_two_paths(tmp_path, capsys):
    for extra in (["--size", "12"], ["--motion", "wrist_circumduction", "--record", "run.csv"]):
        with pytest.raises(SystemExit) as stop:
            main(["chart", "arm", FLEXION, ABDUCTION, "--png", str(tmp_path / "x.png"), *extra])
        assert stop.value.code == 2
    err = capsys.readouterr().err
    assert "is not WIDTHxHEIGHT" in err and "not allowed with argument --motion" in err


def test_chart_has_help_with_examples():
    result = subprocess.run([sys.executable, "-m", "rigbridge", "chart", "--help"], capture_output=True, text=True)
    assert result.returncode == 0 and "usage: rigbridge chart" in result.stdout
    assert "examples:" in result.stdout and "--motion wrist_circumduction" in result.stdout
    listing = subprocess.run([sys.executable, "-m", "rigbridge", "--help"], capture_output=True, text=True).stdout
    assert "chart" in listing


def test_two_dofs_no_modifier_relates_fill_their_static_box(arm):
    chart = envelope(arm, "shoulder.flexion", "elbow.flexion", samples=7)
    assert chart.feasible.all() and chart.bounds == () and chart.other_modifiers == () and chart.reachable is None
    assert (chart.margin >= 0).all() and chart.margin.min() == 0  # zero on the static box's edges


def test_the_docs_page_example_runs_and_its_picture_is_there(tmp_path, monkeypatch):
    from pathlib import Path

    docs = Path(__file__).resolve().parents[2] / "docs"
    page = (docs / "charts.md").read_text()
    assert "](figures/chart-wrist-figure8.png)" in page and is_png(docs / "figures" / "chart-wrist-figure8.png")
    example = page.split("```python\n", 1)[1].split("```", 1)[0]
    monkeypatch.chdir(tmp_path)
    exec(compile(example, "docs/charts.md", "exec"), {})
    assert is_png(tmp_path / "wrist.png")
