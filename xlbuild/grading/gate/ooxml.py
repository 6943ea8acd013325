"""An Office Open XML workbook (.xlsx, .xlsm): its kind from its main part's content type, its
sheets from workbook.xml, its custom properties from docProps/custom.xml. Refused when a part
reaches out of the package (an external link, a data connection, a relationship to an External
target other than a hyperlink, a WEBSERVICE or DDE formula), or a sheet declares or holds more
rows, cells or elements than the limits allow."""
from __future__ import annotations

import posixpath
import re
from dataclasses import dataclass
from urllib.parse import unquote
from xml.parsers import expat

from ...build.controls.parts import rels_name
from .book import EXTERNAL, MAX_FORMULA, Book, check_formula, check_layout
from .container import Container
from .limits import Limits
from .reasons import Refusal, shown
from .xmlparse import attr, feed, local, parse, parser

KINDS = {
    "application/vnd.openxmlformats-officedocument.spreadsheetml.sheet.main+xml": "xlsx",
    "application/vnd.ms-excel.sheet.macroenabled.main+xml": "xlsm",
}
OTHERS = {  # main part content type (lower case) -> what the file is instead
    "application/vnd.openxmlformats-officedocument.wordprocessingml.document.main+xml":
        "not a spreadsheet (a Word document)",
    "application/vnd.ms-word.document.macroenabled.main+xml": "not a spreadsheet (a Word document)",
    "application/vnd.openxmlformats-officedocument.presentationml.presentation.main+xml":
        "not a spreadsheet (a PowerPoint presentation)",
    "application/vnd.ms-excel.sheet.binary.macroenabled.main": "not an .xlsx (a binary .xlsb)",
    "application/vnd.openxmlformats-officedocument.spreadsheetml.template.main+xml":
        "not an .xlsx (an Excel template)",
    "application/vnd.ms-excel.template.macroenabled.main+xml": "not an .xlsx (an Excel template)",
}
CONNECTION = "links to other files (data connection): not opened"
EXTERNAL_PARTS = ("xl/externallinks/", "xl/connections.xml", "xl/querytables/")  # lower case
SPREADSHEETML = ("http://schemas.openxmlformats.org/spreadsheetml/2006/main",
                 "http://purl.oclc.org/ooxml/spreadsheetml/main")  # transitional, strict
_C, _ROW, _F, _DIMENSION, _SHEET, _EXTERNAL_REFERENCE = (
    {f"{ns} {name}" for ns in SPREADSHEETML}
    for name in ("c", "row", "f", "dimension", "sheet", "externalReference"))


@dataclass(frozen=True)
class Relationship:
    """One <Relationship> of a .rels part."""

    type: str  # lower case
    target: str
    external: bool  # TargetMode="External"


@dataclass(frozen=True)
class ContentTypes:
    """[Content_Types].xml: content types (lower case) by extension and by part."""

    defaults: dict[str, str]  # extension (lower case) -> type
    overrides: dict[str, str]  # part name (case-folded, no leading '/') -> type

    def of(self, part: str) -> str:
        extension = posixpath.splitext(part)[1][1:].lower()
        return self.overrides.get(part.casefold()) or self.defaults.get(extension, "")


@dataclass(frozen=True)
class SheetEntry:
    """A <sheet> of workbook.xml: its name and the relationship naming its part."""

    name: str
    rid: str


