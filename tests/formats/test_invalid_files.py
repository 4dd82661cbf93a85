"""Every broken file in tests/data/invalid/ fails with one FileFormatError at the right place.

Each file says in a comment near its top what is wrong with it and on which line. The table
below holds, per file: how to load it, the line and column the error must name, and a piece
of the message that says what is wrong. A new broken file needs a row (a test checks that).

Columns: every case here names a column. The error points at the attribute responsible when
there is one (min="150", type="uniaxial", time_s="1"), else at the "<" of the element's start
tag; for XML that is not well formed libxml2 gives the column where it noticed, and for a
DOCTYPE it is the "<" of "<!DOCTYPE". A rigbridge error may lack a column only where no place
in the file exists (a file that cannot be read has neither line nor column), or in a file
whose bytes rigbridge cannot scan for tags (an encoding such as UTF-16, where only libxml2's
line is known; see test_utf16_file_gets_a_line_but_no_column). No file here is such a case.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path
from typing import NamedTuple

import pytest

from rigbridge.errors import FileFormatError
from rigbridge.formats import load_body, load_motion
from rigbridge.model import Body

INVALID = Path(__file__).resolve().parents[1] / "data" / "invalid"

BODY = "body"  # load_body(path)
MOTION = "motion"  # load_motion(path): the file is broken on its own
MOTION_KNEE = "motion+knee"  # load_motion(path, knee): broken only against the bundled knee


class Case(NamedTuple):
    loader: str
    line: int
    column: int
    fragment: str  # must appear in the message


# fmt: off
CASES: dict[str, Case] = {
    # XML itself, root element, version
    "body_empty.xml":
        Case(BODY, 1, 1, "not well-formed XML: Document is empty"),
    "body_not_well_formed.xml":
        Case(BODY, 7, 13, "not well-formed XML: Opening and ending tag mismatch: dof line 6"),
    "body_doctype_entities.xml":
        Case(BODY, 4, 1, "a DOCTYPE declaration is not allowed"),
    "body_wrong_root.xml":
        Case(BODY, 3, 1, "expected a <body> file, found <skeleton>"),
    "body_missing_version.xml":
        Case(BODY, 3, 1, "<body> needs a version attribute"),
    "body_newer_major_version.xml":
        Case(BODY, 3, 18, "version 2.0 body file; this rigbridge reads versions up to 1.x"),
    # schema violations, at the attribute or element responsible
    "body_unknown_attribute.xml":
        Case(BODY, 6, 74, "attribute 'colour': The attribute 'colour' is not allowed"),
    "body_unknown_element.xml":
        Case(BODY, 7, 7, "Element 'muscle': This element is not expected"),
    "body_bad_dof_kind.xml":
        Case(BODY, 6, 27, "The value 'spin' is not an element of the set"),
    "body_bad_joint_type.xml":
        Case(BODY, 5, 25, "The value 'hinge' is not an element of the set"),
    "body_axis_two_numbers.xml":
        Case(BODY, 6, 43, "attribute 'axis': [facet 'length'] The value '0 1' has a length of '2'"),
    "body_min_not_a_number.xml":
        Case(BODY, 8, 12, "attribute 'min': 'zero' is not a valid value of the atomic type 'xs:double'"),
    "body_axis_not_finite.xml":
        Case(BODY, 6, 43, "axis='INF 0 0': numbers must be finite"),
    # names
    "body_modifier_unknown_joint.xml":
        Case(BODY, 12, 40, "influencer='shoulder.flexion': there is no joint 'shoulder'"),
    "body_coupling_unknown_dof.xml":
        Case(BODY, 12, 13, "driven='wrist.rotation': joint 'wrist' has no Dof 'rotation'"),
    "body_duplicate_joint_name.xml":
        Case(BODY, 8, 12, "a second joint is named 'elbow'"),
    "body_duplicate_dof_name.xml":
        Case(BODY, 7, 12, "joint 'wrist' has a second Dof named 'flexion'"),
    # Dofs and joints that cannot exist
    "body_min_above_max.xml":
        Case(BODY, 6, 56, "Dof 'elbow.flexion': min 150 is greater than max 0"),
    "body_axis_zero_length.xml":
        Case(BODY, 6, 43, "Dof 'elbow.flexion': its axis (0.0, 0.0, 0.0) has zero length"),
    "body_size_not_positive.xml":
        Case(BODY, 5, 41, "size_mm -400 0 80: a shape's length, width and depth must each be above 0"),
    "body_mesh_scale_zero.xml":
        Case(BODY, 5, 60, "mesh_scale 1000 0 1000 has a zero factor, which flattens the mesh"),
    "body_comfort_outside_range.xml":
        Case(BODY, 7, 29, "Dof 'elbow.flexion': comfort range 10..170 must lie inside its range 0..150"),
    "body_rest_outside_range.xml":
        Case(BODY, 6, 74, "Dof 'elbow.flexion': rest -10 lies outside its range 0..150"),
    "body_uniaxial_two_rotations.xml":
        Case(BODY, 5, 25, "a uniaxial joint has 1 rotation and 0 translations, this one has 2 rotation(s)"),
    "body_biaxial_with_translation.xml":
        Case(BODY, 5, 25,
             "a biaxial joint has 2 rotations and 0 translations, this one has 1 rotation(s) and 1 translation"),
    # curves, Modifiers and Couplings
    "body_spline_knots_unsorted.xml":
        Case(BODY, 13, 9, "<spline>: knots must be strictly increasing in x: x[2] = 10 is followed by x[3] = 0"),
    "body_knot_count_mismatch.xml":
        Case(BODY, 12, 7, "<piecewise_linear>: a curve needs as many x as y values (got 3 x and 2 y)"),
    "body_unit_mismatch.xml":
        Case(BODY, 13, 25, "y_unit='m' does not fit here: this curve's output is in deg"),
    "body_driven_twice.xml":
        Case(BODY, 17, 13, "driven='wrist.abduction': that Dof is already driven by the coupling on line 14"),
    "body_modifier_cycle.xml":
        Case(BODY, 11, 3, "Modifiers and Couplings form a cycle"),
    "body_cycle_through_coupling.xml":
        Case(BODY, 21, 3, "Modifiers and Couplings form a cycle"),
    # motions
    "motion_newer_major_version.xml":
        Case(MOTION, 3, 21, "version 3.1 motion file; this rigbridge reads versions up to 1.x"),
    "motion_times_not_increasing.xml":
        Case(MOTION, 15, 13, "keyframe times must increase: t = 1 s follows t = 2 s (line 10)"),
    "motion_time_not_finite.xml":
        Case(MOTION, 7, 13, "time_s='NaN': numbers must be finite"),
    "motion_set_value_and_param.xml":
        Case(MOTION, 8, 5, "<set dof='femur_tibia.flexion'> needs exactly one of value or param, it has value and"),
    "motion_value_and_param_mixed.xml":
        Case(MOTION, 8, 36, "'femur_tibia.flexion' is given as a parameter here and as a value on line 5"),
    "motion_param_above_one.xml":
        Case(MOTION, 8, 36, "attribute 'param': [facet 'maxInclusive'] The value '1.5' is greater than"),
    "motion_dof_set_twice.xml":
        Case(MOTION, 9, 10, "'femur_tibia.flexion' is set twice in the keyframe at t = 1 s"),
    "motion_unknown_dof.xml":
        Case(MOTION_KNEE, 9, 10, "body 'knee' has no Dof 'femur_tibia.abduction'"),
    "motion_driven_dof.xml":
        Case(MOTION_KNEE, 6, 10, "'femur_tibia.rotation' is driven by a Coupling in body 'knee'"),
}
# fmt: on

# The cycles name every Dof in them; which one the message starts from is the model's choice.
CYCLE_DOFS = {
    "body_modifier_cycle.xml": {"wrist.flexion", "wrist.abduction"},
    "body_cycle_through_coupling.xml": {"elbow.flexion", "wrist.flexion", "wrist.abduction"},
}


def load(path: Path, loader: str, knee: Body) -> None:
    if loader == BODY:
        load_body(path)
    elif loader == MOTION:
        load_motion(path)
    else:
        load_motion(path, knee)


def error_of(name: str, knee: Body) -> FileFormatError:
    case = CASES[name]
    with pytest.raises(FileFormatError) as excinfo:
        load(INVALID / name, case.loader, knee)
    return excinfo.value


def test_every_broken_file_has_a_case():
    files = {p.name for p in INVALID.iterdir() if p.is_file()}
    assert files - set(CASES) == set(), "broken files without a row in CASES"
    assert set(CASES) - files == set(), "rows in CASES without a file"
    assert len(files) >= 15


@pytest.mark.parametrize("name", sorted(CASES))
def test_broken_file_is_one_error_at_its_place(name, knee):
    case = CASES[name]
    err = error_of(name, knee)  # anything but a FileFormatError escapes and fails the test
    path = str(INVALID / name)
    assert err.path == path
    assert (err.line, err.column) == (case.line, case.column), str(err)
    assert isinstance(err.column, int) and err.column > 0
    assert str(err) == f"{path}:{case.line}:{case.column}: {err.message}"
    assert "\n" not in str(err)
    assert case.fragment in err.message
    for dof in CYCLE_DOFS.get(name, ()):
        assert dof in err.message


@pytest.mark.parametrize("name", sorted(n for n, c in CASES.items() if c.loader == MOTION))
def test_motion_broken_on_its_own_is_the_same_error_with_the_body(name, knee):
    alone = error_of(name, knee)
    with pytest.raises(FileFormatError) as excinfo:
        load_motion(INVALID / name, knee)
    assert str(excinfo.value) == str(alone)


def test_motions_that_fit_no_body_are_fine_without_one():
    for name, case in CASES.items():
        if case.loader == MOTION_KNEE:
            load_motion(INVALID / name)  # the trouble is only against the knee


def test_doctype_is_refused_without_expanding_entities(knee):
    err = error_of("body_doctype_entities.xml", knee)
    assert "lol" not in str(err)  # neither expanded text nor libxml2's amplification complaint


def test_doctype_is_refused_before_its_declarations_are_read(tmp_path):
    # The internal subset is malformed; were it read, that would be the error (or the external
    # entity would be looked at). Refusing at "<!DOCTYPE" means neither happens.
    broken = tmp_path / "xxe.xml"
    broken.write_text(
        '<?xml version="1.0"?>\n'
        '<!DOCTYPE body [\n'
        '  <!ENTITY secret SYSTEM "file:///etc/passwd">\n'
        "  <!ENTITY unfinished\n"
        "]>\n"
        '<body name="a" version="1.0">&secret;</body>\n'
    )
    with pytest.raises(FileFormatError) as excinfo:
        load_body(broken)
    assert str(excinfo.value).startswith(f"{broken}:2:1: a DOCTYPE declaration is not allowed")


def test_libxml2_message_with_a_newline_stays_one_line(tmp_path):
    broken = tmp_path / "nul.xml"  # libxml2's message for a NUL character ends in a newline
    broken.write_bytes(b'<?xml version="1.0"?>\n<body name="a" version="1.0">\x00</body>\n')
    with pytest.raises(FileFormatError) as excinfo:
        load_body(broken)
    assert str(excinfo.value) == f"{broken}:2:30: not well-formed XML: Invalid character: Char 0x0 out of allowed range"


def test_utf16_file_gets_a_line_but_no_column(tmp_path):
    # The byte scan that finds columns reads ASCII-compatible encodings only.
    broken = tmp_path / "utf16.xml"
    text = (
        '<?xml version="1.0" encoding="UTF-16"?>\n'
        '<body name="a" version="1.0">\n'
        '  <joint name="j" type="hinge"/>\n'
        "</body>\n"
    )
    broken.write_bytes(text.encode("utf-16"))
    with pytest.raises(FileFormatError) as excinfo:
        load_body(broken)
    assert (excinfo.value.line, excinfo.value.column) == (3, None)
    assert str(excinfo.value).startswith(f"{broken}:3: schema violation: Element 'joint', attribute 'type'")


# ---- the command line -------------------------------------------------------------------

CLI_FILES = [
    "body_not_well_formed.xml",
    "body_min_above_max.xml",
    "body_doctype_entities.xml",
    "body_cycle_through_coupling.xml",
    "motion_times_not_increasing.xml",
    "motion_unknown_dof.xml",  # checked against the body it names, the bundled knee
]


@pytest.mark.parametrize("name", CLI_FILES)
def test_cli_validate_prints_the_error_in_one_line_and_exits_2(name, knee):
    err = error_of(name, knee)
    result = subprocess.run(
        [sys.executable, "-m", "rigbridge", "validate", str(INVALID / name)],
        capture_output=True, text=True, timeout=60,
    )
    assert result.returncode == 2, result.stderr
    assert result.stdout == ""
    lines = result.stderr.splitlines()
    assert len(lines) == 1, result.stderr
    # The CLI may put a prefix such as "rigbridge: error: " before the error itself.
    assert lines[0].endswith(str(err))
