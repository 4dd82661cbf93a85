"""Calibration files: every broken file in tests/data/invalid_calibration/ fails with one
FileFormatError at the right place; the bundled calibrations load, and survive a round trip.

Each broken file says in a comment near its top what is wrong with it and on which line. The
table below holds, per file: the bundled body it is loaded against (None: the file is broken
on its own), the line and column the error must name, and a piece of the message that says
what is wrong. A new broken file needs a row (a test checks that).

Columns point at the attribute responsible when there is one (ratio="0", range_ticks=...),
at the "<" of the <point> that breaks a curve, of the <passive> or <servo> a body check is
about, or of the root when the problem is the file as a whole (a Dof nobody calibrated).
"""

from __future__ import annotations

import os
import re
from dataclasses import replace
from pathlib import Path
from typing import NamedTuple

import pytest

from rigbridge import data
from rigbridge.calibration import Calibration, ServoMap, check_calibration
from rigbridge.errors import CalibrationError, FileFormatError
from rigbridge.formats import load_body
from rigbridge.formats.calibration_xml import calibration_to_xml, load_calibration, save_calibration
from rigbridge.model import Body
from rigbridge.rig.connect import check_servos
from rigbridge.sim.rig import bundled_path

INVALID = Path(__file__).resolve().parents[1] / "data" / "invalid_calibration"


class Case(NamedTuple):
    body: str | None  # the bundled body it is loaded against; None: broken on its own
    line: int
    column: int
    fragment: str  # must appear in the message


# fmt: off
CASES: dict[str, Case] = {
    # XML itself, root element, version
    "not_well_formed.xml":
        Case(None, 5, 15, "not well-formed XML: Opening and ending tag mismatch: servo line 4 and calibration"),
    "doctype_entities.xml":
        Case(None, 3, 1, "a DOCTYPE declaration is not allowed"),
    "wrong_root.xml":
        Case(None, 3, 1, "expected a <calibration> file, found <servos>"),
    "missing_version.xml":
        Case(None, 3, 1, '<calibration> needs a version attribute, for example version="1.0"'),
    "version_not_major_minor.xml":
        Case(None, 3, 14, "version '1' is not of the form MAJOR.MINOR"),
    "newer_major_version.xml":
        Case(None, 3, 14, "version 2.0 calibration file; this rigbridge reads versions up to 1.x"),
    # schema violations, at the attribute or element responsible
    "unknown_attribute.xml":
        Case(None, 4, 131, "attribute 'offset_ticks': The attribute 'offset_ticks' is not allowed"),
    "no_servo.xml":
        Case(None, 4, 3, "Element 'passive': This element is not expected. Expected is one of ( description, servo )"),
    "id_out_of_range.xml":
        Case(None, 4, 36, "attribute 'id': [facet 'maxInclusive'] The value '300' is greater than"),
    "direction_two.xml":
        Case(None, 4, 64, "attribute 'direction': [facet 'enumeration'] The value '2' is not an element of the set"),
    "range_ticks_three_numbers.xml":
        Case(None, 4, 131, "attribute 'range_ticks': [facet 'length'] The value '2048 2730 3413' has a length of '3'"),
    "ratio_not_finite.xml":
        Case(None, 4, 121, "ratio='INF': numbers must be finite"),
    # one servo's map, on its own
    "unknown_model.xml":
        Case(None, 4, 43, "no firmware profile for 'XL430'; known models: "),
    "ratio_zero.xml":
        Case(None, 4, 121, "Dof 'femur_tibia.flexion' (servo 1): ratio must be a positive number of servo degrees "
                           "per Dof unit, not 0"),
    "ratio_negative.xml":
        Case(None, 4, 121, "ratio must be a positive number of servo degrees per Dof unit, not -1"),
    "ratio_and_points.xml":
        Case(None, 4, 78, "has measured points and ratio: a servo is mapped by a ratio or by a curve, not both"),
    "linear_missing_reference_ticks.xml":
        Case(None, 4, 3, "<servo dof='femur_tibia.flexion'> needs reference_ticks (or measured <point>s)"),
    "curve_one_point.xml":
        Case(None, 5, 5, "a measured curve needs at least two points"),
    "curve_same_value.xml":
        Case(None, 7, 5, "two points of the curve have the same value 60"),
    "curve_not_monotonic.xml":
        Case(None, 8, 5, "the curve is not monotonic: from value 60 to 90 its ticks go 2700 -> 2650, "
                         "against the rise before"),
    "curve_direction_disagrees.xml":
        Case(None, 4, 64, "direction -1 disagrees with the curve, whose ticks rise with the value"),
    "range_ticks_backwards.xml":
        Case(None, 4, 131, "range_ticks 3900 1200 runs backwards: a travel from 3900 up through 4095 and on from 0 "
                           "crosses the encoder seam"),
    "range_ticks_empty.xml":
        Case(None, 4, 131, "range_ticks 2048 2048 is empty"),
    "range_ticks_outside_positions.xml":
        Case(None, 4, 124, "range_ticks 512..1877 lies outside the AX-12A's positions 0..1023"),
    # against the body
    "range_not_covering.xml":
        Case("knee", 4, 131, "range_ticks 2048..3300 does not cover its range 0..120 deg, which maps to ticks "
                             "2048.0..3413.3"),
    "dof_range_across_seam.xml":
        Case("knee", 4, 98, "its range 0..120 deg maps to ticks 3000..4365, across the encoder seam (4095 -> 0)"),
    "unknown_dof.xml":
        Case("knee", 5, 10, "body 'knee' has no Dof 'femur_tibia.extension'; its Dofs are femur_tibia.flexion, "),
    "dof_twice.xml":
        Case("knee", 5, 10, "Dof 'femur_tibia.flexion' has a second servo (4)"),
    "servo_id_twice.xml":
        Case("knee", 5, 37, "servo 1 drives two Dofs ('femur_tibia.flexion' and 'femur_tibia.rotation')"),
    "passive_with_servo.xml":
        Case("knee", 5, 12, "Dof 'femur_tibia.flexion' has a servo and is declared passive"),
    "passive_twice.xml":
        Case("knee", 6, 12, "Dof 'femur_tibia.flexion' is declared passive twice"),
    "passive_driven.xml":
        Case("knee", 5, 12, "Dof 'femur_menisci.translation' is driven by a Coupling: it follows its driver and "
                            "cannot be passive"),
    "passive_unknown_dof.xml":
        Case("knee", 5, 12, "body 'knee' has no Dof 'femur_tibia.abduction'"),
    "independent_dof_missing.xml":
        Case("arm", 4, 1, "Dof 'shoulder.flexion' of body 'arm' has no servo: give it a <servo> or declare it "
                          "<passive> (moved by nothing); also missing: shoulder.abduction, radioulnar.pronation, "
                          "wrist.flexion, wrist.abduction"),
    "other_body.xml":
        Case("arm", 3, 28, "the calibration is for body 'knee', not 'arm'"),
}
# fmt: on


