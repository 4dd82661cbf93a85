"""Both .osim layouts (3.x, version 30000; 4.x, 40000) import to the same body."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from rigbridge.formats.osim import import_osim, read_osim
from rigbridge.model import DofKind, JointType

FIXTURES = Path(__file__).resolve().parents[2] / "data" / "osim"


def random_postures(body, n: int, seed: int = 7) -> np.ndarray:
    rng = np.random.default_rng(seed)
    postures = []
    for _ in range(n):
        posture = body.posture()
        for name in body.dof_names:
            dof = body.dof(name)
            if not body.is_driven(name):
                posture.set_value(name, rng.uniform(dof.min, dof.max))
        postures.append(posture.values)
    return np.array(postures)


@pytest.mark.parametrize("model", ["gait2392_knee", "functions"])
def test_the_two_layouts_give_the_same_body(model):
    old = import_osim(FIXTURES / f"{model}_30000.osim")
    new = import_osim(FIXTURES / f"{model}_40000.osim")
    assert read_osim(FIXTURES / f"{model}_30000.osim").version == 30000
    assert old.body.dof_names == new.body.dof_names
    assert [j.type for j in old.body.joints] == [j.type for j in new.body.joints]
    assert old.body.couplings == new.body.couplings
    assert old.body_frames == new.body_frames
    assert old.skipped == new.skipped
    postures = random_postures(new.body, 20)
    old_frames, new_frames = old.body.graphic_gims(postures), new.body.graphic_gims(postures)
    for key in new_frames:
        assert np.abs(old_frames[key] - new_frames[key]).max() < 1e-9, key


def test_every_joint_type_lands_on_the_paper_types():
    body = import_osim(FIXTURES / "functions_40000.osim").body
    types = {j.name: j.type for j in body.joints}
    assert types == {
        "ground": JointType.FIXED,
        "free_a": JointType.PLANE,  # FreeJoint: three translations, then three rotations
        "cj_ab": JointType.PLANE,  # a translation Dof (ab_slide) and rotations
        "cj_bc": JointType.POLYAXIAL,
        "pin_cd": JointType.UNIAXIAL,
        "univ_be": JointType.BIAXIAL,
        "ball_af": JointType.POLYAXIAL,
        "weld_dg": JointType.FIXED,
    }
    free = body.joint("free_a")
    assert [d.kind for d in free.dofs] == [DofKind.TRANSLATION] * 3 + [DofKind.ROTATION] * 3
    assert [d.axis for d in body.joint("univ_be").dofs] == [(1.0, 0.0, 0.0), (0.0, 1.0, 0.0)]


def test_functions_land_as_couplings_sliding_curves_and_placements():
    result = import_osim(FIXTURES / "functions_40000.osim")
    body = result.body
    # ab_flex turns rotation1 through LinearFunction 1.3 q + 0.05: its Dof is that angle.
    ab = result.coordinates["ab_flex"]
    assert (ab.scale, ab.shift) == pytest.approx((1.3 * 180 / np.pi, 0.05 * 180 / np.pi))
    assert body.dof("cj_ab.ab_flex").min == pytest.approx(np.degrees(1.3 * -1.2 + 0.05))
    # ...and its NaturalCubicSpline translation (read as OpenSim reads it, a SimmSpline) slides.
    assert body.dof("cj_ab.ab_flex").sliding is not None
    # ab_slide moves one oblique axis through a polynomial: the Dof is that displacement.
    slide = body.dof("cj_ab.ab_slide")
    assert slide.axis == pytest.approx((2 ** -0.5, 2 ** -0.5, 0.0))
    assert result.coordinates["ab_slide"].value(0.1) == pytest.approx(1000 * (2 * 0.01 + 0.1 + 0.01))
    # the constraint bc_dep = -0.6 ab_flex + 0.1 becomes a Coupling from ab_flex's Dof.
    coupling = next(c for c in body.couplings if c.driven == "cj_bc.bc_dep")
    assert coupling.driver == "cj_ab.ab_flex"
    q = 0.4
    assert coupling.curve(ab.value(q)) == pytest.approx(np.degrees(-0.6 * q + 0.1))
    # the MultiplierFunction (0.8 x a SimmSpline of bc_q) drives rotation3.
    assert any(c.driven == "cj_bc.rotation3" and c.driver == "cj_bc.bc_q" for c in body.couplings)
    # the Constant 0.2 rad rotation3 of cj_ab comes after its last Dof: it is in what hangs from it.
    assert len(body.joint("cj_ab").dofs) == 3


def test_locked_and_unclamped_coordinates_are_said(tmp_path):
    text = (FIXTURES / "gait2392_knee_40000.osim").read_text()
    locked = text.replace("<locked>false</locked>", "<locked>true</locked>", 1)
    path = tmp_path / "locked.osim"
    path.write_text(locked)
    result = import_osim(path)
    first = result.body.dof(result.coordinates["hip_flexion_r"].dof)
    assert first.min == first.max == first.rest
    assert any("hip_flexion_r is locked" in note for note in result.notes)
    assert any("knee_angle_r is not clamped" in note for note in result.notes)


@pytest.mark.parametrize("middle_rad", [0.3, 1.44618, np.pi / 2 - 1e-6, np.pi / 2 - 1e-13, np.pi / 2,
                                        -np.pi / 2 + 1e-7])
def test_placements_survive_their_euler_angles_near_90_degrees(middle_rad):
    """OpenSim frames are stored as body-fixed x-y-z angles; Rajagopal's hand frame sits 0.0003
    degrees from the lock, where asin loses the matrix."""
    from rigbridge.formats.osim.geometry import xyz_degrees
    from rigbridge.model.transforms import placement

    rotation = placement((0, 0, 0), tuple(np.degrees([0.3, middle_rad, 0.7])))[:3, :3]
    rebuilt = placement((0, 0, 0), xyz_degrees(rotation))[:3, :3]
    assert np.abs(rebuilt - rotation).max() < 1e-12
