"""Body: forward kinematics against a hand-written chain, GIM composition, vectorization."""

from __future__ import annotations

import math

import numpy as np
import pytest

from rigbridge.errors import ModelError, PostureError
from rigbridge.model import Body, Dof, GraphicObject, Joint, JointType

# A planar arm, lengths in mm: shoulder at (0, 1000, 0) turning about z, upper arm 300 mm down
# -y, elbow turning about z, forearm 250 mm, a hand graphic 80 mm beyond the wrist.
UPPER_MM, FORE_MM, HAND_MM = 300.0, 250.0, 80.0


def planar_arm() -> Body:
    shoulder = Joint("shoulder", "uniaxial", (Dof("flexion", "rotation", (0, 0, 1), -90, 180),),
                     parent="root", translation_mm=(0, 1000, 0))
    elbow = Joint("elbow", "uniaxial", (Dof("flexion", "rotation", (0, 0, 1), 0, 150),),
                  parent="shoulder", translation_mm=(0, -UPPER_MM, 0))
    wrist = Joint("wrist", "fixed", parent="elbow", translation_mm=(0, -FORE_MM, 0),
                  graphics=(GraphicObject("hand", "hand", translation_mm=(0, -HAND_MM, 0)),))
    return Body("arm", (Joint("root", "fixed"), shoulder, elbow, wrist))


def hand_reference(shoulder_deg: float, elbow_deg: float) -> tuple[float, float]:
    """Tip of the hand by plane trigonometry: the reference the kinematics must meet."""
    a = math.radians(shoulder_deg)
    b = math.radians(shoulder_deg + elbow_deg)
    x = UPPER_MM * math.sin(a) + (FORE_MM + HAND_MM) * math.sin(b)
    y = 1000 - UPPER_MM * math.cos(a) - (FORE_MM + HAND_MM) * math.cos(b)
    return x, y


@pytest.mark.parametrize(("shoulder", "elbow"), [(0, 0), (90, 0), (30, 45), (-60, 150), (170, 10)])
def test_forward_kinematics_matches_hand_written_reference(shoulder, elbow):
    body = planar_arm()
    posture = body.posture().update(values={"shoulder.flexion": shoulder, "elbow.flexion": elbow})
    hand = body.graphic_gims(posture.values)["wrist.hand"]
    assert np.allclose(hand[:2, 3], hand_reference(shoulder, elbow), atol=1e-9)
    assert np.isclose(hand[2, 3], 0.0)


def test_gim_is_the_product_of_lims_from_the_root_and_graphic_adds_its_own():
    body = planar_arm()
    posture = body.posture().update(values={"shoulder.flexion": 25, "elbow.flexion": 60})
    lims, gims = posture.lims(), posture.gims()
    expected = lims["root"] @ lims["shoulder"] @ lims["elbow"] @ lims["wrist"]
    assert np.allclose(gims["wrist"], expected)
    hand_lim = body.joint("wrist").graphics[0].lim()
    assert np.allclose(body.graphic_gims(posture.values)["wrist.hand"], expected @ hand_lim)


def test_moving_a_dof_moves_the_bone_of_its_joint_and_children_only():
    body = planar_arm()
    before = body.posture().gims()
    after = body.posture().set_value("elbow.flexion", 90).gims()
    assert np.allclose(before["shoulder"], after["shoulder"])
    assert np.allclose(before["elbow"][:3, 3], after["elbow"][:3, 3])  # rotation at the elbow
    assert not np.allclose(before["wrist"], after["wrist"])


def test_vectorized_fk_equals_one_by_one():
    body = planar_arm()
    rng = np.random.default_rng(7)
    values = np.column_stack([rng.uniform(-90, 180, 500), rng.uniform(0, 150, 500)])
    batch = body.gims(values)
    assert batch.shape == (500, 4, 4, 4)
    for i in range(0, 500, 37):
        posture = body.posture().update(values=dict(zip(body.dof_names, values[i])))
        single = posture.gims()
        for j, joint in enumerate(body.joints):
            assert np.allclose(batch[i, j], single[joint.name])


def test_vectorized_resolve_equals_one_by_one(arm):
    rng = np.random.default_rng(3)
    params = rng.uniform(0, 1, (200, len(arm.dof_names)))
    mask = np.ones(len(arm.dof_names), dtype=bool)
    resolved = arm.resolve(params, mask)
    for i in range(0, 200, 23):
        posture = arm.posture()
        for name, p in zip(arm.dof_names, params[i]):
            if not arm.is_driven(name):
                posture.set_param(name, p)
        assert np.allclose(posture.values, resolved.values[i])
        assert np.allclose(posture.resolved.lower[0], resolved.lower[i])


def test_tree_structure_errors():
    root = Joint("root", "fixed")
    with pytest.raises(ModelError, match="two joints are named"):
        Body("b", (root, Joint("root", "fixed", parent="root")))
    with pytest.raises(ModelError, match="is not an earlier joint"):
        Body("b", (root, Joint("a", "fixed", parent="nowhere")))
    with pytest.raises(ModelError, match="cannot have a parent"):
        Body("b", (Joint("a", "fixed", parent="x"),))


def test_unknown_dof_names_are_posture_errors_naming_the_alternatives():
    posture = planar_arm().posture()
    with pytest.raises(PostureError, match="no Dof 'elbow.flex'.*elbow.flexion"):
        posture.set_value("elbow.flex", 3)
    with pytest.raises(PostureError, match="0..1"):
        posture.set_param("elbow.flexion", 1.5)


@pytest.mark.parametrize("value", [math.nan, math.inf, -math.inf])
def test_a_value_that_is_not_a_finite_number_is_refused(value):
    """NaN would pass every limit test unnoticed, and an infinity would be clamped to a limit
    and sent there: neither is a posture."""
    posture = planar_arm().posture()
    with pytest.raises(PostureError, match=f"value of 'elbow.flexion' must be a finite number, got {value}"):
        posture.set_value("elbow.flexion", value)
    with pytest.raises(PostureError, match="must lie in 0..1"):
        posture.set_param("elbow.flexion", value)
    assert posture.values.tolist() == planar_arm().rest_values.tolist()  # nothing was set


def test_a_body_without_dofs_has_gims_for_one_posture_and_for_many():
    """A bone to look at and nothing to move (a preview of one mesh): its postures have no
    numbers, one or many of them (before: numpy could not reshape (k, 0) rows)."""
    lifted = Joint("base", JointType.FIXED, translation_mm=(0.0, 100.0, 0.0),
                   graphics=(GraphicObject("femur", shape="femur"),))
    body = Body(name="still", joints=(lifted,))
    one = body.gims(np.zeros(0))
    many = body.gims(np.zeros((5, 0)))
    assert one.shape == (1, 4, 4) and many.shape == (5, 1, 4, 4)
    assert np.allclose(many, one) and one[0, 1, 3] == pytest.approx(100.0)
    assert body.graphic_gims(np.zeros((2, 3, 0)))["base.femur"].shape == (2, 3, 4, 4)
