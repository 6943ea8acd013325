"""An OpenDocument spreadsheet (.ods): its sheets from content.xml, its user-defined properties
from meta.xml. Refused when password-protected, when an element links out of the package (a
clickable text:a excepted) or binds a macro that is not the document's own, when a formula
reaches out, or when a sheet holds more non-empty rows or cells than the limits allow
(repeats multiplied out; trailing empty rows, which LibreOffice writes to row 1,048,576, are not
held rows)."""
from __future__ import annotations

import re

from .book import EXTERNAL, Book, check_formula, check_layout
from .container import Container
from .limits import Limits
from .reasons import Refusal, shown
from .xmlparse import attr, local, parse

MIMETYPE = b"application/vnd.oasis.opendocument.spreadsheet"
FOREIGN_MACRO = "runs a macro that is not the document's own (a LibreOffice macro): not opened"
XLINK = "http://www.w3.org/1999/xlink"
ODF_TABLE = "urn:oasis:names:tc:opendocument:xmlns:table:1.0"
ODF_OFFICE = "urn:oasis:names:tc:opendocument:xmlns:office:1.0"
ODF_TEXT = "urn:oasis:names:tc:opendocument:xmlns:text:1.0"
ODF_META = "urn:oasis:names:tc:opendocument:xmlns:meta:1.0"
ODF_SCRIPT = "urn:oasis:names:tc:opendocument:xmlns:script:1.0"
CELLS = ("table-cell", "covered-table-cell")
_USER_DEFINED = f"{ODF_META} user-defined"


def inspect(z: Container) -> Book:
    """The spreadsheet's sheets and user-defined properties, or a Refusal."""
    mimetype = b"".join(z.read("mimetype", 1000)).strip()
    if mimetype != MIMETYPE:
        what = mimetype.decode("ascii", "replace").rpartition(".")[2] or "unknown"
        raise Refusal(f"not a spreadsheet (an OpenDocument {shown(what)})")
    encrypted = []

    def entry(name, attrs):
        if local(name) == "encryption-data":
            encrypted.append(name)

    manifest = z.part("META-INF/manifest.xml")
    if manifest:
        parse(z, manifest, entry)
    if encrypted:
        raise Refusal("password-protected")
    content = z.part("content.xml")
    if content is None:
        raise Refusal("damaged: no content.xml")
    sheets = _Content(z.limits, content).read(z)
    styles = z.part("styles.xml")
    if styles:
        parse(z, styles, _links_only(z.limits, styles), limit=z.limits.entry_bytes)
    check_layout(sheets)
    meta = z.part("meta.xml")
    return Book("ods", sheets, _meta(z, meta) if meta else {})


def _check_link(uri: str, name: str, attrs: dict[str, str]) -> None:
    """Refuse an ODF element that refers out of the package (a clickable text:a excepted), or
    binds a macro that is not the document's own (one of LibreOffice's installed macros would
    run outside macro security: CVE-2019-9851)."""
    if (uri == ODF_TABLE and name in ("table-source", "cell-range-source", "dde-link", "dde-source")
            or uri == ODF_OFFICE and name == "dde-source"):
        raise Refusal(EXTERNAL)
    if uri == ODF_SCRIPT and name == "event-listener" and attr(attrs, "macro-name", ODF_SCRIPT) \
            and attr(attrs, "location", ODF_SCRIPT) != "document":
        raise Refusal(FOREIGN_MACRO)
    href = attr(attrs, "href", XLINK)
    if href is None:
        return
    low = href.strip().lower()
    if low.startswith("vnd.sun.star.script:"):
        query = dict(p.partition("=")[::2] for p in low.partition("?")[2].split("&"))
        if query.get("location") != "document":
            raise Refusal(FOREIGN_MACRO)
    elif low.startswith("macro:"):
        raise Refusal(FOREIGN_MACRO)
    elif not (uri == ODF_TEXT and name == "a") and _outside(href):
        raise Refusal(EXTERNAL)


def _outside(href: str) -> bool:
    """Whether an xlink:href leaves the package: a URL or drive, an absolute path, '..'."""
    href = href.strip()
    if href.startswith("#"):
        return False
    if re.match(r"[A-Za-z][A-Za-z0-9+.-]*:", href) or href.startswith("/") or "\\" in href:
        return True
    return ".." in href.split("/")


def _links_only(limits: Limits, part: str):
    """A start handler checking links only (and the element count)."""
    count = [0]

    def start(name: str, attrs: dict[str, str]) -> None:
        count[0] += 1
        if count[0] > limits.elements:
            raise Refusal(f"too large: over {limits.elements} XML elements in {shown(part)}")
        uri, _, tag = name.rpartition(" ")
        _check_link(uri, tag, attrs)
    return start


