"""OpenSim Function elements -> rigbridge curves, still in OpenSim's units (radians, metres).

Each OpenSim function type that has an exact rigbridge curve is read here; any other is an
error that names the element and its line, so no part of a joint is silently dropped.
"""

from __future__ import annotations

from collections.abc import Callable

from lxml import etree

from rigbridge.errors import ModelError
from rigbridge.formats.xmlio import XmlSource
from rigbridge.model.curves import (
    Constant,
    Curve,
    Linear,
    PiecewiseLinear,
    Polynomial,
    SimmSpline,
)


def numbers_of(src: XmlSource, element: etree._Element, what: str) -> tuple[float, ...]:
    """The whitespace-separated numbers of an element's text (OpenSim's lists and vectors)."""
    text = element.text or ""
    try:
        return tuple(float(v) for v in text.split())
    except ValueError:
        raise src.error(element, f"<{element.tag}> of {what}: {text.strip()!r} is not a list of numbers") from None


def child(src: XmlSource, element: etree._Element, tag: str, what: str) -> etree._Element:
    found = element.find(tag)
    if found is None:
        raise src.error(element, f"<{element.tag}> of {what} has no <{tag}>")
    return found


def _knots(kind: type[PiecewiseLinear | SimmSpline]) -> Callable[[XmlSource, etree._Element, str], Curve]:
    def read(src: XmlSource, element: etree._Element, what: str) -> Curve:
        x = numbers_of(src, child(src, element, "x", what), what)
        y = numbers_of(src, child(src, element, "y", what), what)
        return kind(x, y)
    return read


def _constant(src: XmlSource, element: etree._Element, what: str) -> Curve:
    return Constant(single_number(src, child(src, element, "value", what), what))


def _linear(src: XmlSource, element: etree._Element, what: str) -> Curve:
    coefficients = numbers_of(src, child(src, element, "coefficients", what), what)
    if len(coefficients) != 2:
        raise src.error(element, f"<LinearFunction> of {what} needs 2 coefficients (slope, intercept), "
                                 f"has {len(coefficients)}")
    return Linear(*coefficients)


def _polynomial(src: XmlSource, element: etree._Element, what: str) -> Curve:
    return Polynomial(numbers_of(src, child(src, element, "coefficients", what), what))


def _multiplier(src: XmlSource, element: etree._Element, what: str) -> Curve:
    scale = single_number(src, child(src, element, "scale", what), what)
    inner = function_in(src, child(src, element, "function", what), what)
    return inner.reparametrised(1.0, 0.0, scale, 0.0)


def single_number(src: XmlSource, element: etree._Element, what: str) -> float:
    """An element whose text is one number (a <value>, a <scale>, a <default_value>)."""
    values = numbers_of(src, element, what)
    if len(values) != 1:
        raise src.error(element, f"<{element.tag}> of {what} must be one number, not {len(values)}")
    return values[0]


READERS: dict[str, Callable[[XmlSource, etree._Element, str], Curve]] = {
    "Constant": _constant,
    "LinearFunction": _linear,
    "PolynomialFunction": _polynomial,
    "SimmSpline": _knots(SimmSpline),
    # OpenSim 4.6 reads a NaturalCubicSpline as a SimmSpline (an old name of it); so do we.
    "NaturalCubicSpline": _knots(SimmSpline),
    "PiecewiseLinearFunction": _knots(PiecewiseLinear),
    "MultiplierFunction": _multiplier,
}


def read_function(src: XmlSource, element: etree._Element, what: str) -> Curve:
    """One typed function element (<SimmSpline>, <LinearFunction>, ...) as a Curve."""
    reader = READERS.get(element.tag)
    if reader is None:
        raise src.error(element, f"{what}: the OpenSim function <{element.tag}> cannot be represented "
                                 f"in a rigbridge body (it reads {', '.join(READERS)})")
    try:
        return reader(src, element, what)
    except ModelError as e:
        raise src.error(element, f"<{element.tag}> of {what}: {e}") from None


def function_in(src: XmlSource, holder: etree._Element, what: str) -> Curve:
    """The one function inside ``holder`` (4.x names it by attribute, 3.x wraps it in
    <function>, a constraint in <coupled_coordinates_function>)."""
    typed = [e for e in holder if isinstance(e.tag, str)]
    if len(typed) != 1:
        raise src.error(holder, f"<{holder.tag}> of {what} must hold exactly one function, has {len(typed)}")
    return read_function(src, typed[0], what)