def inspect(z: Container) -> Book:
    """The workbook's kind, sheets and custom properties, or a Refusal."""
    for name in z.names:
        if name.lower().startswith(EXTERNAL_PARTS):
            raise Refusal(EXTERNAL if name.lower().startswith(EXTERNAL_PARTS[0]) else CONNECTION)
    types = _content_types(z)
    rels = {name: _relationships(z, name) for name in z.names if name.lower().endswith(".rels")}
    for found in rels.values():
        if any(r.type.endswith("/externallink") or r.external and not r.type.endswith("/hyperlink")
               for r in found.values()):
            raise Refusal(EXTERNAL)
    root = rels.get(z.part("_rels/.rels") or "", {})
    main = _related(z, root, "/officedocument")
    if main is None:
        raise Refusal("not a spreadsheet (no main document in the package)")
    ctype = types.of(main)
    kind = KINDS.get(ctype)
    if kind is None:
        raise Refusal(OTHERS.get(ctype, f"not a spreadsheet (a document of type {shown(ctype)})"))
    sheets = _workbook(z, main)
    names = tuple(s.name for s in sheets)
    check_layout(names)
    _read_sheets(z, main, sheets, rels.get(z.part(rels_name(main)) or "", {}))
    custom = _related(z, root, "/custom-properties") or z.part("docProps/custom.xml")
    return Book(kind, names, _custom(z, custom) if custom else {})


def _content_types(z: Container) -> ContentTypes:
    types = ContentTypes({}, {})

    def start(name, attrs):
        ctype = (attr(attrs, "ContentType") or "").lower()
        if local(name) == "Default":
            types.defaults[(attr(attrs, "Extension") or "").lower()] = ctype
        elif local(name) == "Override":
            types.overrides[unquote(attr(attrs, "PartName") or "").lstrip("/").casefold()] = ctype

    part = z.part("[Content_Types].xml")
    if part:
        parse(z, part, start)
    return types


def _relationships(z: Container, name: str) -> dict[str, Relationship]:
    """A .rels part's relationships by id (the first of an id kept)."""
    out: dict[str, Relationship] = {}

    def start(tag, attrs):
        if local(tag) == "Relationship":
            external = (attr(attrs, "TargetMode") or "").lower() == "external"
            found = Relationship((attr(attrs, "Type") or "").lower(), attr(attrs, "Target") or "", external)
            out.setdefault(attr(attrs, "Id") or "", found)

    parse(z, name, start)
    return out


def _related(z: Container, rels: dict[str, Relationship], suffix: str) -> str | None:
    """The entry the first package relationship of a type ending in `suffix` names."""
    return next((_target(z, "", r.target) for r in rels.values() if r.type.endswith(suffix)), None)


def _rel_id(attrs: dict[str, str]) -> str:
    for key, value in attrs.items():
        uri, _, name = key.rpartition(" ")
        if name == "id" and uri.endswith("/relationships"):
            return value
    return ""


def _target(z: Container, folder: str, target: str) -> str | None:
    """The entry a relationship's target names, relative to the source part's folder."""
    path = target[1:] if target.startswith("/") else posixpath.join(folder, target)
    parts: list[str] = []
    for seg in path.split("/"):
        if seg == "..":
            if not parts:
                return None
            parts.pop()
        elif seg not in ("", "."):
            parts.append(seg)
    joined = "/".join(parts)
    return z.part(joined) or z.part(unquote(joined))


def _workbook(z: Container, main: str) -> list[SheetEntry]:
    """workbook.xml's sheets, in order; refused if it references other workbooks."""
    sheets: list[SheetEntry] = []
    external: list[str] = []

    def start(name, attrs):
        if name in _SHEET:
            sheets.append(SheetEntry(attr(attrs, "name") or "", _rel_id(attrs)))
            if len(sheets) > z.limits.sheets:
                raise Refusal(f"too large: over {z.limits.sheets} sheets")
        elif name in _EXTERNAL_REFERENCE:
            external.append(name)

    parse(z, main, start)
    if external:
        raise Refusal(EXTERNAL)
    return sheets


def _read_sheets(z: Container, main: str, sheets: list[SheetEntry], rels: dict[str, Relationship]) -> None:
    """Scan each worksheet's part once (two sheets may name one), chart sheets left be."""
    scan, folder, parsed = _Sheets(z.limits), posixpath.dirname(main), set()
    for sheet in sheets:
        rel = rels.get(sheet.rid)
        if rel is None or not rel.type.endswith("/worksheet"):
            continue
        part = _target(z, folder, rel.target) if rel.target else None
        if part is None:
            raise Refusal(f"damaged: sheet {shown(sheet.name)} has no part")
        if part not in parsed:
            parsed.add(part)
            scan.scan(z, part, sheet.name)


