"""What every rigbridge XML format shares: a safe parser, schema checks, versions, places.

Every problem in a file becomes one FileFormatError naming path, line and column. The parser
resolves no entities, loads no DTD and touches no network, and a DOCTYPE is refused before
libxml2 reads what it declares: body files come from students' e-mails and web pages as often
as from colleagues.
"""

from __future__ import annotations

import math
import re
from collections.abc import Sequence
from importlib import resources
from pathlib import Path
from typing import Protocol, cast

from lxml import etree

from rigbridge.errors import FileFormatError

# What can hold a "<" that does not start an element, and where it ends.
_SKIPPED = ((b"<!--", b"-->"), (b"<![CDATA[", b"]]>"), (b"<?", b"?>"))
_TAG_NAME = re.compile(rb"<[^\s/>]+")
_ATTRIBUTE = re.compile(rb"""\s+([^\s=/>]+)\s*=\s*(?:"[^"]*"|'[^']*')""")
# libxml2's schema messages about an attribute begin "Element 'dof', attribute 'axis': ".
_SCHEMA_ATTRIBUTE = re.compile(r"Element '[^']*', attribute '([^']*)': ")


def _safe_parser(target: etree.ParserTarget | None = None) -> etree.XMLParser:
    """A parser that resolves no entities, loads no DTD and touches no network."""
    return etree.XMLParser(
        resolve_entities=False, no_network=True, load_dtd=False, dtd_validation=False, huge_tree=False,
        target=target,
    )


def _source_line(element: etree._Element) -> int | None:
    """libxml2's line for ``element``, None when it has none."""
    # lxml-stubs write `sourceline = ...  # Optional[int]`, a comment mypy does not read as a type.
    return cast("int | None", element.sourceline)


class _SchemaError(Protocol):
    """What validate reads of an lxml _LogEntry (lxml-stubs leave the error log untyped)."""

    message: str
    line: int
    path: str


def _schema_errors(schema: etree.XMLSchema) -> Sequence[_SchemaError]:
    """The schema's error log of its last validation: at run time a sequence of _LogEntry."""
    return cast("Sequence[_SchemaError]", schema.error_log)


class _Doctype(Exception):
    """Raised by _PrologCheck at a DOCTYPE, before libxml2 reads its internal subset."""


class _RootReached(Exception):
    """Raised by _PrologCheck at the root start tag: no DOCTYPE can follow."""


class _PrologCheck:
    """Parser target that only looks at the prolog and stops the parse as soon as it can."""

    def doctype(self, name: str, public_id: str | None, system_url: str | None) -> None:
        raise _Doctype()

    def start(self, tag: str | bytes, attrib: dict[str | bytes, str | bytes]) -> None:
        raise _RootReached()

    # The rest of lxml's target interface: nothing in the prolog but a DOCTYPE matters.
    def comment(self, text: str | bytes) -> None:
        return None

    def data(self, data: str | bytes) -> None:
        return None

    def end(self, tag: str | bytes) -> None:
        return None

    def close(self) -> None:
        return None


