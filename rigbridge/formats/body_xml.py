"""Body files: the paper's XML body description, read and written (docs/body-format.md).

Joints nest as the body tree does. Reading checks the schema first, then what a schema cannot
say (names that exist, ranges in order, acyclic influences), and every error points at the
element or attribute responsible.
"""

from __future__ import annotations

import itertools
import os
from pathlib import Path

from lxml import etree

from rigbridge.atomic import write_atomic
from rigbridge.errors import DependencyCycleError, FileFormatError, ModelError
from rigbridge.formats.curve_xml import curve_element, only_child_curve, parse_curve
from rigbridge.formats.xmlio import XmlSource, fmt, fmt_list, serialize
from rigbridge.model import (
    Body,
    Coupling,
    Curve3,
    CurveInput,
    Dof,
    DofKind,
    GraphicObject,
    Joint,
    JointType,
    Modifier,
    SlidingCurve,
)
from rigbridge.model.dof import Vector3
from rigbridge.model.sources import SourceCoordinate

FORMAT_VERSION = "1.0"
READS_MAJOR = 1


def _vector(src: XmlSource, element: etree._Element | None, attribute: str,
            default: Vector3 = (0.0, 0.0, 0.0)) -> Vector3:
    if element is None or element.get(attribute) is None:
        return default
    return src.vector3(element, attribute)


def _text(element: etree._Element, tag: str) -> str:
    child = element.find(tag)
    return (child.text or "").strip() if child is not None else ""


# Which attribute a Dof's ModelError is about, by a word of its message.
_DOF_PROBLEM_ATTRIBUTE = (("max_velocity", "max_velocity_per_s"), ("max_acceleration", "max_acceleration_per_s2"),
                          ("axis", "axis"), ("comfort", "comfort_min"), ("rest", "rest"), ("min", "min"))


def _comfort_culprit(dof: etree._Element, low: float, high: float) -> str:
    """Which end of a comfort range that does not fit inside low..high to point at."""
    comfort_min = dof.get("comfort_min")
    if comfort_min is not None and low <= float(comfort_min) <= high:
        return "comfort_max" if dof.get("comfort_max") is not None else "comfort_min"
    return "comfort_min" if comfort_min is not None else "comfort_max"


