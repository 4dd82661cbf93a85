"""A nominal calibration for any body, and the virtual rig built to match it.

Meant for bodies that have no rig yet (an imported OpenSim knee, a body being designed): every
independent Dof gets a servo of one model, mounted so that the middle of the Dof's range is the
horn's centre, geared so that the whole range fits in ``MAX_TRAVEL_DEG`` of the horn. The virtual rig puts
those servos on a bus with stops a little beyond the calibrated travel, so ``rigbridge play``
and the guard can be tried on the body at once. A real rig is calibrated by
``rigbridge calibrate``, never by this.
"""

from __future__ import annotations

import json
import math
from dataclasses import replace

from rigbridge.calibration.calibration import Calibration, check_calibration, profile_of
from rigbridge.calibration.map import ServoMap
from rigbridge.errors import CalibrationError
from rigbridge.model import Body, DofKind

DEFAULT_MODEL = "XL430-W250-T"
MAX_TRAVEL_DEG = 300.0  # of one turn: room at both ends, and away from the encoder seam
STOP_MARGIN_TICKS = 40  # the virtual rig's mechanical stops lie this far beyond the travel


def nominal_calibration(body: Body, *, model: str = DEFAULT_MODEL, bus: str = "", first_id: int = 1) -> Calibration:
    """One servo per independent Dof that can move (ids from ``first_id``), in body order.

    Rotations are driven 1:1 when their range fits in ``MAX_TRAVEL_DEG``, else geared down to fit;
    translations through a pinion that turns ``MAX_TRAVEL_DEG`` over the range. A Dof whose range
    is a single value (an OpenSim coordinate that is locked) is declared passive.
    """
    profile = profile_of(model)
    position = profile.position
    centre, deg_per_tick = position.center_tick, position.deg_per_tick
    max_travel_deg = min(MAX_TRAVEL_DEG, 0.9 * position.range_deg)  # an AX-12A turns 300 degrees in all
    servos: list[ServoMap] = []
    passive: list[str] = []
    for name in body.dof_names:
        if body.is_driven(name):
            continue
        dof = body.dof(name)
        span = dof.max - dof.min
        if span <= 0:
            passive.append(name)
            continue
        if dof.kind is DofKind.ROTATION:
            ratio = min(1.0, max_travel_deg / span)
        else:
            ratio = max_travel_deg / span  # servo degrees per millimetre
        servo_id = first_id + len(servos)
        middle = (dof.min + dof.max) / 2
        servo = ServoMap(name, servo_id, profile.name, deg_per_tick, (0.0, 1.0), 1, middle, float(centre), ratio,
                         bus=bus)
        low, high = sorted(float(t) for t in servo.to_ticks([dof.min, dof.max]))
        # Whole ticks just outside the travel, so the calibrated range covers all of it.
        covering = (float(max(position.min_tick, math.floor(low))), float(min(position.max_tick, math.ceil(high))))
        servos.append(replace(servo, range_ticks=covering))
    if not servos:
        raise CalibrationError(f"body {body.name!r} has no Dof a servo could move")
    calibration = Calibration(
        body.name, tuple(servos), tuple(passive), bus=bus,
        description=f"Nominal calibration of {body.name!r} on a virtual rig (rigbridge sim make-rig): the middle "
                    f"of each Dof's range at tick {centre}, the whole range within {max_travel_deg:g} degrees of one "
                    f"{profile.name}. "
                    "Not a measurement: calibrate a real rig with rigbridge calibrate.")
    check_calibration(calibration, body)
    return calibration


def virtual_rig_toml(calibration: Calibration, body: Body, *, baud: int = 1_000_000) -> str:
    """A rig file (docs/rig-format.md) with the calibration's servos, each joint at rest."""
    lines = ["# A virtual rig for body " + json.dumps(calibration.body_name) + ", written by rigbridge sim make-rig",
             "# to match its nominal calibration. Ticks are the servos' own.",
             'format_version = "1.0"',
             f"name = {json.dumps(calibration.body_name)}",
             "description = " + json.dumps(f"Virtual rig of {calibration.body_name}: one servo per independent Dof"),
             "", "[bus]", f"baud = {baud}"]
    for servo in calibration.servos:
        profile = profile_of(servo.model)
        low, high = servo.range_ticks
        stops = (max(profile.position.min_tick, int(low) - STOP_MARGIN_TICKS),
                 min(profile.position.max_tick, int(high) + STOP_MARGIN_TICKS))
        lines += ["", "[[servo]]", f"label = {json.dumps(servo.dof)}", f"model = {json.dumps(servo.model)}",
                  f"id = {servo.servo_id}", f"position_ticks = {round(servo.to_ticks(body.dof(servo.dof).rest))}",
                  f"stops_ticks = [{stops[0]}, {stops[1]}]"]
    return "\n".join(lines) + "\n"