@pytest.fixture(scope="module")
def bodies(knee: Body, arm: Body) -> dict[str, Body]:
    return {"knee": knee, "arm": arm}


def error_of(name: str, body: Body | None) -> FileFormatError:
    with pytest.raises(FileFormatError) as excinfo:  # anything else escapes and fails the test
        load_calibration(INVALID / name, body)
    return excinfo.value


def test_every_broken_file_has_a_case():
    files = {p.name for p in INVALID.iterdir() if p.is_file()}
    assert files - set(CASES) == set(), "broken files without a row in CASES"
    assert set(CASES) - files == set(), "rows in CASES without a file"
    assert len(files) >= 18


def test_every_broken_file_says_what_is_wrong_near_its_top():
    for path in INVALID.iterdir():
        head = path.read_text(encoding="utf-8").splitlines()[:3]
        assert any("<!-- Broken" in line for line in head), f"{path.name}: no comment saying what is wrong"


def test_every_message_is_its_own():
    assert len({c.fragment for c in CASES.values()}) == len(CASES)


@pytest.mark.parametrize("name", sorted(CASES))
def test_broken_file_is_one_error_at_its_place(name, bodies):
    case = CASES[name]
    err = error_of(name, bodies[case.body] if case.body else None)
    path = str(INVALID / name)
    assert err.path == path
    assert (err.line, err.column) == (case.line, case.column), str(err)
    assert str(err) == f"{path}:{case.line}:{case.column}: {err.message}"
    assert "\n" not in str(err)
    assert case.fragment in err.message, err.message


@pytest.mark.parametrize("name", sorted(n for n, c in CASES.items() if c.body is None))
def test_file_broken_on_its_own_is_the_same_error_with_a_body(name, bodies):
    alone = error_of(name, None)
    for body in bodies.values():
        assert str(error_of(name, body)) == str(alone)


@pytest.mark.parametrize("name", sorted(n for n, c in CASES.items() if c.body is not None))
def test_file_that_fits_no_body_is_fine_without_one(name):
    calibration = load_calibration(INVALID / name)  # the trouble is only against the body
    assert isinstance(calibration, Calibration)