class _BodyReader:
    def __init__(self, src: XmlSource):
        self.src = src
        self.joints: list[Joint] = []
        self.dof_kinds: dict[str, DofKind] = {}
        self.element_of: dict[str, etree._Element] = {}  # "joint.dof" or joint name -> element
        self.coupling_of: dict[str, etree._Element] = {}  # driven Dof -> its <coupling>

    def read(self) -> Body:
        root = self.src.root
        self._joint(self.src.required_child(root, "joint"), parent=None)
        modifiers = [self._modifier(e) for e in root.findall("modifier")]
        couplings = [self._coupling(e) for e in root.findall("coupling")]
        sources = [self._source(e) for holder in root.findall("sources") for e in holder.findall("coordinate")]
        try:
            return Body(self.src.required_attribute(root, "name"), tuple(self.joints), tuple(modifiers),
                        tuple(couplings), description=_text(root, "description"), sources=tuple(sources))
        except DependencyCycleError as e:
            raise self.src.error(self._cycle_element(e.dofs), str(e)) from None
        except ModelError as e:
            raise self.src.error(root, str(e)) from None

    def _cycle_element(self, cycle: list[str]) -> etree._Element:
        """The first <modifier> or <coupling> that forms one link of the cycle.

        Links are looked for as (influencer, influenced) first, then the other way round, so
        the answer does not depend on which way the model lists the cycle.
        """
        forward = set(itertools.pairwise(cycle))
        for links in (forward, {(b, a) for a, b in forward}):
            for e in self.src.root:
                pair = (e.get("influencer") or e.get("driver"), e.get("influenced") or e.get("driven"))
                if pair in links:
                    return e
        return self.src.root

    def _joint(self, element: etree._Element, parent: str | None) -> None:
        name = self.src.required_attribute(element, "name")
        if name in self.element_of:
            raise self.src.error(element, f"a second joint is named {name!r}", "name")
        self.element_of[name] = element
        dofs = tuple(self._dof(name, e) for e in element.findall("dof"))
        graphics = tuple(self._graphic(name, e) for e in element.findall("graphic"))
        placement = element.find("placement")
        try:
            joint = Joint(
                name, JointType(self.src.required_attribute(element, "type")), dofs, parent,
                translation_mm=_vector(self.src, placement, "translation_mm"),
                rotation_deg=_vector(self.src, placement, "rotation_deg"),
                graphics=graphics, description=_text(element, "description"),
            )
        except ModelError as e:
            # Dofs that do not fit the joint's type ("a uniaxial joint has ..."): point at the type.
            attribute = "type" if f"a {element.get('type')} joint has" in str(e) else None
            raise self.src.error(element, str(e), attribute) from None
        self.joints.append(joint)
        for child in element.findall("joint"):
            self._joint(child, parent=name)

    def _dof(self, joint: str, element: etree._Element) -> Dof:
        name = self.src.required_attribute(element, "name")
        qualified = f"{joint}.{name}"
        if qualified in self.element_of:
            raise self.src.error(element, f"joint {joint!r} has a second Dof named {name!r}", "name")
        self.element_of[qualified] = element
        kind = DofKind(element.get("kind"))
        self.dof_kinds[qualified] = kind
        sliding = element.find("sliding")
        placement = element.find("placement")
        low, high = self.src.required_number(element, "min"), self.src.required_number(element, "max")
        try:
            return Dof(
                name, kind, _vector(self.src, element, "axis"), low, high,
                rest=self.src.number(element, "rest"),
                comfort_min=self.src.number(element, "comfort_min"),
                comfort_max=self.src.number(element, "comfort_max"),
                translation_mm=_vector(self.src, placement, "translation_mm"),
                rotation_deg=_vector(self.src, placement, "rotation_deg"),
                sliding=None if sliding is None else self._sliding(sliding, kind),
                description=_text(element, "description"),
                max_velocity_per_s=self.src.number(element, "max_velocity_per_s"),
                max_acceleration_per_s2=self.src.number(element, "max_acceleration_per_s2"),
            )
        except ModelError as e:
            problem = str(e).split(": ", 1)[-1]
            attribute = next((a for key, a in _DOF_PROBLEM_ATTRIBUTE if key in problem), None)
            if attribute == "comfort_min":
                attribute = _comfort_culprit(element, low, high)
            raise self.src.error(element, f"Dof {qualified!r}: {problem}", attribute) from None

    def _sliding(self, element: etree._Element, kind: DofKind) -> SlidingCurve:
        source = CurveInput(element.get("input", "value"))
        input_kind = "param" if source is CurveInput.PARAM else _unit_kind(kind)
        curves = [
            parse_curve(self.src, only_child_curve(self.src, self.src.required_child(element, axis)), input_kind, "mm")
            for axis in "xyz"
        ]
        return SlidingCurve(Curve3(*curves), source)

    def _graphic(self, joint: str, element: etree._Element) -> GraphicObject:
        placement = element.find("placement")
        mesh = element.get("mesh")
        if mesh is not None:  # the file says where, relative to itself; the model keeps it absolute
            mesh = str((self.src.path.parent / mesh).resolve())
        size_mm = _vector(self.src, element, "size_mm", (10.0, 10.0, 10.0))
        if not all(s > 0 for s in size_mm):
            raise self.src.error(element, f"size_mm {' '.join(f'{s:g}' for s in size_mm)}: a shape's length, width "
                                 "and depth must each be above 0", "size_mm")
        mesh_scale = _vector(self.src, element, "mesh_scale", (1.0, 1.0, 1.0))
        if 0.0 in mesh_scale:  # a negative factor mirrors the mesh; a zero one flattens it
            raise self.src.error(element, f"mesh_scale {' '.join(f'{f:g}' for f in mesh_scale)} has a zero factor, "
                                 "which flattens the mesh (a negative one mirrors it)", "mesh_scale")
        return GraphicObject(
            self.src.required_attribute(element, "name"), element.get("shape"), mesh,
            size_mm=size_mm,
            translation_mm=_vector(self.src, placement, "translation_mm"),
            rotation_deg=_vector(self.src, placement, "rotation_deg"),
            mesh_scale=mesh_scale,
        )

    def _source(self, element: etree._Element) -> SourceCoordinate:
        """A <coordinate> of <sources>: its Dof must be one of the body's."""
        dof = self._known_dof(element, "dof")
        rotational = element.get("rotational") in ("true", "1")
        holder = element.find("curve")
        # The curve reads the coordinate in the source model's units (radians or metres).
        curve = None if holder is None else parse_curve(self.src, only_child_curve(self.src, holder),
                                                        "rad" if rotational else "m",
                                                        _unit_kind(self.dof_kinds[dof]))
        return SourceCoordinate(
            self.src.required_attribute(element, "name"), dof, rotational,
            scale=_or(self.src.number(element, "scale"), 1.0), shift=_or(self.src.number(element, "shift"), 0.0),
            curve=curve, driven=element.get("driven") in ("true", "1"),
            model=_model_of(element),
        )

    def _known_dof(self, element: etree._Element, attribute: str) -> str:
        name = self.src.required_attribute(element, attribute)
        if name not in self.dof_kinds:
            joint = name.split(".")[0]
            if joint not in self.element_of:
                problem = f"there is no joint {joint!r}"
            else:
                dofs = [d.split(".", 1)[1] for d in self.dof_kinds if d.startswith(joint + ".")]
                problem = f"joint {joint!r} has no Dof {name.split('.', 1)[1]!r} (it has: {', '.join(dofs) or 'none'})"
            raise self.src.error(element, f"{attribute}={name!r}: {problem}", attribute)
        return name

    def _input_kind(self, element: etree._Element, source_dof: str) -> tuple[CurveInput, str]:
        source = CurveInput(element.get("input", "param" if element.tag == "modifier" else "value"))
        kind = "param" if source is CurveInput.PARAM else _unit_kind(self.dof_kinds[source_dof])
        return source, kind

    def _modifier(self, element: etree._Element) -> Modifier:
        influenced = self._known_dof(element, "influenced")
        influencer = self._known_dof(element, "influencer")
        source, input_kind = self._input_kind(element, influencer)
        output_kind = _unit_kind(self.dof_kinds[influenced])
        bounds = {}
        for tag in ("min", "max"):
            holder = element.find(tag)
            if holder is not None:
                bounds[tag] = parse_curve(self.src, only_child_curve(self.src, holder), input_kind, output_kind)
        try:
            return Modifier(influenced, influencer, source, bounds.get("min"), bounds.get("max"))
        except ModelError as e:
            raise self.src.error(element, str(e)) from None

    def _coupling(self, element: etree._Element) -> Coupling:
        driven = self._known_dof(element, "driven")
        driver = self._known_dof(element, "driver")
        if driven in self.coupling_of:
            first_line = self.src.locate(self.coupling_of[driven])[0]
            raise self.src.error(element, f"driven={driven!r}: that Dof is already driven by the coupling on "
                                 f"line {first_line}; a Dof follows one Coupling at most", "driven")
        self.coupling_of[driven] = element
        source, input_kind = self._input_kind(element, driver)
        curve = parse_curve(self.src, only_child_curve(self.src, element), input_kind,
                            _unit_kind(self.dof_kinds[driven]))
        try:
            return Coupling(driven, driver, curve, source)
        except ModelError as e:
            raise self.src.error(element, str(e)) from None