class _Sheets:
    """The worksheets, streamed one by one: each refused when it declares or holds more than
    limits.rows rows, all when they hold more than limits.cells cells or limits.elements
    elements, any when a formula reaches out. Text and end tags are only reported inside <f> (a
    sheet has ~40,000 elements)."""

    def __init__(self, limits: Limits):
        self.rows, self.cells, self.elements = limits.rows, limits.cells, limits.elements  # limits
        self.entry_bytes = limits.entry_bytes
        self.cell_count = self.element_count = 0  # in all the sheets so far
        self.sheet = self.shown = ""
        self.row = 0
        self.formula: list[str] = []
        self.parser: expat.XMLParserType | None = None  # the sheet's being scanned

    def scan(self, z: Container, part: str, sheet: str) -> None:
        self.sheet, self.shown, self.row = sheet, shown(sheet), 0
        self.parser = parser(part)
        self.parser.StartElementHandler = self.start
        feed(z, part, self.parser, self.entry_bytes)

    def start(self, name: str, attrs: dict[str, str]) -> None:
        self.element_count += 1
        if self.element_count > self.elements:
            raise Refusal(f"too large: over {self.elements} XML elements (at sheet {self.shown})")
        if name in _C:
            self.cell_count += 1
            if self.cell_count > self.cells:
                raise Refusal(f"too large: over {self.cells} cells (at sheet {self.shown})")
        elif name in _ROW:
            r = attrs.get("r")
            self._row(_number(r, self.sheet) if r is not None else self.row + 1)
        elif name in _F:
            self.formula.clear()
            self.parser.CharacterDataHandler, self.parser.EndElementHandler = self.text, self.end
        elif name in _DIMENSION:
            self._dimension(attrs.get("ref") or "")

    def _row(self, row: int) -> None:
        self.row = row
        if row > self.rows:
            raise Refusal(f"too large: sheet {self.shown} holds rows to {row} (limit {self.rows})")

    def _dimension(self, ref: str) -> None:
        last = max((_number(r, self.sheet) for r in re.findall(r"[A-Za-z]{0,3}\$?(\d+)", ref)), default=0)
        if last > self.rows:
            raise Refusal(f"too large: sheet {self.shown} declares {last} rows (limit {self.rows})")

    def end(self, name: str) -> None:
        if name in _F:
            check_formula("".join(self.formula), self.sheet)
            self.parser.CharacterDataHandler = self.parser.EndElementHandler = None

    def text(self, data: str) -> None:
        if sum(map(len, self.formula)) < MAX_FORMULA:
            self.formula.append(data)


def _number(text: str, sheet: str) -> int:
    """A row number as written; a huge one as 10**12."""
    if not text.isdigit() or len(text) > 12:
        if text.isdigit():
            return 10 ** 12
        raise Refusal(f"damaged: a bad row number in sheet {shown(sheet)}")
    return int(text)


def _custom(z: Container, part: str) -> dict[str, str]:
    """docProps/custom.xml: each property's name and its value's text (vt:lpwstr, vt:i4, …);
    a name given twice keeps its first value."""
    reader = _Properties()
    parse(z, part, reader.start, reader.end, reader.text)
    return reader.found


class _Properties:
    """<property name=…> at depth 2, its value the text of the elements inside."""

    def __init__(self):
        self.found: dict[str, str] = {}
        self.name: str | None = None
        self.depth = 0
        self.value: list[str] = []

    def start(self, name: str, attrs: dict[str, str]) -> None:
        self.depth += 1
        if local(name) == "property" and self.depth == 2:
            self.name, self.value = attr(attrs, "name") or "", []

    def end(self, name: str) -> None:
        if local(name) == "property" and self.depth == 2 and self.name is not None:
            self.found.setdefault(self.name, "".join(self.value))
            self.name = None
        self.depth -= 1

    def text(self, data: str) -> None:
        if self.name is not None and self.depth >= 3:
            self.value.append(data)