def test_doctype_is_refused_without_expanding_entities():
    assert "aaaa" not in str(error_of("doctype_entities.xml", None))


def test_body_problems_are_calibration_errors_with_hints(knee: Body):
    # The same checks without a file: a CalibrationError naming the Dof and the attribute at fault.
    calibration = load_calibration(INVALID / "range_not_covering.xml")
    with pytest.raises(CalibrationError) as excinfo:
        check_calibration(calibration, knee)
    err = excinfo.value
    assert (err.dof, err.servo_id, err.attribute) == ("femur_tibia.flexion", 1, "range_ticks")


# ---- the bundled calibrations -------------------------------------------------------------------


@pytest.mark.parametrize("name", data.CALIBRATIONS)
def test_bundled_calibration_loads_against_its_body(name):
    body_name = name.removesuffix("_calibration")
    assert data.calibration_for(body_name) == data.path(name)
    body = load_body(data.path(body_name))
    calibration = load_calibration(data.path(name), body)
    assert calibration.body_name == body_name
    assert calibration == load_calibration(data.path(name))  # the body adds checks, not content
    actuated = set(calibration.dofs) | set(calibration.passive)
    assert all(n in actuated for n in body.dof_names if not body.is_driven(n))


def test_bundled_knee_calibration(knee: Body):
    calibration = load_calibration(data.path("knee_calibration"), knee)
    assert calibration.bus == "sim:knee"
    assert calibration.dofs == ("femur_tibia.flexion", "femur_tibia.rotation", "femur_patella.flexion")
    assert calibration.ids == (1, 2, 3)
    assert calibration.passive == ()
    flexion = calibration.servo_of("femur_tibia.flexion")
    assert flexion.model == "XL430-W250-T" and not flexion.is_curve
    assert float(flexion.to_ticks(0.0)) == 2048.0
    assert float(flexion.to_ticks(90.0)) == pytest.approx(2048 + 1024)  # a quarter turn, direct drive
    with pytest.raises(CalibrationError):
        calibration.servo_of("femur_menisci.translation")  # driven, and without a servo


def test_bundled_arm_calibration(arm: Body):
    calibration = load_calibration(data.path("arm_calibration"), arm)
    assert calibration.passive == ("shoulder.rotation",)
    assert calibration.ids == (1, 2, 3, 4, 5, 6)
    shoulder = calibration.servo_of("shoulder.flexion")
    assert float(shoulder.to_ticks(180.0)) == pytest.approx(4038, abs=0.5)  # short of the seam


# ---- round trips --------------------------------------------------------------------------------


@pytest.mark.parametrize("name", data.CALIBRATIONS)
def test_round_trip_is_equal(name, tmp_path):
    first = load_calibration(data.path(name))
    saved = tmp_path / f"{name}.xml"
    save_calibration(first, saved)
    second = load_calibration(saved)
    assert second == first
    assert calibration_to_xml(second) == saved.read_bytes()  # and saving again changes nothing


def test_round_trip_of_a_curve_a_bus_per_servo_and_every_optional_attribute(knee: Body, tmp_path):
    curve = ServoMap(dof="femur_tibia.flexion", servo_id=7, model="XM430-W350", deg_per_tick=360 / 4096,
                     range_ticks=(1000.0, 3000.0), direction=-1, bus="/dev/ttyUSB1",
                     points=((120.0, 1000.0), (0.0, 3000.0), (60.0, 2100.5)))  # in any order
    first = Calibration(body_name="knee", servos=(curve,), bus="/dev/ttyUSB0", created="2024-05-17T10:42:00+02:00",
                        description="A knee on a four-bar linkage.\nSecond line.")
    saved = tmp_path / "knee.cal.xml"
    save_calibration(first, saved)
    again = load_calibration(saved, knee)
    assert again == first
    text = saved.read_text(encoding="utf-8")
    assert " ratio=" not in text and " reference_ticks=" not in text  # a curve is written as its points


def test_save_is_atomic_and_leaves_no_temporary_files(tmp_path):
    calibration = load_calibration(data.path("knee_calibration"))
    target = tmp_path / "knee.cal.xml"
    target.write_text("old contents")
    save_calibration(calibration, target)
    assert load_calibration(target) == calibration
    assert [p.name for p in tmp_path.iterdir()] == ["knee.cal.xml"]


