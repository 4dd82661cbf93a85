"""Broken .osim files and impossible selections fail with one clear error, and write nothing.

The project's rule: anything inside a joint that the importer does not understand is an error
naming the element and its line, never silently dropped; what a body cannot hold elsewhere in
the file (muscles, markers, wrap objects, contact) is skipped and said so in one line.

Each broken file is a fixture of tests/data/osim with a small edit, written to tmp_path. The
line the error must name is found in the edited text: the line holding the case's ``marker``,
which occurs exactly once there. Where the offending start tag is not unique in the file (six
``<TransformAxis name="rotation2">``s), the edit puts the comment ``<!--error-->`` on its line
and that comment is the marker. Every edit writes the offending start tag first on its line,
so the column is that of the line's first "<".
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import NamedTuple

import pytest
from lxml import etree

from rigbridge import data
from rigbridge.cli import main
from rigbridge.errors import FileFormatError, RigbridgeError
from rigbridge.formats.osim import OsimImportError, import_osim
from tests.conftest import REFERENCE

FIXTURES = Path(__file__).resolve().parents[2] / "data" / "osim"
RAJAGOPAL = REFERENCE / "opensim" / "Rajagopal2016.osim"

KNEE4 = "gait2392_knee_40000.osim"
KNEE3 = "gait2392_knee_30000.osim"
FUNCTIONS4 = "functions_40000.osim"
FUNCTIONS3 = "functions_30000.osim"
MARK = "<!--error-->"


# ---- editing a fixture ------------------------------------------------------------------------

class Edit(NamedTuple):
    """Replace ``old`` by ``new`` (or, with keep, insert ``new`` right after ``old``).

    ``old`` must occur exactly once in the file, or, when ``after`` is given, it is the first
    ``old`` after the one place where ``after`` occurs. Whitespace in ``old`` and ``after``
    matches any run of whitespace (so a line break and the next line's indentation).
    """

    old: str
    new: str
    after: str = ""
    keep: bool = False


def replace(old: str, new: str, after: str = "") -> Edit:
    return Edit(old, new, after)


def insert(old: str, new: str, after: str = "") -> Edit:
    """``new`` on a line of its own, right after ``old``."""
    return Edit(old, "\n" + new, after, keep=True)


def _pattern(text: str) -> re.Pattern:
    return re.compile(r"\s+".join(re.escape(token) for token in text.split()))


def _only(pattern: re.Pattern, text: str) -> re.Match:
    found = list(pattern.finditer(text))
    assert len(found) == 1, f"{pattern.pattern!r} occurs {len(found)} times, not once"
    return found[0]


def apply(text: str, edit: Edit) -> str:
    if edit.after:
        start = _only(_pattern(edit.after), text).end()
        match = _pattern(edit.old).search(text, start)
        assert match is not None, f"no {edit.old!r} after {edit.after!r}"
    else:
        match = _only(_pattern(edit.old), text)
    new = match.group(0) + edit.new if edit.keep else edit.new
    return text[:match.start()] + new + text[match.end():]


def place_of(text: str, marker: str) -> tuple[int, int]:
    """(line, column), 1-based, of the first "<" on the one line that holds ``marker``."""
    lines = [n for n, line in enumerate(text.splitlines(), start=1) if marker in line]
    assert len(lines) == 1, f"the marker {marker!r} is on lines {lines}, not on one line"
    line = text.splitlines()[lines[0] - 1]
    return lines[0], line.index("<") + 1


# ---- the broken files -------------------------------------------------------------------------

class Case(NamedTuple):
    fixture: str
    edits: tuple[Edit, ...]
    marker: str  # on the line the error must name
    fragment: str  # must appear in the message
    exact_column: bool = True  # False: libxml2 chooses the column of a syntax error


KNEE_R = '<CustomJoint name="knee_r">'
KNEE_RANGE = "<range>-2.0943950999999998 0.17453293</range>"
IDENTITY = '<LinearFunction name="function"> <coefficients>1 0</coefficients> </LinearFunction>'

# fmt: off
CASES: dict[str, Case] = {
    # -- elements the importer does not know, inside a joint --
    "4x-customjoint-unknown-element": Case(
        KNEE4, (insert("<socket_child_frame>tibia_r_offset</socket_child_frame>", "<damping>0.1</damping>"),),
        "<damping>", "joint 'knee_r': rigbridge does not know <damping> here"),
    "3x-joint-unknown-element": Case(
        KNEE3, (insert("<parent_body>femur_r</parent_body>", "<damping>0.1</damping>"),),
        "<damping>", "joint 'knee_r': rigbridge does not know <damping> here"),
    "4x-coordinate-unknown-element": Case(
        KNEE4, (insert('<Coordinate name="knee_angle_r">', "<stiffness>3</stiffness>"),),
        "<stiffness>", "coordinate 'knee_angle_r' of joint 'knee_r': rigbridge does not know <stiffness> here"),
    "3x-coordinate-unknown-element": Case(
        KNEE3, (insert('<Coordinate name="knee_angle_r">', "<stiffness>3</stiffness>"),),
        "<stiffness>", "coordinate 'knee_angle_r' of joint 'knee_r': rigbridge does not know <stiffness> here"),
    "4x-transformaxis-unknown-element": Case(
        KNEE4, (insert("<coordinates>knee_angle_r</coordinates>", "<scale>2</scale>", after=KNEE_R),),
        "<scale>", "joint 'knee_r', TransformAxis 'rotation1': rigbridge does not know <scale> here"),
    "3x-transformaxis-unknown-element": Case(
        KNEE3, (insert("<coordinates>knee_angle_r</coordinates> <axis>0 0 1</axis>", "<scale>2</scale>"),),
        "<scale>", "joint 'knee_r', TransformAxis 'rotation1': rigbridge does not know <scale> here"),
    "4x-offsetframe-unknown-element": Case(
        KNEE4, (insert('<PhysicalOffsetFrame name="tibia_r_offset">', "<scale>2</scale>"),),
        "<scale>", "frame '/jointset/knee_r/tibia_r_offset': rigbridge does not know <scale> here"),
    "4x-spatialtransform-unknown-element": Case(
        KNEE4, (insert("<SpatialTransform>", '<ScaleAxis name="scale1" />', after=KNEE_R),),
        "<ScaleAxis", "joint 'knee_r': rigbridge does not know <ScaleAxis> here"),
    "4x-joint-frames-unknown-frame-type": Case(
        KNEE4, (insert("<frames>", '<OffsetFrame name="extra_offset">\n<translation>0 0.1 0</translation>\n'
                                   "</OffsetFrame>", after=KNEE_R),),
        '<OffsetFrame name="extra_offset">', "<OffsetFrame>"),
    "4x-transformaxis-two-functions": Case(
        KNEE4, (insert(IDENTITY, f'<Constant name="function">{MARK}\n<value>0.1</value>\n</Constant>', after=KNEE_R),),
        MARK, "TransformAxis 'rotation1'"),
    # -- functions and axes that have no exact rigbridge form --
    "4x-function-sine": Case(
        KNEE4, (replace(IDENTITY, '<Sine name="function">\n<amplitude>1</amplitude>\n<omega>1</omega>\n'
                                  "<phase>0</phase>\n</Sine>", after=KNEE_R),),
        '<Sine name="function">', "the OpenSim function <Sine> cannot be represented in a rigbridge body"),
    "4x-function-piecewise-constant": Case(
        FUNCTIONS4, (replace('<PiecewiseLinearFunction name="function">',
                             '<PiecewiseConstantFunction name="function">'),
                     replace("</PiecewiseLinearFunction>", "</PiecewiseConstantFunction>")),
        "<PiecewiseConstantFunction", "the OpenSim function <PiecewiseConstantFunction> cannot be represented"),
    "3x-function-piecewise-constant": Case(
        FUNCTIONS3, (replace("<PiecewiseLinearFunction>", "<PiecewiseConstantFunction>"),
                     replace("</PiecewiseLinearFunction>", "</PiecewiseConstantFunction>")),
        "<PiecewiseConstantFunction>", "the OpenSim function <PiecewiseConstantFunction> cannot be represented"),
    "axis-with-two-coordinates": Case(
        KNEE4, (replace('<TransformAxis name="rotation2"> <coordinates>hip_adduction_r</coordinates>',
                        f'<TransformAxis name="rotation2">{MARK}\n'
                        "<coordinates>hip_adduction_r hip_rotation_r</coordinates>"),),
        MARK, "joint 'hip_r', axis 'rotation2': a function of 2 coordinates has no rigbridge form"),
    "axis-without-coordinate-not-constant": Case(
        KNEE4, (replace('<TransformAxis name="rotation2"> <coordinates></coordinates> <axis>0 1 0</axis> '
                        '<Constant name="function"> <value>0</value> </Constant>',
                        f'<TransformAxis name="rotation2">{MARK}\n<coordinates></coordinates>\n<axis>0 1 0</axis>\n'
                        '<LinearFunction name="function">\n<coefficients>1 0</coefficients>\n</LinearFunction>'),),
        MARK, "joint 'knee_r', axis 'rotation2': a function of no coordinate must be a Constant"),
    "4x-ellipsoid-joint": Case(
        FUNCTIONS4, (replace('<BallJoint name="ball_af">',
                             '<EllipsoidJoint name="ball_af">\n<radii_x_y_z>0.05 0.04 0.03</radii_x_y_z>'),
                     replace("</BallJoint>", "</EllipsoidJoint>")),
        '<EllipsoidJoint name="ball_af">', "joint 'ball_af': the joint type <EllipsoidJoint> cannot be imported"),
    "3x-ellipsoid-joint": Case(
        FUNCTIONS3, (replace('<BallJoint name="ball_af">',
                             '<EllipsoidJoint name="ball_af">\n<radii_x_y_z>0.05 0.04 0.03</radii_x_y_z>'),
                     replace("</BallJoint>", "</EllipsoidJoint>")),
        '<EllipsoidJoint name="ball_af">', "joint 'ball_af': the joint type <EllipsoidJoint> cannot be imported"),
    # ab_slide moves translation1 (a PolynomialFunction) and now translation3 (a SimmSpline) too:
    # no axis follows it linearly, no constraint sets it. The error names the first of the two.
    "coordinate-on-two-nonlinear-axes": Case(
        FUNCTIONS4, (replace('<TransformAxis name="translation1"> <coordinates>ab_slide</coordinates>',
                             f'<TransformAxis name="translation1">{MARK}\n<coordinates>ab_slide</coordinates>'),
                     replace('<coordinates></coordinates> <axis>0 0 1</axis> <Constant name="function"> '
                             "<value>0.03</value> </Constant>",
                             '<coordinates>ab_slide</coordinates>\n<axis>0 0 1</axis>\n<SimmSpline name="function">\n'
                             "<x>-0.05 0 0.05 0.1</x>\n<y>0.03 0.031 0.033 0.035</y>\n</SimmSpline>")),
        MARK, "coordinate 'ab_slide' moves no axis linearly and no constraint sets it, so no Dof can carry it"),
    # The same with the rotation first in the file: knee_angle_r turns rotation1 through a
    # SimmSpline now, and still moves translation1 and translation2 through theirs.
    "coordinate-on-nonlinear-rotation-and-translations": Case(
        # reported at the first axis of the coordinate in the file: the TransformAxis rotation1
        KNEE4, (replace(IDENTITY, '<SimmSpline name="function">\n<x>-2.1 -1 0 0.2</x>\n<y>-2.1 -1 0 0.2</y>\n'
                                  "</SimmSpline>", after=KNEE_R),
                replace('<TransformAxis name="rotation1">', f'<TransformAxis name="rotation1">{MARK}', after=KNEE_R)),
        MARK, "coordinate 'knee_angle_r' moves no axis linearly and no constraint sets it, so no Dof can carry it"),
    # -- things OpenSim can do that a rig Dof cannot --
    "4x-prescribed-coordinate": Case(
        KNEE4, (insert('<Coordinate name="knee_angle_r">', "<prescribed>true</prescribed>"),),
        "<prescribed>true</prescribed>", "coordinate 'knee_angle_r' of joint 'knee_r' is prescribed"),
    "3x-reversed-joint": Case(
        KNEE3, (replace("<reverse>false</reverse>", "<reverse>true</reverse>", after=KNEE_R),),
        "<reverse>true</reverse>", "joint 'knee_r': a reversed joint (<reverse>true) cannot be imported"),
    # -- names that lead nowhere --
    "axis-names-unknown-coordinate": Case(
        KNEE4, (replace("<coordinates>knee_angle_r</coordinates>", "<coordinates>knee_angle</coordinates>",
                        after=KNEE_R),),
        "<coordinates>knee_angle</coordinates>",
        "TransformAxis 'rotation1': 'knee_angle' is not a coordinate of this joint (it has: knee_angle_r)"),
    "socket-names-missing-frame": Case(
        KNEE4, (replace("<socket_child_frame>tibia_r_offset</socket_child_frame>",
                        "<socket_child_frame>tibia_offset</socket_child_frame>"),),
        "<socket_child_frame>tibia_offset", "no body or frame at '/jointset/knee_r/tibia_offset'"),
    "frame-socket-parent-names-missing-body": Case(
        KNEE4, (replace("<socket_parent>/bodyset/tibia_r</socket_parent>",
                        "<socket_parent>/bodyset/tibia</socket_parent>"),),
        "<socket_parent>/bodyset/tibia<", "no body or frame at '/bodyset/tibia'"),
    # -- numbers --
    "range-min-above-max": Case(
        KNEE4, (replace(KNEE_RANGE, "<range>0.17453293 -2.0943950999999998</range>"),),
        "<range>0.17453293 -2.0943950999999998</range>",
        "coordinate 'knee_angle_r' of joint 'knee_r': its range 0.174533 -2.0944 is not lowest first"),
    "range-not-a-number": Case(
        KNEE4, (replace(KNEE_RANGE, "<range>-2.0943950999999998 zero</range>"),),
        "<range>-2.0943950999999998 zero</range>", "'-2.0943950999999998 zero' is not a list of numbers"),
    "range-three-numbers": Case(
        KNEE4, (replace(KNEE_RANGE, "<range>-2.0943950999999998 0 0.17453293</range>"),),
        "<range>-2.0943950999999998 0 0.17453293</range>", "<range> must be two numbers, lowest first, not 3"),
    "range-one-number": Case(
        KNEE4, (replace(KNEE_RANGE, "<range>0.17453293</range>"),),
        "<range>0.17453293</range>", "<range> must be two numbers, lowest first, not 1"),
    "linear-function-three-coefficients": Case(
        KNEE4, (replace('<LinearFunction name="function"> <coefficients>1 0</coefficients>',
                        f'<LinearFunction name="function">{MARK}\n<coefficients>1 0 0</coefficients>', after=KNEE_R),),
        MARK, "<LinearFunction> of joint 'knee_r', TransformAxis 'rotation1' needs 2 coefficients (slope, intercept), "
              "has 3"),
    "simmspline-unsorted-x": Case(
        KNEE4, (replace('<SimmSpline name="function"> <x>-2.0944 -1.22173 -0.523599',
                        f'<SimmSpline name="function">{MARK}\n<x>-2.0944 -0.523599 -1.22173'),),
        MARK, "knots must be strictly increasing in x: x[1] = -0.523599 is followed by x[2] = -1.22173"),
    # -- the XML itself --
    "malformed-xml": Case(
        KNEE4, (replace("<locked>false</locked>", "<locked>false</lock>", after='<Coordinate name="knee_angle_r">'),),
        "<locked>false</lock>", "not well-formed XML: Opening and ending tag mismatch: locked", exact_column=False),
    "doctype": Case(
        KNEE4, (insert('<?xml version="1.0" encoding="UTF-8" ?>', '<!DOCTYPE OpenSimDocument [<!ENTITY n "knee">]>'),),
        "<!DOCTYPE", "a DOCTYPE declaration is not allowed"),
}
# fmt: on


def broken_file(tmp_path: Path, case: Case) -> tuple[Path, int, int]:
    """The case's file in tmp_path, and the line and column its error must name."""
    text = (FIXTURES / case.fixture).read_text(encoding="utf-8")
    for edit in case.edits:
        text = apply(text, edit)
    path = tmp_path / f"broken_{case.fixture}"
    path.write_text(text, encoding="utf-8")
    line, column = place_of(text, case.marker)
    return path, line, column


def run_cli(tmp_path: Path, model: Path, *options: str) -> tuple[int, Path]:
    """``rigbridge import-osim MODEL [options] -o out/body.xml`` in-process; (exit code, output)."""
    out_dir = tmp_path / "out"
    out_dir.mkdir()
    output = out_dir / "body.xml"
    return main(["import-osim", str(model), *options, "-o", str(output)]), output


def assert_failed_cleanly(code: int, output: Path, err: str, *fragments: str) -> None:
    assert code == 2
    assert "Traceback" not in err
    lines = err.splitlines()
    assert len(lines) == 1 and lines[0].startswith("rigbridge: error: "), err
    for fragment in fragments:
        assert fragment in lines[0]
    assert not output.exists()
    assert list(output.parent.iterdir()) == []  # nothing at all was written


@pytest.mark.parametrize("fixture", [KNEE4, KNEE3, FUNCTIONS4, FUNCTIONS3])
def test_the_unedited_fixtures_import(fixture):
    """So every error below comes from its edit."""
    assert import_osim(FIXTURES / fixture).body.dof_names


@pytest.mark.parametrize("case_id", list(CASES))
def test_the_error_names_the_file_and_line(tmp_path, case_id):
    case = CASES[case_id]
    path, line, column = broken_file(tmp_path, case)
    with pytest.raises(FileFormatError) as raised:
        import_osim(path)
    error = raised.value
    assert error.path == str(path)
    assert error.line == line, f"{error} (expected line {line})"
    if case.exact_column:
        assert error.column == column, f"{error} (expected column {column})"
    assert case.fragment in error.message
    assert str(error).startswith(f"{path}:{line}:")


@pytest.mark.parametrize("case_id", list(CASES))
def test_the_cli_fails_and_writes_nothing(tmp_path, capsys, case_id):
    case = CASES[case_id]
    path, line, _ = broken_file(tmp_path, case)
    code, output = run_cli(tmp_path, path)
    captured = capsys.readouterr()
    assert_failed_cleanly(code, output, captured.err, f"{path}:{line}:", case.fragment)
    assert captured.out == ""


# ---- files that are not OpenSim models at all ----------------------------------------------------

NOT_OPENSIM = {
    "rigbridge-body-file": (data.path("knee").read_text(encoding="utf-8"), "<body",
                            "expected an OpenSim model (<OpenSimDocument>), found <body>"),
    "foo-element": ("<foo/>\n", "<foo/>", "expected an OpenSim model (<OpenSimDocument>), found <foo>"),
    "document-without-model": ('<?xml version="1.0"?>\n<OpenSimDocument Version="40000">\n</OpenSimDocument>\n',
                               "<OpenSimDocument", "the file holds no <Model>"),
}


@pytest.mark.parametrize("case_id", list(NOT_OPENSIM))
def test_a_file_that_is_not_an_opensim_model(tmp_path, capsys, case_id):
    text, marker, fragment = NOT_OPENSIM[case_id]
    path = tmp_path / "model.osim"
    path.write_text(text, encoding="utf-8")
    line = next(n for n, row in enumerate(text.splitlines(), start=1) if row.startswith(marker))
    with pytest.raises(FileFormatError) as raised:
        import_osim(path)
    assert (raised.value.path, raised.value.line, raised.value.column) == (str(path), line, 1)
    assert fragment in raised.value.message
    code, output = run_cli(tmp_path, path)
    assert_failed_cleanly(code, output, capsys.readouterr().err, f"{path}:{line}:1: ", fragment)


def test_a_file_that_does_not_exist(tmp_path, capsys):
    path = tmp_path / "missing.osim"
    with pytest.raises(FileFormatError) as raised:
        import_osim(path)
    assert (raised.value.path, raised.value.line, raised.value.column) == (str(path), None, None)
    assert "cannot read the file" in raised.value.message
    code, output = run_cli(tmp_path, path)
    assert_failed_cleanly(code, output, capsys.readouterr().err, f"{path}: cannot read the file")


# ---- selections the model cannot satisfy ---------------------------------------------------------

def rajagopal() -> etree._Element:
    if not RAJAGOPAL.exists():
        pytest.fail(f"reference data missing: {RAJAGOPAL} (the checkout needs ../shared beside it)")
    return etree.parse(str(RAJAGOPAL), etree.XMLParser(resolve_entities=False)).getroot().find("Model")


def test_an_unknown_joint_is_named_and_the_joints_listed(tmp_path, capsys):
    names = [j.get("name") for j in rajagopal().find("JointSet/objects") if isinstance(j.tag, str)]
    assert "walker_knee_r" in names and "knee_r" not in names
    listing = "its joints are " + ", ".join(names)
    with pytest.raises(OsimImportError) as raised:
        import_osim(RAJAGOPAL, ["walker_knee_r", "knee_r"])
    assert "no joint 'knee_r'" in str(raised.value)
    assert listing in str(raised.value)
    code, output = run_cli(tmp_path, RAJAGOPAL, "--joints", "walker_knee_r,knee_r")
    assert_failed_cleanly(code, output, capsys.readouterr().err, "no joint 'knee_r'", listing)


def test_joints_that_do_not_connect(tmp_path, capsys):
    with pytest.raises(OsimImportError) as raised:
        import_osim(RAJAGOPAL, ["walker_knee_r", "elbow_r"])
    message = str(raised.value)
    assert "the joints do not form one tree: they hang from 'femur_r' and 'humerus_r'" in message
    code, output = run_cli(tmp_path, RAJAGOPAL, "--joints", "walker_knee_r,elbow_r")
    assert_failed_cleanly(code, output, capsys.readouterr().err, "they hang from 'femur_r' and 'humerus_r'")


def test_a_constraint_that_follows_a_joint_not_imported(tmp_path, capsys):
    """patellofemoral_r's constraint makes its angle follow knee_angle_r, a coordinate of
    walker_knee_r: the error names that joint, at the constraint's line."""
    rows = RAJAGOPAL.read_text(encoding="utf-8").splitlines()
    line = next(n for n, row in enumerate(rows, start=1)
                if '<CoordinateCouplerConstraint name="patellofemoral_knee_angle_r_con">' in row)
    with pytest.raises(RigbridgeError) as raised:
        import_osim(RAJAGOPAL, ["patellofemoral_r"])
    message = str(raised.value)
    assert message.startswith(f"{RAJAGOPAL}:{line}:")
    assert "'knee_angle_r', which is not imported: import joint 'walker_knee_r' too" in message
    code, output = run_cli(tmp_path, RAJAGOPAL, "--joints", "patellofemoral_r")
    assert_failed_cleanly(code, output, capsys.readouterr().err, f"{RAJAGOPAL}:{line}:", "'walker_knee_r'")


# ---- what is skipped: one line ---------------------------------------------------------------------

def _count(objects: etree._Element | None) -> int:
    return 0 if objects is None else sum(isinstance(e.tag, str) for e in objects)


SKIPPED = {
    "rajagopal2016-knee": (RAJAGOPAL, "walker_knee_r,patellofemoral_r"),
    "gait2392-fixture-4x": (FIXTURES / KNEE4, None),
    "gait2392-fixture-3x": (FIXTURES / KNEE3, None),
}


@pytest.mark.parametrize("case_id", list(SKIPPED))
def test_what_is_skipped_is_said_in_one_line(tmp_path, capsys, case_id):
    model, joints = SKIPPED[case_id]
    if not model.exists():
        pytest.fail(f"reference data missing: {model} (the checkout needs ../shared beside it)")
    root = etree.parse(str(model), etree.XMLParser(resolve_entities=False)).getroot().find("Model")
    counts = {
        "forces (muscles, actuators)": _count(root.find("ForceSet/objects")),
        "markers": _count(root.find("MarkerSet/objects")),
        "wrap objects": sum(_count(objects) for objects in root.iterfind(".//WrapObjectSet/objects")),
    }
    assert counts["forces (muscles, actuators)"] and counts["markers"]
    if case_id.startswith("rajagopal"):
        assert counts["wrap objects"]
    result = import_osim(model, joints.split(",") if joints else None)
    line = result.skipped_line()
    assert line.startswith("skipped (a rigbridge body has no place for them): ") and "\n" not in line
    singular = {"forces (muscles, actuators)": "force (muscles, actuators)", "markers": "marker",
                "wrap objects": "wrap object"}
    for label, n in counts.items():
        if n:
            assert (f"{n} {label}" if n != 1 else f"1 {singular[label]}") in line
        else:
            assert singular[label].split(" (")[0] not in line
    code, output = run_cli(tmp_path, model, *(("--joints", joints) if joints else ()))
    assert code == 0
    err = capsys.readouterr().err.splitlines()
    assert [row for row in err if "skipped" in row] == [f"rigbridge: {line}"]
    assert output.exists()


@pytest.mark.parametrize(("fixture", "old", "new"), [
    (FUNCTIONS4, "<isEnforced>true</isEnforced>", "<isEnforced>false</isEnforced>"),
    (FUNCTIONS3, "<isDisabled>false</isDisabled>", "<isDisabled>true</isDisabled>"),
], ids=["4x-not-enforced", "3x-disabled"])
def test_a_disabled_constraint_is_said_and_not_imported(tmp_path, fixture, old, new):
    """OpenSim ignores a constraint that is not enforced, so the import does too, and says so:
    its dependent coordinate is then a Dof of its own."""
    path = tmp_path / fixture
    path.write_text(apply((FIXTURES / fixture).read_text(), replace(old, new)))
    result = import_osim(path)
    assert "constraint couple_bc_dep is disabled in the model: not imported (OpenSim ignores it too)" in result.notes
    assert not result.body.is_driven("cj_bc.bc_dep")
    assert all(c.driven != "cj_bc.bc_dep" for c in result.body.couplings)