def _unit_kind(kind: DofKind) -> str:
    return "deg" if kind is DofKind.ROTATION else "mm"


def _model_of(coordinate: etree._Element) -> str:
    """The source model a <coordinate> came from: its <sources>'s ``model``."""
    holder = coordinate.getparent()
    return "" if holder is None else holder.get("model", "")


def _or(value: float | None, default: float) -> float:
    return default if value is None else value


def load_body(path: str | Path) -> Body:
    """Read a body file; any problem is a FileFormatError with file, line and column."""
    src = XmlSource(path)
    src.check_root("body", READS_MAJOR)
    src.validate("body.xsd")
    return _BodyReader(src).read()


# ---- writing ---------------------------------------------------------------------------


def _placement_element(parent: etree._Element, translation_mm, rotation_deg) -> None:
    attributes = {}
    if any(translation_mm):
        attributes["translation_mm"] = fmt_list(translation_mm)
    if any(rotation_deg):
        attributes["rotation_deg"] = fmt_list(rotation_deg)
    if attributes:
        etree.SubElement(parent, "placement", attributes)


def _description(parent: etree._Element, text: str) -> None:
    if text:
        etree.SubElement(parent, "description").text = text


def _dof_element(dof: Dof) -> etree._Element:
    e = etree.Element("dof", name=dof.name, kind=dof.kind.value, axis=fmt_list(dof.axis),
                      min=fmt(dof.min), max=fmt(dof.max), rest=fmt(dof.rest),
                      comfort_min=fmt(dof.comfort_min), comfort_max=fmt(dof.comfort_max))
    for attribute in ("max_velocity_per_s", "max_acceleration_per_s2"):
        if getattr(dof, attribute) is not None:
            e.set(attribute, fmt(getattr(dof, attribute)))
    _description(e, dof.description)
    _placement_element(e, dof.translation_mm, dof.rotation_deg)
    if dof.sliding is not None:
        sliding = etree.SubElement(e, "sliding", input=dof.sliding.input.value)
        path = dof.sliding.path
        for axis, curve in zip("xyz", (path.x, path.y, path.z)):
            etree.SubElement(sliding, axis).append(curve_element(curve))
    return e