class XmlSource:
    """A parsed file plus what is needed to point at a place inside it."""

    def __init__(self, path: str | Path):
        self.path = Path(path)
        try:
            self.data = self.path.read_bytes()
        except OSError as e:
            raise FileFormatError(path, None, None, f"cannot read the file: {e.strerror}") from None
        self._line_starts = [0]
        for i, byte in enumerate(self.data):
            if byte == 0x0A:
                self._line_starts.append(i + 1)
        self._refuse_doctype()
        parser = _safe_parser()
        try:
            self.tree = etree.fromstring(self.data, parser).getroottree()
        except etree.XMLSyntaxError as e:
            line, column = e.position if e.position else (None, None)
            message = e.msg or str(e)
            # libxml2 appends its own ", line N, column M"; the location is ours to give. Some
            # of its messages hold a newline: the error is one line.
            message = " ".join(message.split(", line ")[0].split())
            raise FileFormatError(path, line or None, column or None, f"not well-formed XML: {message}") from None
        self._tag_offsets: dict[etree._Element, int] | None = None

    def _refuse_doctype(self) -> None:
        """A DOCTYPE is an error, found before its entities could be expanded even once."""
        try:
            etree.fromstring(self.data, _safe_parser(target=_PrologCheck()))
        except _Doctype:
            at = self.data.find(b"<!DOCTYPE")
            line, column = self._position(at) if at >= 0 else (None, None)
            raise FileFormatError(
                self.path, line, column,
                "a DOCTYPE declaration is not allowed in rigbridge files (no DTD or entity is ever "
                "read); remove it",
            ) from None
        except (_RootReached, etree.XMLSyntaxError):
            pass  # no DOCTYPE; a syntax error is reported by the real parse

    @property
    def root(self) -> etree._Element:
        return self.tree.getroot()

    def locate(self, element: etree._Element, attribute: str | None = None) -> tuple[int | None, int | None]:
        """Line and column (1-based) of an element's start tag, or of one of its attributes.

        libxml2 gives an element the line where its start tag *ends*; a tag spread over several
        lines would be reported at its last one, so the place is found in the file's bytes.
        """
        if self._tag_offsets is None:
            self._tag_offsets = self._index_start_tags()
        at = self._tag_offsets.get(element)
        if at is None:
            return _source_line(element), None
        if attribute is not None:
            found = self._attribute_offset(at, attribute)
            if found is not None:
                at = found
        return self._position(at)

    def _index_start_tags(self) -> dict[etree._Element, int]:
        """Offset of every element's "<", matched to the elements in document order."""
        if (self.tree.docinfo.encoding or "").upper().startswith(("UTF-16", "UTF-32", "UCS")):
            return {}  # not bytes this scan can read: lines only
        data = self.data
        offsets: list[int] = []
        at = data.find(b"<")
        while at >= 0:
            for opening, closing in _SKIPPED:
                if data.startswith(opening, at):
                    end = data.find(closing, at + len(opening))
                    at = -1 if end < 0 else data.find(b"<", end + len(closing))
                    break
            else:
                if data[at + 1:at + 2] != b"/":
                    offsets.append(at)
                at = data.find(b"<", at + 1)
        elements = [e for e in self.root.iter() if isinstance(e.tag, str)]
        if len(elements) != len(offsets):
            return {}  # the scan lost track somehow: lines only, never a wrong place
        return dict(zip(elements, offsets))

    def _attribute_offset(self, tag_at: int, attribute: str) -> int | None:
        """Offset of ``attribute``'s name inside the start tag at ``tag_at``, if it is there."""
        at = _TAG_NAME.match(self.data, tag_at)
        pos = at.end() if at else tag_at
        wanted = attribute.encode()
        while (found := _ATTRIBUTE.match(self.data, pos)) is not None:
            if found.group(1) == wanted:
                return found.start(1)
            pos = found.end()
        return None

    def _position(self, offset: int) -> tuple[int, int]:
        lo, hi = 0, len(self._line_starts) - 1
        while lo < hi:
            mid = (lo + hi + 1) // 2
            if self._line_starts[mid] <= offset:
                lo = mid
            else:
                hi = mid - 1
        start = self._line_starts[lo]
        return lo + 1, len(self.data[start:offset].decode("utf-8", "replace")) + 1

    def error(self, element: etree._Element, message: str, attribute: str | None = None) -> FileFormatError:
        line, column = self.locate(element, attribute)
        return FileFormatError(self.path, line, column, message)

    def numbers(self, element: etree._Element, attribute: str) -> tuple[float, ...]:
        """A number or number-list attribute as floats (empty when absent).

        The schema has checked the form; this also refuses what xs:double allows but no joint
        can use: NaN, INF and numbers too large for a float.
        """
        text = element.get(attribute)
        if text is None:
            return ()
        try:
            values = tuple(float(v) for v in text.split())
        except ValueError:
            raise self.error(element, f"{attribute}={text!r} is not a number", attribute) from None
        if not all(math.isfinite(v) for v in values):
            raise self.error(element, f"{attribute}={text!r}: numbers must be finite (not NaN or INF)",
                             attribute)
        return values

    def number(self, element: etree._Element, attribute: str) -> float | None:
        """A single-number attribute as a finite float, None when absent."""
        values = self.numbers(element, attribute)
        return values[0] if values else None

    def required_number(self, element: etree._Element, attribute: str) -> float:
        """A single-number attribute the schema requires, as a finite float."""
        value = self.number(element, attribute)
        if value is None:
            raise self.error(element, f"<{element.tag}> needs a {attribute} attribute")
        return value

    def vector3(self, element: etree._Element, attribute: str) -> tuple[float, float, float]:
        """A three-number attribute (the schemas' vector3) as finite floats."""
        values = self.numbers(element, attribute)
        if len(values) != 3:
            raise self.error(element, f"{attribute} must be three numbers, has {len(values)}", attribute)
        x, y, z = values
        return x, y, z

    def required_attribute(self, element: etree._Element, attribute: str) -> str:
        """An attribute the schema requires: its text (an error, never None, should it be missing)."""
        value = element.get(attribute)
        if value is None:
            raise self.error(element, f"<{element.tag}> needs a {attribute} attribute")
        return value

    def required_child(self, element: etree._Element, tag: str) -> etree._Element:
        """The first ``tag`` child, which the schema requires (an error should it be missing)."""
        found = element.find(tag)
        if found is None:
            raise self.error(element, f"<{element.tag}> needs a <{tag}> element")
        return found

    def check_root(self, tag: str, reads_major: int) -> None:
        """Right kind of file, and a version this rigbridge can read."""
        root = self.root
        if root.tag != tag:
            raise self.error(root, f"expected a <{tag}> file, found <{root.tag}>")
        version = root.get("version")
        if version is None:
            raise self.error(root, f"<{tag}> needs a version attribute, for example version=\"{reads_major}.0\"")
        form = re.fullmatch(r"([0-9]+)\.[0-9]+", version)
        if form is None:
            raise self.error(root, f"version {version!r} is not of the form MAJOR.MINOR", "version")
        if int(form.group(1)) > reads_major:
            raise self.error(
                root,
                f"this is a version {version} {tag} file; this rigbridge reads versions up to "
                f"{reads_major}.x: upgrade rigbridge to read it",
                "version",
            )

    def validate(self, schema_name: str) -> None:
        """Check against the bundled XSD; the first violation becomes the error."""
        schema = _schema(schema_name)
        if schema.validate(self.tree):
            return
        entry = _schema_errors(schema)[0]
        message = entry.message.replace("{http://www.w3.org/2001/XMLSchema}", "xs:")
        line: int | None = entry.line
        column: int | None = None
        if entry.path:
            try:
                found = self.tree.xpath(entry.path)
            except etree.XPathError:
                found = []
            elements = [e for e in found if isinstance(e, etree._Element)] if isinstance(found, list) else []
            # The path may name several elements; libxml2's line tells them apart.
            element = next((e for e in elements if _source_line(e) == entry.line), None)
            if element is None and elements:
                element = elements[0]
            if element is not None:
                about = _SCHEMA_ATTRIBUTE.match(message)
                line, column = self.locate(element, about.group(1) if about else None)
        raise FileFormatError(self.path, line, column, f"schema violation: {message}")


_SCHEMAS: dict[str, etree.XMLSchema] = {}


def _schema(name: str) -> etree.XMLSchema:
    if name not in _SCHEMAS:
        text = (resources.files("rigbridge.formats") / "schemas" / name).read_bytes()
        _SCHEMAS[name] = etree.XMLSchema(etree.fromstring(text, _safe_parser()))
    return _SCHEMAS[name]


def fmt(value: float) -> str:
    """A float as the shortest text that reads back to the same float ("2.0" -> "2")."""
    text = repr(float(value))
    return text[:-2] if text.endswith(".0") else text


def fmt_list(values) -> str:
    return " ".join(fmt(v) for v in values)


def serialize(root: etree._Element) -> bytes:
    etree.indent(root, space="  ")
    return etree.tostring(root, xml_declaration=True, encoding="UTF-8", pretty_print=True)
