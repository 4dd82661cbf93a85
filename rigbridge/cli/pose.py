"""``rigbridge pose BODY DOF=VALUE ...``: set a posture, print what follows from it; with
``--bus``, move a rig there through the guard and print the posture it measures."""

from __future__ import annotations

import argparse
import json
import math
import sys

import numpy as np

from rigbridge import data
from rigbridge.cli.bodyopt import add_body
from rigbridge.cli.rigopt import add_rig_options, is_remote, open_rig
from rigbridge.errors import PostureError, RigFault
from rigbridge.formats import load_body
from rigbridge.model import Body, Posture
from rigbridge.model.causes import Cause, LimitCauses, limit_causes

EPILOG = """\
examples:
  rigbridge pose knee femur_tibia.flexion=90
  rigbridge pose arm wrist.flexion=p0.5 wrist.abduction=-30
  rigbridge pose knee femur_tibia.flexion=p0.25 --json
  rigbridge pose knee femur_tibia.flexion=90 --bus sim:knee      # moves the VIRTUAL knee rig
  rigbridge pose arm wrist.abduction=-30 --bus /dev/ttyUSB0 --calibration arm.cal.xml
  rigbridge pose knee femur_tibia.flexion=150 --bus zenoh:lab/knee  # a served rig: its host's guard clamps

A value outside its effective range is printed as asked and flagged with the limit it is
outside and what sets that limit (its static range, or the Modifier of another Dof); the exit
status is then 1. The note also names every limit a Modifier sets. Driven Dofs (Couplings)
follow their drivers and cannot be set.
"""


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "pose",
        help="set a posture and print every Dof and joint",
        description="Set a posture of a body and print, for every Dof, its value, parameter, "
        "effective min and max (after Modifiers) and whether it is in its comfort range; for "
        "every joint, its parent, LIM and GIM (millimetres).",
        epilog=EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    add_body(p)
    p.add_argument(
        "assignments", nargs="*", metavar="JOINT.DOF=VALUE|JOINT.DOF=pPARAM",
        help="a value in degrees or millimetres, or p and a normalized parameter in 0..1",
    )
    p.add_argument("--json", action="store_true", help="print one JSON object instead of tables")
    add_rig_options(p, bus_default="none: the model only, no servo moves")
    p.set_defaults(run=run)


def parse_assignment(text: str) -> tuple[str, str, float]:
    """"knee.flexion=30" -> ("knee.flexion", "value", 30.0); "=p0.5" -> ("param", 0.5)."""
    name, sep, number = text.partition("=")
    kind = "value"
    if number[:1] in ("p", "P"):
        kind, number = "param", number[1:]
    try:
        if not sep or not name:
            raise ValueError
        amount = float(number)
    except ValueError:
        raise PostureError(
            f"cannot read {text!r}: write JOINT.DOF=VALUE (degrees or millimetres) or JOINT.DOF=pPARAM"
        ) from None
    return name, kind, amount


def apply(posture: Posture, assignments: list[str]) -> Posture:
    for text in assignments:
        name, kind, amount = parse_assignment(text)
        (posture.set_param if kind == "param" else posture.set_value)(name, amount)
    return posture


def _number(x: float | None) -> float | None:
    return None if x is None or math.isnan(x) else round(float(x), 9)


def _cause_json(cause: Cause) -> dict:
    """``{"by": "static"}``, or the Modifier: its influencer, the influencer's value (its unit) and
    parameter, and which of the two the Modifier's curve reads (``input``)."""
    if not cause.is_modifier:
        return {"by": "static"}
    return {"by": "modifier", "influencer": cause.influencer, "input": cause.input,
            "influencer_value": _number(cause.influencer_value), "influencer_unit": cause.influencer_unit,
            "influencer_param": _number(cause.influencer_param)}


def as_json(body: Body, posture: Posture) -> dict:
    dofs = {}
    causes = limit_causes(body, posture)
    for name in body.dof_names:
        r = posture.report(name)
        dofs[name] = {
            "value": _number(r.value), "param": _number(r.param), "min": _number(r.min),
            "max": _number(r.max), "comfort": r.comfort, "unit": body.dof(name).unit,
            "driven": body.is_driven(name), "within_limits": r.within_limits, "feasible": r.feasible,
            "limited_by": {"min": _cause_json(causes[name].min), "max": _cause_json(causes[name].max)},
        }
    lims, gims = posture.lims(), posture.gims()
    joints = {
        j.name: {"parent": j.parent, "lim": np.round(lims[j.name], 9).tolist(),
                 "gim": np.round(gims[j.name], 9).tolist()}
        for j in body.joints
    }
    return {"body": body.name, "dofs": dofs, "joints": joints,
            "violations": posture.violations(), "infeasible": posture.infeasible()}


def _matrix_rows(m: np.ndarray) -> list[str]:
    return ["[" + " ".join(f"{v:9.3f}" for v in row) + "]" for row in m]


def _end(cause: Cause, end: str) -> str:
    """ "min set by wrist.flexion" or "static min": the table's short form."""
    return f"{end} set by {cause.influencer}" if cause.is_modifier else f"static {end}"


