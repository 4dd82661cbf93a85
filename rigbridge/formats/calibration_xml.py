"""Calibration files (docs/calibration-format.md), read and written.

Reading checks the file on its own (schema, numbers, each servo's map); reading with a body
(``load_calibration(path, body)``) runs every check of ``check_calibration`` too, and any
problem points at the line of the ``<servo>`` or ``<passive>`` it is about.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

from lxml import etree

from rigbridge.atomic import write_atomic
from rigbridge.calibration.calibration import Calibration, check_map, curve_culprit, first_problem, profile_of
from rigbridge.calibration.map import ServoMap
from rigbridge.errors import CalibrationError
from rigbridge.formats.xmlio import XmlSource, fmt, fmt_list, serialize
from rigbridge.model import Body

FORMAT_VERSION = "1.0"
READS_MAJOR = 1
LINEAR_ATTRIBUTES = ("reference_value", "reference_ticks", "ratio")


class _CalibrationReader:
    def __init__(self, src: XmlSource):
        self.src = src

    def servo(self, element: etree._Element) -> ServoMap:
        src = self.src
        dof = src.required_attribute(element, "dof")
        points = tuple((src.required_number(p, "value"), src.required_number(p, "ticks"))
                       for p in element.findall("point"))
        linear = {a: src.number(element, a) for a in LINEAR_ATTRIBUTES}
        if points:
            extra = [a for a, v in linear.items() if v is not None]
            if extra:
                raise src.error(element, f"<servo dof={dof!r}> has measured points and {extra[0]}: a servo "
                                "is mapped by a ratio or by a curve, not both", extra[0])
            linear = {}
        else:
            missing = [a for a, v in linear.items() if v is None]
            if missing:
                raise src.error(element, f"<servo dof={dof!r}> needs {missing[0]} (or measured <point>s)")
        try:
            profile = profile_of(src.required_attribute(element, "model"), dof=dof)
        except CalibrationError as e:
            raise src.error(element, str(e), "model") from None
        low, high = src.numbers(element, "range_ticks")
        servo = ServoMap(dof=dof, servo_id=int(src.required_attribute(element, "id")), model=profile.name,
                         deg_per_tick=profile.position.deg_per_tick, range_ticks=(low, high),
                         direction=int(src.required_attribute(element, "direction")), points=points,
                         bus=element.get("bus", ""))
        reference_value, reference_ticks, ratio = (linear.get(a) for a in LINEAR_ATTRIBUTES)
        if reference_value is None or reference_ticks is None or ratio is None:
            return servo  # mapped by its measured points
        return replace(servo, reference_value=reference_value, reference_ticks=reference_ticks, ratio=ratio)

    def servo_error(self, error: CalibrationError, element: etree._Element, servo: ServoMap) -> Exception:
        """A problem with the servo of ``element``: at the attribute, or the <point>, at fault."""
        attribute = error.attribute
        if attribute == "points":
            culprit = curve_culprit(servo.points)
            if culprit is not None:
                element, attribute = element.findall("point")[culprit], None
        return self.src.error(element, str(error), attribute)


def load_calibration(path: str | Path, body: Body | None = None) -> Calibration:
    """Read a calibration file; any problem is a FileFormatError with file, line and column."""
    src = XmlSource(path)
    src.check_root("calibration", READS_MAJOR)
    src.validate("calibration.xsd")
    root = src.root
    reader = _CalibrationReader(src)
    servo_elements = root.findall("servo")
    passive_elements = root.findall("passive")
    servos = []
    for element in servo_elements:
        servo = reader.servo(element)
        try:
            check_map(servo)
        except CalibrationError as e:
            raise reader.servo_error(e, element, servo) from None
        servos.append(servo)
    description = root.find("description")
    calibration = Calibration(
        body_name=src.required_attribute(root, "body"), servos=tuple(servos),
        passive=tuple(src.required_attribute(e, "dof") for e in passive_elements),
        bus=root.get("bus", ""), created=root.get("created", ""),
        description=(description.text or "").strip() if description is not None else "",
    )
    if body is not None:
        # The first problem points at the <servo> or <passive> it is about; the rest at the root.
        problem = first_problem(calibration, body)
        if problem is not None:
            error = problem.error
            if problem.servo is not None:
                i = problem.servo
                raise reader.servo_error(error, servo_elements[i], servos[i])
            if problem.passive is not None:
                raise src.error(passive_elements[problem.passive], str(error), "dof")
            raise src.error(root, str(error), error.attribute)
    return calibration


def calibration_to_xml(calibration: Calibration) -> bytes:
    root = etree.Element("calibration", version=FORMAT_VERSION, body=calibration.body_name)
    if calibration.bus:
        root.set("bus", calibration.bus)
    if calibration.created:
        root.set("created", calibration.created)
    if calibration.description:
        etree.SubElement(root, "description").text = calibration.description
    for servo in calibration.servos:
        e = etree.SubElement(root, "servo", dof=servo.dof, id=str(servo.servo_id), model=servo.model)
        if servo.bus:
            e.set("bus", servo.bus)
        e.set("direction", str(servo.direction))
        if not servo.points:
            e.set("reference_value", fmt(servo.reference_value))
            e.set("reference_ticks", fmt(servo.reference_ticks))
            e.set("ratio", fmt(servo.ratio))
        e.set("range_ticks", fmt_list(servo.range_ticks))
        for value, ticks in servo.points:
            etree.SubElement(e, "point", value=fmt(value), ticks=fmt(ticks))
    for name in calibration.passive:
        etree.SubElement(root, "passive", dof=name)
    return serialize(root)


def save_calibration(calibration: Calibration, path: str | Path) -> None:
    """Write atomically: an interrupted save leaves the old file whole."""
    write_atomic(path, calibration_to_xml(calibration))
