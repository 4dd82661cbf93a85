"""Acceptance: imported OpenSim knees reproduce OpenSim's own sweeps (../shared/reference/opensim).

gait2392's knee_r and Rajagopal2016's walker_knee_r + patellofemoral_r, imported and also
written to a body file and read back (what a user gets from ``rigbridge import-osim -o``): the
tibia's origin and orientation and the patella's origin, in the femur's frame, over the whole
sweep, within 0.01 mm and 0.01 degrees (the issue's tolerance) and in fact far closer.
"""

from __future__ import annotations

import numpy as np
import pytest

from rigbridge.formats import load_body, save_body
from rigbridge.formats.osim import import_osim
from rigbridge.formats.osim.geometry import xyz_degrees
from tests.conftest import REFERENCE, read_csv

OPENSIM = REFERENCE / "opensim"
TOLERANCE_MM = TOLERANCE_DEG = 0.01  # the issue's


def imported(tmp_path, model: str, joints: list[str], name: str):
    """(body as imported, the same body read back from the file import-osim writes, frames)."""
    result = import_osim(OPENSIM / model, joints, name)
    save_body(result.body, tmp_path / f"{name}.xml")
    return result.body, load_body(tmp_path / f"{name}.xml"), result.body_frames


def frames_at(body, frames, dof: str, angle_deg: float) -> dict[str, np.ndarray]:
    values = body.posture().set_value(dof, angle_deg).values
    gims = body.graphic_gims(values)
    return {osim_body: gims[key] for osim_body, key in frames.items()}


def test_gait2392_knee_reproduces_the_tibia_sweep(tmp_path):
    rows = read_csv("opensim/gait2392_knee_tibia_sweep.csv")
    assert len(rows) == 13
    for body in imported(tmp_path, "gait2392_thelen2003muscle.osim", ["knee_r"], "gait_knee")[:2]:
        frames = {"tibia_r": "knee_r.tibia_r"}
        for row in rows:
            tibia = frames_at(body, frames, "knee_r.knee_angle_r", float(row["knee_angle_deg"]))["tibia_r"]
            expected_mm = [float(row[f"tibia_{c}_in_femur_m"]) * 1000 for c in "xyz"]
            assert np.abs(tibia[:3, 3] - expected_mm).max() < 1e-3, row["knee_angle_deg"]
            # gait2392's knee turns about z only: the tibia's z rotation is the knee angle.
            assert xyz_degrees(tibia[:3, :3])[2] == pytest.approx(float(row["tibia_rotz_deg"]), abs=1e-6)


def test_rajagopal_knee_and_patella_reproduce_their_sweep(tmp_path):
    rows = read_csv("opensim/rajagopal2016_knee_patella_sweep.csv")
    assert [float(r["knee_angle_r_deg"]) for r in rows] == list(range(0, 121, 10))
    as_imported, read_back, frames = imported(tmp_path, "Rajagopal2016.osim",
                                              ["walker_knee_r", "patellofemoral_r"], "rajagopal_knee")
    assert set(frames) == {"femur_r", "tibia_r", "patella_r"}
    for body in (as_imported, read_back):
        worst_mm = worst_deg = 0.0
        for row in rows:
            at = frames_at(body, frames, "walker_knee_r.knee_angle_r", float(row["knee_angle_r_deg"]))
            tibia_mm = [float(row[f"tibia_{c}_in_femur_m"]) * 1000 for c in "xyz"]
            patella_mm = [float(row[f"patella_{c}_in_femur_m"]) * 1000 for c in "xyz"]
            tibia_deg = [float(row[k]) for k in ("tibia_rot_bodyfixedXYZ_x_deg", "y_deg", "z_deg")]
            worst_mm = max(worst_mm, np.abs(at["tibia_r"][:3, 3] - tibia_mm).max(),
                           np.abs(at["patella_r"][:3, 3] - patella_mm).max())
            worst_deg = max(worst_deg, np.abs(np.subtract(xyz_degrees(at["tibia_r"][:3, :3]), tibia_deg)).max())
            assert np.allclose(at["femur_r"], np.eye(4))  # the root: everything is in the femur's frame
        assert worst_mm < TOLERANCE_MM and worst_deg < TOLERANCE_DEG
        # Closer still: what is left is OpenSim assembling its patella constraint to ~1e-6 rad.
        assert worst_mm < 1e-3 and worst_deg < 1e-3


def test_rajagopal_knee_is_one_driven_flexion(tmp_path):
    """What the user gets: one independent Dof (flexion, 0..120 degrees, flexion positive as in
    the model), the tibia's two coupled rotations and the patella's motion all following it."""
    body = imported(tmp_path, "Rajagopal2016.osim", ["walker_knee_r", "patellofemoral_r"], "k")[1]
    independent = [n for n in body.dof_names if not body.is_driven(n)]
    assert independent == ["walker_knee_r.knee_angle_r"]
    flexion = body.dof("walker_knee_r.knee_angle_r")
    assert (flexion.min, flexion.max) == pytest.approx((0.0, np.degrees(2.0944)))
    drivers = {c.driven: c.driver for c in body.couplings}
    assert set(drivers.values()) == {"walker_knee_r.knee_angle_r"}
    assert len(drivers) == 5  # rotation2, rotation3; the patella's two translations and its rotation
    # gait2392's flexion instead: negative, translations as a sliding curve (no driven Dofs).
    gait = imported(tmp_path, "gait2392_thelen2003muscle.osim", ["knee_r"], "g")[1]
    (dof,) = gait.dofs
    assert dof.sliding is not None and not gait.couplings
    assert (dof.min, dof.max) == pytest.approx((-120.0, 10.0), abs=1e-5)