def _note(causes: LimitCauses, feasible: bool, below: bool, above: bool) -> list[str]:
    """The table's note on the limits: which one a value is outside and what sets it; otherwise
    the ends a Modifier sets (the influencer's value is in its own row)."""
    if not feasible:
        return [f"INFEASIBLE: {_end(causes.min, 'min')} > {_end(causes.max, 'max')}"]
    if below or above:
        cause, end = (causes.min, "min") if below else (causes.max, "max")
        return [f"OUTSIDE EFFECTIVE RANGE: {_end(cause, end)}"]
    return [_end(c, end) for c, end in ((causes.min, "min"), (causes.max, "max")) if c.is_modifier]


def _by(cause: Cause) -> str:
    """ ", set by the Modifier of wrist.flexion (p 0.500 = 5.0 deg)" or " (static)"."""
    return f", {cause.phrase()}" if cause.is_modifier else " (static)"


def posture_problems(body: Body, posture: Posture) -> list[str]:
    """One line per Dof outside its effective range or with none, naming the limit and what sets
    it: what ``pose`` prints to stderr, each after "rigbridge: ". Empty when the posture is sound."""
    causes = limit_causes(body, posture)
    problems = []
    for name in posture.violations():
        r, unit = posture.report(name), body.dof(name).unit
        side, end, limit, cause = (
            ("below", "min", r.min, causes[name].min) if r.value < r.min else ("above", "max", r.max, causes[name].max)
        )
        problems.append(f"{name} is outside its effective range: {r.value:g} {unit} is {side} its {end} "
                        f"{limit:g} {unit}{_by(cause)}")
    for name in posture.infeasible():
        r, unit = posture.report(name), body.dof(name).unit
        problems.append(f"{name} has no feasible range: its min {r.min:g} {unit}{_by(causes[name].min)}; "
                        f"its max {r.max:g} {unit}{_by(causes[name].max)}")
    return problems


def print_tables(body: Body, posture: Posture) -> None:
    name_width = max(len(n) for n in body.dof_names) if body.dof_names else 3
    print(f"{'Dof':<{name_width}}  {'value':>9} {'unit':<4} {'param':>6}  {'min':>8} {'max':>8}  comfort  note")
    causes = limit_causes(body, posture)
    for name in body.dof_names:
        r = posture.report(name)
        note = ["driven"] if body.is_driven(name) else []
        note += _note(causes[name], r.feasible, r.value < r.min, r.value > r.max)
        print(
            f"{name:<{name_width}}  {r.value:9.3f} {body.dof(name).unit:<4} {r.param:6.3f}  "
            f"{r.min:8.3f} {r.max:8.3f}  {'yes' if r.comfort else 'no':<7}  {', '.join(note)}"
        )
    lims, gims = posture.lims(), posture.gims()
    for joint in body.joints:
        print(f"\njoint {joint.name} ({joint.type.value}), parent {joint.parent or '-'}")
        for label, lim_row, gim_row in zip(
            ("LIM", "", "", ""), _matrix_rows(lims[joint.name]), _matrix_rows(gims[joint.name]), strict=False
        ):
            print(f"  {label:<4}{lim_row}   {'GIM' if label else '   '} {gim_row}")


def run(args: argparse.Namespace) -> int:
    body = load_body(data.resolve(args.body, "body"))
    posture = apply(body.posture(), args.assignments)
    if args.bus is not None:
        return move_rig(args, body, posture)
    if args.json:
        print(json.dumps(as_json(body, posture), indent=2))
    else:
        print_tables(body, posture)
    problems = posture_problems(body, posture)
    for problem in problems:
        print(f"rigbridge: {problem}", file=sys.stderr)
    return 1 if problems else 0


def move_rig(args: argparse.Namespace, body: Body, posture: Posture) -> int:
    """Move the rig to the posture through the guard; print what it measures and what the
    guard changed. Exit 1 when the guard had to change the posture, 3 on a fault."""
    if is_remote(args):
        from rigbridge.cli.remote import pose_remote  # needs the net extra

        return pose_remote(args, body, posture)
    with open_rig(args, body) as rig:
        try:
            measured = rig.command(posture)
        except RigFault as fault:
            print(f"rigbridge: stopped: {fault}", file=sys.stderr)
            return 3
        print_moved(args, body, rig.bus.spec, posture, measured, [f"guard: {line}" for line in rig.guard.summary()])
    limited = any(reason in ("effective limit", "no feasible range") for _, reason in rig.guard.counts)
    return 1 if limited else 0


def print_moved(args: argparse.Namespace, body: Body, bus: str, posture: Posture, measured: dict[str, float],
                guard: list[str]) -> None:
    """The measured posture after a move (and what the guard changed), as text or JSON."""
    if args.json:
        print(json.dumps({"body": body.name, "bus": bus, "measured": measured,
                          "guard": [line.removeprefix("guard: ") for line in guard]}, indent=2))
        return
    print(f"moved {body.name!r} on {bus}; measured posture:")
    width = max(len(n) for n in measured)
    for name, value in measured.items():
        wanted = posture.values[body.dof_index(name)]
        print(f"  {name:<{width}}  {value:9.3f} {body.dof(name).unit:<4} (asked {wanted:.3f})")
    for line in guard:
        print(line)

