"""Which joints an import takes, and the names it gives them: loops, joints that do not connect,
problems in joints not asked for, OpenSim names that clash once they are rigbridge names."""

from __future__ import annotations

import re

import pytest

from rigbridge.cli import main
from rigbridge.errors import FileFormatError
from rigbridge.formats.osim import OsimImportError, import_osim
from tests.conftest import REFERENCE
from tests.formats.osim.test_errors import FIXTURES

RAJAGOPAL = REFERENCE / "opensim" / "Rajagopal2016.osim"
KNEE = ["walker_knee_r", "patellofemoral_r"]


def pin(name: str, parent: str, child: str, coordinate: str) -> str:
    """A PinJoint from body ``parent`` ("ground" for ground) to body ``child``."""
    parent_path = "/ground" if parent == "ground" else f"/bodyset/{parent}"
    return f"""<PinJoint name="{name}">
  <socket_parent_frame>{parent}_offset</socket_parent_frame>
  <socket_child_frame>{child}_offset</socket_child_frame>
  <coordinates><Coordinate name="{coordinate}"><default_value>0</default_value><range>-1 1</range>
    <clamped>true</clamped><locked>false</locked></Coordinate></coordinates>
  <frames>
    <PhysicalOffsetFrame name="{parent}_offset"><socket_parent>{parent_path}</socket_parent>
      <translation>0 -0.3 0</translation><orientation>0 0 0</orientation></PhysicalOffsetFrame>
    <PhysicalOffsetFrame name="{child}_offset"><socket_parent>/bodyset/{child}</socket_parent>
      <translation>0 0 0</translation><orientation>0 0 0</orientation></PhysicalOffsetFrame>
  </frames>
</PinJoint>"""


def model(tmp_path, bodies: list[str], joints: list[str], name: str = "m.osim"):
    bodyset = "".join(f'<Body name="{b}"><mass>1</mass><mass_center>0 -0.1 0</mass_center></Body>' for b in bodies)
    text = (f'<?xml version="1.0" encoding="UTF-8"?>\n<OpenSimDocument Version="40000"><Model name="m">\n'
            f'<Ground name="ground"/>\n<BodySet><objects>{bodyset}</objects></BodySet>\n'
            "<JointSet><objects>\n" + "\n".join(joints) + "\n</objects></JointSet>\n</Model></OpenSimDocument>\n")
    path = tmp_path / name
    path.write_text(text)
    return path


def retag(text: str, after: str, old: str, new: str) -> str:
    """The first <old ...>...</old> element after ``after`` renamed <new ...>...</new>."""
    start = text.index(f"<{old}", text.index(after))
    end = text.index(f"</{old}>", start)
    return (text[:start] + f"<{new}" + text[start + len(old) + 1:end] + f"</{new}>"
            + text[end + len(old) + 3:])


def line_of(path, needle: str) -> int:
    return next(n for n, line in enumerate(path.read_text().splitlines(), start=1) if needle in line)


def test_joints_in_a_loop_are_an_error_not_a_hang(tmp_path):
    path = model(tmp_path, ["a", "b", "c"], [pin("j1", "a", "b", "q1"), pin("j2", "b", "a", "q2"),
                                             pin("j3", "ground", "c", "q3")])
    for joints in (None, ["j1", "j2"]):
        with pytest.raises(FileFormatError, match="joints 'j1', 'j2' hang from each other in a loop") as e:
            import_osim(path, joints)
        assert e.value.line == line_of(path, '<PinJoint name="j1">')
    assert import_osim(path, ["j3"]).body.dof_names == ("j3.q3",)


def test_a_joint_that_cannot_be_imported_stops_only_an_import_that_takes_it(tmp_path):
    """Rajagopal with its ankle an EllipsoidJoint and a Sine in the left knee: the right knee
    still imports; asking for the ankle, or for everything, is the ankle's error."""
    text = RAJAGOPAL.read_text()
    text = text.replace('<PinJoint name="ankle_r">', '<EllipsoidJoint name="ankle_r">', 1)
    text = text.replace("</PinJoint>\n\t\t\t\t<PinJoint name=\"subtalar_r\">",
                        "</EllipsoidJoint>\n\t\t\t\t<PinJoint name=\"subtalar_r\">", 1)
    text = retag(text, '<CustomJoint name="walker_knee_l">', "SimmSpline", "Sine")
    path = tmp_path / "rajagopal_variant.osim"
    path.write_text(text)
    knee = import_osim(path, KNEE)
    assert knee.body.dof_names[0] == "walker_knee_r.knee_angle_r"
    with pytest.raises(FileFormatError, match=r"joint 'ankle_r': the joint type <EllipsoidJoint> cannot be imported"):
        import_osim(path, ["ankle_r"])
    with pytest.raises(FileFormatError, match="ankle_r"):
        import_osim(path)
    with pytest.raises(FileFormatError, match=r"<Sine> cannot be represented"):
        import_osim(path, ["walker_knee_l"])