def _joint_element(joint: Joint, children: dict[str | None, list[Joint]], base_dir: Path | None) -> etree._Element:
    e = etree.Element("joint", name=joint.name, type=joint.type.value)
    _description(e, joint.description)
    _placement_element(e, joint.translation_mm, joint.rotation_deg)
    for dof in joint.dofs:
        e.append(_dof_element(dof))
    for g in joint.graphics:
        attributes = {"name": g.name, "size_mm": fmt_list(g.size_mm)}
        if g.shape:
            attributes["shape"] = g.shape
        if g.mesh:
            attributes["mesh"] = os.path.relpath(g.mesh, base_dir) if base_dir else g.mesh
        if g.mesh_scale != (1.0, 1.0, 1.0):
            attributes["mesh_scale"] = fmt_list(g.mesh_scale)
        _placement_element(etree.SubElement(e, "graphic", attributes), g.translation_mm, g.rotation_deg)
    for child in children.get(joint.name, []):
        e.append(_joint_element(child, children, base_dir))
    return e


def body_to_xml(body: Body, base_dir: str | Path | None = None) -> bytes:
    """The body file's bytes; mesh paths relative to ``base_dir`` (absolute without one)."""
    base_dir = Path(base_dir).resolve() if base_dir is not None else None
    root = etree.Element("body", name=body.name, version=FORMAT_VERSION)
    _description(root, body.description)
    children: dict[str | None, list[Joint]] = {}
    for joint in body.joints:
        children.setdefault(joint.parent, []).append(joint)
    root.append(_joint_element(body.joints[0], children, base_dir))
    for m in body.modifiers:
        e = etree.SubElement(root, "modifier", influenced=m.influenced, influencer=m.influencer,
                             input=m.input.value)
        for tag, curve in (("min", m.min_curve), ("max", m.max_curve)):
            if curve is not None:
                etree.SubElement(e, tag).append(curve_element(curve))
    for c in body.couplings:
        e = etree.SubElement(root, "coupling", driven=c.driven, driver=c.driver, input=c.input.value)
        e.append(curve_element(c.curve))
    _sources_elements(root, body.sources)
    return serialize(root)


def _sources_elements(root: etree._Element, sources: tuple[SourceCoordinate, ...]) -> None:
    """One <sources> per source model, each coordinate with the Dof it became."""
    holders: dict[str, etree._Element] = {}
    for s in sources:
        if s.model not in holders:
            holders[s.model] = etree.SubElement(root, "sources", {"format": "opensim"})
            if s.model:
                holders[s.model].set("model", s.model)
        e = etree.SubElement(holders[s.model], "coordinate", name=s.name, dof=s.dof,
                             rotational="true" if s.rotational else "false")
        if s.curve is not None:
            curve = curve_element(s.curve)
            curve.set("x_unit", "rad" if s.rotational else "m")  # the coordinate, in its model's units
            etree.SubElement(e, "curve").append(curve)
        else:
            e.set("scale", fmt(s.scale))
            e.set("shift", fmt(s.shift))
        if s.driven:
            e.set("driven", "true")


def save_body(body: Body, path: str | Path) -> None:
    """Write a body file atomically (the old file stays whole until the new one is)."""
    write_atomic(path, body_to_xml(body, Path(path).parent))


__all__ = ["FORMAT_VERSION", "FileFormatError", "body_to_xml", "load_body", "save_body"]
