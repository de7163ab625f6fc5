"""The one reader of CiberRato's XML: labs, grids, parameter files and the UDP datagrams.

Each document is parsed by defusedxml's SAX driver (expat underneath) rather
than ElementTree because SAX reports the line of every element, so an error
can say "line 7, <Row Pos="3">".  A document type declaration is refused at
its first byte (``forbid_dtd=True``, and with it every entity declaration and
external reference): CiberRato's XML never needs one, and expat's own cap on
entity expansion still let a 240 kB upload expand to 20 M characters in one C
call that held the interpreter lock (the e-stop waited seconds).  With no DTD
the parse is linear in the (capped) input and calls back into Python per
element, so a parse in a worker thread cannot starve the event loop.

Attributes are read with one number parser (``number``, ``whole``).  Every
problem is raised as the caller's error type (``MazeError`` for a file,
``ProtocolError`` for a datagram; ``XMLError`` by default), its message naming
the source, the line and the element.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from dataclasses import dataclass, field
from xml.sax import SAXParseException
from xml.sax.expatreader import ExpatLocator
from xml.sax.handler import ContentHandler
from xml.sax.saxutils import quoteattr
from xml.sax.xmlreader import AttributesImpl

from defusedxml import DTDForbidden, EntitiesForbidden, ExternalReferenceForbidden
from defusedxml.expatreader import create_parser


class XMLError(ValueError):
    """A CiberRato XML document that cannot be read; the message says where and why."""


ErrorType = type[ValueError]


@dataclass(eq=False, slots=True)
class Element:
    """One XML element with the line it started on (for error messages) and its children.

    ``get``, ``find``, iteration and ``text`` read as ElementTree's do.
    """

    tag: str
    attrs: dict[str, str]
    line: int
    depth: int
    source: str = ""
    error: ErrorType = XMLError
    children: list[Element] = field(default_factory=list)
    text: str | None = None  # the character data before the first child

    @property
    def attrib(self) -> dict[str, str]:
        return self.attrs

    def get(self, name: str, default: str | None = None) -> str | None:
        return self.attrs.get(name, default)

    def find(self, tag: str) -> Element | None:
        for child in self.children:
            if child.tag == tag:
                return child
        return None

    def __iter__(self) -> Iterator[Element]:
        return iter(self.children)

    def iter(self) -> Iterator[Element]:
        """This element and every one inside it, in document order."""
        yield self
        for child in self.children:
            yield from child.iter()

    def label(self, source: str | None = None, *names: str) -> str:
        shown = "".join(
            f" {n}={quoteattr(_short(self.attrs[n]))}" for n in names if n in self.attrs
        )
        return f"{self.source if source is None else source}, line {self.line}, <{self.tag}{shown}>"

    def fail(self, message: str, *names: str) -> ValueError:
        """The document's error for ``message`` about this element (``names``: attrs shown)."""
        return self.error(f"{self.label(None, *names)}: {message}")


def _short(value: str, limit: int = 40) -> str:
    """An attribute as an error message shows it: a long one cut, never echoed whole."""
    return value if len(value) <= limit else f"{value[:limit]}… ({len(value)} characters)"


def read(data: str | bytes, source: str, error: ErrorType = XMLError) -> Element:
    """The document's root element; raises ``error`` for malformed or refused XML."""
    elements = read_elements(data, source, error)
    if not elements:
        raise error(f"{source}: no element")
    return elements[0]


def read_elements(data: str | bytes, source: str, error: ErrorType = XMLError) -> list[Element]:
    """Every element in document order; raises ``error`` for malformed or refused XML."""
    handler = _Elements(source, error)
    parser = create_parser(forbid_dtd=True, forbid_entities=True, forbid_external=True)
    parser.setContentHandler(handler)
    handler.setDocumentLocator(ExpatLocator(parser))  # ``parse`` would; ``feed`` does not
    try:
        parser.feed(data)
        parser.close()
    except DTDForbidden as exc:
        raise error(
            f"{source}, line {handler.line()}: refused XML construct: a document type "
            f"declaration (<!DOCTYPE {exc.name}>) is not allowed: CiberRato's XML uses no DTD "
            f"or entities"
        ) from None
    except (EntitiesForbidden, ExternalReferenceForbidden) as exc:
        what = f"entity declaration {exc.name!r}" if isinstance(exc, EntitiesForbidden) else exc
        raise error(
            f"{source}, line {handler.line()}: refused XML construct: {what} is not allowed: "
            f"CiberRato's XML uses no DTD or entities"
        ) from None
    except SAXParseException as exc:
        raise error(
            f"{source}, line {exc.getLineNumber()}, column {exc.getColumnNumber() + 1}: "
            f"malformed XML: {exc.getMessage()}"
        ) from None
    return handler.elements


class _Elements(ContentHandler):
    """Builds the ``Element`` tree as defusedxml's SAX parser reports it, with each line."""

    def __init__(self, source: str, error: ErrorType) -> None:
        super().__init__()
        self.source, self.error = source, error
        self.elements: list[Element] = []
        self._open: list[Element] = []

    def line(self) -> int:
        return self._locator.getLineNumber() if self._locator is not None else 1

    def startElement(self, name: str, attrs: AttributesImpl) -> None:  # SAX names it
        element = Element(name, dict(attrs), self.line(), len(self._open), self.source, self.error)
        if self._open:
            self._open[-1].children.append(element)
        self.elements.append(element)
        self._open.append(element)

    def endElement(self, name: str) -> None:
        self._open.pop()

    def characters(self, content: str) -> None:
        if self._open and not self._open[-1].children:
            current = self._open[-1]
            current.text = content if current.text is None else current.text + content


def text_attr(element: Element, attr: str) -> str:
    """An attribute that must be there."""
    raw = element.attrs.get(attr)
    if raw is None:
        raise element.fail(f"missing attribute {attr}")
    return raw


def number(element: Element, attr: str, source: str | None = None) -> float:
    """A finite number attribute (``source``: how an error names the document, if not its own)."""
    raw = element.attrs.get(attr)
    if raw is None:
        raise element.error(f"{element.label(source)}: missing attribute {attr}")
    try:
        value = float(raw)
    except ValueError:
        value = math.nan
    if not math.isfinite(value):
        raise element.error(f"{element.label(source, attr)}: {attr} is not a number")
    return value


def whole(
    element: Element, attr: str, source: str | None = None, *, per: int = 1, signed: bool = False
) -> int:
    """An attribute that must be a whole multiple of ``per`` (returned divided by it), ≥ 0
    unless ``signed``."""
    value = number(element, attr, source) / per
    if value != int(value) or (value < 0 and not signed):
        if signed or per == 1:
            need = "a whole number" if signed else "a whole number ≥ 0"
        else:
            need = f"a multiple of {per} (a cell is {per} units)"
        raise element.error(f"{element.label(source, attr)}: {attr} must be {need}")
    return int(value)