def test_a_failing_save_leaves_the_old_file_whole(tmp_path, monkeypatch):
    old = load_calibration(data.path("arm_calibration"))
    target = tmp_path / "arm.cal.xml"
    save_calibration(old, target)
    before = target.read_bytes()
    new = replace(old, servos=old.servos[:1])

    def disk_full(fd):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(os, "fsync", disk_full)  # the write fails after some bytes are out
    with pytest.raises(OSError, match="No space left"):
        save_calibration(new, target)
    assert target.read_bytes() == before
    assert load_calibration(target) == old
    assert [p.name for p in tmp_path.iterdir()] == ["arm.cal.xml"]  # the temporary file is gone


def test_save_into_a_missing_folder_fails_and_writes_nothing(tmp_path):
    calibration = load_calibration(data.path("knee_calibration"))
    with pytest.raises(FileFormatError, match="no folder"):
        save_calibration(calibration, tmp_path / "no" / "such" / "knee.cal.xml")
    assert list(tmp_path.iterdir()) == []


# ---- docs/calibration-format.md quotes these messages ---------------------------------------------

DOC = Path(__file__).resolve().parents[2] / "docs" / "calibration-format.md"
DOC_ROW = re.compile(r"^\| [^|]+ \| `([a-z_]+\.xml)`[^|]* \| `(.+)` \|$")


def doc_rows() -> dict[str, str]:
    """File -> the message the page's check tables quote for it."""
    rows = {}
    for line in DOC.read_text(encoding="utf-8").splitlines():
        found = DOC_ROW.match(line)
        if found:
            assert found.group(1) not in rows, f"{found.group(1)} is quoted twice"
            rows[found.group(1)] = found.group(2)
    return rows


def test_the_page_quotes_a_message_for_every_broken_file():
    assert set(doc_rows()) == set(CASES)


@pytest.mark.parametrize("name", sorted(doc_rows()))
def test_the_message_the_page_quotes_is_the_one_printed(name, bodies):
    case = CASES[name]
    message = error_of(name, bodies[case.body] if case.body else None).message
    quoted = doc_rows()[name]
    if quoted.endswith(", ..."):  # a long list cut short
        assert message.startswith(quoted[:-3]), message
    else:
        assert message == quoted


def swapped_model_rig(tmp_path: Path) -> Path:
    """The bundled virtual knee with an XM430-W350 where servo 1's XL430-W250-T should be."""
    text = bundled_path("knee").read_text(encoding="utf-8").replace(
        'label = "femur_tibia.flexion"\nmodel = "XL430-W250-T"', 'label = "femur_tibia.flexion"\nmodel = "XM430-W350"')
    path = tmp_path / "swapped.toml"
    path.write_text(text, encoding="utf-8")
    return path


# What differs, one at a time, on the virtual knee from what the page's knee example expects.
CONNECT = {
    "another model": lambda bus: None,
    "velocity mode": lambda bus: bus.write("Operating Mode", 1, 1),
    "narrow limits": lambda bus: (bus.write("Min Position Limit", 1, 1000), bus.write("Max Position Limit", 1, 3000)),
    "reversed": lambda bus: bus.write("Drive Mode", 1, 1),
}


@pytest.mark.parametrize("difference", CONNECT)
def test_the_connect_messages_the_page_quotes_are_the_ones_printed(knee: Body, tmp_path, virtual_rig_bus, difference):
    # The knee example of the page, and a virtual rig (through the SDK) that differs in one way.
    text = DOC.read_text(encoding="utf-8")
    example = text.split("```xml\n", 1)[1].split("```", 1)[0]
    (tmp_path / "knee.cal.xml").write_text(example, encoding="utf-8")
    calibration = load_calibration(tmp_path / "knee.cal.xml", knee)
    first = replace(calibration, servos=calibration.servos[:1])
    bus = virtual_rig_bus(str(swapped_model_rig(tmp_path)) if difference == "another model" else "knee")
    CONNECT[difference](bus)
    with pytest.raises(CalibrationError) as excinfo:
        check_servos(first, bus, "knee.cal.xml")
    assert f"| `{excinfo.value}` |" in text


def test_a_servo_as_calibrated_passes_the_connect_checks(knee: Body, tmp_path, virtual_rig_bus):
    text = DOC.read_text(encoding="utf-8")
    (tmp_path / "knee.cal.xml").write_text(text.split("```xml\n", 1)[1].split("```", 1)[0], encoding="utf-8")
    calibration = load_calibration(tmp_path / "knee.cal.xml", knee)
    first = replace(calibration, servos=calibration.servos[:1])
    assert check_servos(first, virtual_rig_bus("knee"), "knee.cal.xml") == {1: (0, 4095)}
