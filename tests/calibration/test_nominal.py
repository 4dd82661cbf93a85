"""The nominal calibration and virtual rig that ``rigbridge sim make-rig`` writes for any body."""

from __future__ import annotations

from pathlib import Path

import pytest

from rigbridge import data
from rigbridge.calibration import check_calibration
from rigbridge.calibration.nominal import MAX_TRAVEL_DEG, nominal_calibration, virtual_rig_toml
from rigbridge.errors import CalibrationError
from rigbridge.formats import load_body
from rigbridge.formats.osim import import_osim
from rigbridge.model import Body, DofKind, Joint, JointType
from rigbridge.sim import load_rig

FUNCTIONS = Path(__file__).resolve().parents[1] / "data" / "osim" / "functions_40000.osim"


def bodies() -> list[Body]:
    return [load_body(data.path(name)) for name in data.BODIES] + [import_osim(FUNCTIONS).body]


@pytest.mark.parametrize("body", bodies(), ids=lambda b: b.name)
def test_every_independent_dof_gets_a_servo_whose_travel_covers_its_range(body):
    calibration = nominal_calibration(body, bus="sim:x.rig.toml")
    check_calibration(calibration, body)  # the rig's own checks accept it
    independent = [n for n in body.dof_names if not body.is_driven(n)]
    assert sorted([*calibration.dofs, *calibration.passive]) == sorted(independent)
    assert calibration.ids == tuple(range(1, len(calibration.servos) + 1))
    for servo in calibration.servos:
        dof = body.dof(servo.dof)
        assert servo.to_ticks((dof.min + dof.max) / 2) == 2048  # the range centred on the horn
        low, high = sorted(servo.to_ticks([dof.min, dof.max]))
        assert servo.range_ticks[0] <= low and high <= servo.range_ticks[1]
        assert (high - low) * servo.deg_per_tick <= MAX_TRAVEL_DEG + 1e-9
        if dof.kind is DofKind.ROTATION and dof.max - dof.min <= MAX_TRAVEL_DEG:
            assert servo.ratio == 1.0  # direct drive where the range allows it


def test_the_virtual_rig_matches_the_calibration(tmp_path):
    body = import_osim(FUNCTIONS).body
    calibration = nominal_calibration(body)
    path = tmp_path / "functions.rig.toml"
    path.write_text(virtual_rig_toml(calibration, body, baud=57600))
    rig = load_rig(path)
    assert [s.id for s in rig.servos] == list(calibration.ids)
    for spec, servo in zip(rig.servos, calibration.servos):
        assert spec.label == servo.dof and spec.baud == 57600
        assert spec.position_ticks == round(servo.to_ticks(body.dof(servo.dof).rest))  # every joint at rest
        low, high = spec.stops_ticks
        assert low < servo.range_ticks[0] and servo.range_ticks[1] < high  # stops beyond the travel


def test_a_locked_dof_is_passive_and_a_body_without_dofs_is_refused(tmp_path):
    locked = tmp_path / "locked.osim"  # OpenSim's locked coordinate: a Dof whose range is one value
    locked.write_text(FUNCTIONS.read_text().replace("<locked>false</locked>", "<locked>true</locked>", 1))
    calibration = nominal_calibration(import_osim(locked).body)
    assert calibration.passive == ("free_a.a_rx",) and "free_a.a_rx" not in calibration.dofs
    rigid = Body("rigid", (Joint("base", JointType.FIXED),))
    with pytest.raises(CalibrationError, match="no Dof a servo could move"):
        nominal_calibration(rigid)