def test_a_constraint_that_cannot_be_read_stops_only_an_import_that_needs_it(tmp_path):
    text = RAJAGOPAL.read_text()
    text = retag(text, '<CoordinateCouplerConstraint name="patellofemoral_knee_angle_l_con">', "LinearFunction",
                 "StepFunction")
    path = tmp_path / "rajagopal_variant.osim"
    path.write_text(text)
    assert import_osim(path, KNEE).unselected["constraints"] == 1
    with pytest.raises(FileFormatError, match="StepFunction"):
        import_osim(path, ["walker_knee_l", "patellofemoral_l"])


def test_joints_that_do_not_connect_are_told_which_joints_would():
    with pytest.raises(OsimImportError) as e:
        import_osim(RAJAGOPAL, ["walker_knee_r", "elbow_r"])
    message = str(e.value)
    assert "they hang from 'femur_r' and 'humerus_r'" in message
    assert "add hip_r, acromial_r, back to --joints (they connect them through 'pelvis')" in message
    with_them = import_osim(RAJAGOPAL, ["walker_knee_r", "elbow_r", "hip_r", "acromial_r", "back"])
    assert with_them.body.joints[0].name == "pelvis"


def test_an_empty_joint_list_is_refused(tmp_path, capsys):
    assert main(["import-osim", str(RAJAGOPAL), "--joints", " , ", "-o", str(tmp_path / "k.xml")]) == 2
    assert "--joints names no joint; its joints are ground_pelvis, hip_r" in capsys.readouterr().err
    assert not (tmp_path / "k.xml").exists()


def test_a_3x_parent_body_that_is_not_a_body_is_an_error(tmp_path):
    path = tmp_path / "typo.osim"
    path.write_text((FIXTURES / "gait2392_knee_30000.osim").read_text().replace(
        "<parent_body>femur_r</parent_body>", "<parent_body>femur_typo</parent_body>"))
    with pytest.raises(FileFormatError, match="joint 'knee_r': its parent_body 'femur_typo' is not a body") as e:
        import_osim(path, ["knee_r"])
    assert e.value.line == line_of(path, "<parent_body>femur_typo")


def test_names_that_would_clash_in_rigbridge_are_an_error_at_the_second(tmp_path):
    path = model(tmp_path, ["a", "b"], [pin("j.x", "ground", "a", "q1"), pin("j_x", "a", "b", "q2")])
    with pytest.raises(FileFormatError, match="joint 'j_x' and 'j.x' would both be named 'j_x'") as e:
        import_osim(path)
    assert e.value.line == line_of(path, '<PinJoint name="j_x">')


def test_a_joint_named_like_the_root_and_a_coordinate_named_like_an_axis(tmp_path):
    path = model(tmp_path, ["a"], [pin("ground", "ground", "a", "q")])
    body = import_osim(path).body
    assert [j.name for j in body.joints] == ["ground_frame", "ground"]
    clash = tmp_path / "clash.osim"  # Rajagopal's knee angle called "rotation2", like a driven axis
    clash.write_text(re.sub(r"knee_angle_r\b(?!_)", "rotation2", RAJAGOPAL.read_text()))
    knee = import_osim(clash, KNEE).body
    assert {"walker_knee_r.rotation2", "walker_knee_r.rotation2_of_rotation2"} <= set(knee.dof_names)
    assert not knee.is_driven("walker_knee_r.rotation2") and knee.is_driven("walker_knee_r.rotation2_of_rotation2")


def test_a_coordinate_that_moves_nothing_is_said(tmp_path):
    path = tmp_path / "unused.osim"
    path.write_text((FIXTURES / "gait2392_knee_40000.osim").read_text().replace(
        '<Coordinate name="knee_angle_r">',
        '<Coordinate name="spare"><default_value>0</default_value><range>-1 1</range></Coordinate>\n'
        '<Coordinate name="knee_angle_r">', 1))
    result = import_osim(path)
    assert "coordinate spare of knee_r moves no axis: it has no Dof" in result.notes
    assert "spare" not in result.coordinates


def test_a_constraint_cannot_follow_a_coordinate_whose_dof_is_a_displacement(tmp_path):
    """ab_slide moves one axis through a polynomial: its Dof is that displacement, not ab_slide,
    so a constraint that follows ab_slide has nothing to read."""
    path = tmp_path / "follows_displacement.osim"
    path.write_text((FIXTURES / "functions_40000.osim").read_text().replace(
        "<independent_coordinate_names>ab_flex</independent_coordinate_names>",
        "<independent_coordinate_names>ab_slide</independent_coordinate_names>"))
    with pytest.raises(FileFormatError, match="constraint 'couple_bc_dep': 'ab_slide' is a Dof only as the "
                                              "displacement of the one axis it moves through a curve") as e:
        import_osim(path)
    assert e.value.line == line_of(path, '<CoordinateCouplerConstraint name="couple_bc_dep">')