class _Content:
    """content.xml, streamed: the names of the sheets (office:spreadsheet's table:table);
    refuses links out of the package, formulas that reach out, a sheet holding non-empty rows
    beyond limits.rows, and more than limits.cells non-empty cells (repeats multiplied out)."""

    def __init__(self, limits: Limits, part: str):
        self.limits, self.part = limits, part
        self.depth, self.max_elements = limits.depth, limits.elements
        self.names: list[str] = []
        self.stack: list[tuple[str, str]] = []  # (namespace, name) of the open elements
        self.elements = 0
        self.sheet, self.rows, self.cells = "", 0, 0  # the sheet, its rows so far; cells in all
        self.repeat, self.row_cells = 1, 0  # the open row's repeat count and non-empty cells
        self.cell, self.filled = 0, False  # the open cell's repeat count, whether it holds anything

    def read(self, z: Container) -> tuple[str, ...]:
        parse(z, self.part, self.start, self.end, limit=self.limits.entry_bytes)
        return tuple(self.names)

    def start(self, name: str, attrs: dict[str, str]) -> None:
        if len(self.stack) > self.depth:
            raise Refusal(f"too large: XML nested over {self.depth} deep in {shown(self.part)}")
        self.elements += 1
        if self.elements > self.max_elements:
            raise Refusal(f"too large: over {self.max_elements} XML elements in {shown(self.part)}")
        uri, _, tag = name.rpartition(" ")
        _check_link(uri, tag, attrs)
        parent = self.stack[-1] if self.stack else ("", "")
        self.stack.append((uri, tag))
        if parent[0] == ODF_TABLE and parent[1] in CELLS:
            self._fill()  # a text:p, a frame, an annotation
        if uri == ODF_TABLE:
            self._table_start(tag, attrs, parent)

    def _table_start(self, tag: str, attrs: dict[str, str], parent: tuple[str, str]) -> None:
        if tag == "table" and parent == (ODF_OFFICE, "spreadsheet"):
            self.sheet, self.rows = attr(attrs, "name", ODF_TABLE) or "", 0
            self.names.append(self.sheet)
        elif tag == "table-row":
            self.repeat, self.row_cells = _count(attr(attrs, "number-rows-repeated", ODF_TABLE)), 0
        elif tag in CELLS:
            self.cell, self.filled = _count(attr(attrs, "number-columns-repeated", ODF_TABLE)), False
            formula = attr(attrs, "formula", ODF_TABLE)
            if formula:
                check_formula(formula, self.sheet)
            if formula or attr(attrs, "value-type", ODF_OFFICE):
                self._fill()

    def _fill(self) -> None:
        """The open cell holds something: its repeats count as non-empty cells of the row."""
        if self.cell and not self.filled:
            self.filled = True
            self.row_cells += self.cell

    def end(self, name: str) -> None:
        uri, tag = self.stack.pop()
        if uri != ODF_TABLE:
            return
        if tag in CELLS:
            self.cell = 0
        elif tag == "table-row":
            if self.row_cells:
                self._held_row()
            self.rows += self.repeat

    def _held_row(self) -> None:
        """A row with non-empty cells ends: refuse it beyond limits.rows or past limits.cells."""
        last, limit = self.rows + self.repeat, self.limits.rows
        if last > limit:
            raise Refusal(f"too large: sheet {shown(self.sheet)} holds rows to {last} (limit {limit})")
        self.cells += self.repeat * self.row_cells
        if self.cells > self.limits.cells:
            raise Refusal(f"too large: over {self.limits.cells} cells (at sheet {shown(self.sheet)})")


def _count(text: str | None) -> int:
    """A repeat count: 1 when absent; at least 1; a huge or odd one as 10**12 (refused later
    if the row or cell holds anything)."""
    if text is None:
        return 1
    text = text.strip()
    if not text.isdigit() or len(text) > 12:
        return 10 ** 12
    return max(1, int(text))


def _meta(z: Container, part: str) -> dict[str, str]:
    """meta.xml's <meta:user-defined meta:name=…> properties, as text (the first of a name)."""
    reader = _UserDefined()
    parse(z, part, reader.start, reader.end, reader.text)
    return reader.found


class _UserDefined:
    """<meta:user-defined meta:name=…>, its value the text inside."""

    def __init__(self):
        self.found: dict[str, str] = {}
        self.name: str | None = None
        self.value: list[str] = []

    def start(self, name: str, attrs: dict[str, str]) -> None:
        if name == _USER_DEFINED:
            self.name, self.value = attr(attrs, "name", ODF_META) or "", []

    def end(self, name: str) -> None:
        if name == _USER_DEFINED and self.name is not None:
            self.found.setdefault(self.name, "".join(self.value))
            self.name = None

    def text(self, data: str) -> None:
        if self.name is not None:
            self.value.append(data)
