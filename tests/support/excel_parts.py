"""Reading an .xlsx/.xlsm package's sheets, drawings and form controls as Excel stores them,
with zipfile and ElementTree only: every part is found by following relationships (package ->
workbook -> sheet -> its drawing, VML and ctrlProp parts), never by its usual name (ctrlProp
parts by their content type too, to find one no relationship reaches).

- :class:`Book` -- a package's parts by name, each parsed once (:class:`Xml`: the root, and the
  namespaces in scope at each element), its relationships and its sheets;
- :func:`read_sheet` -- one sheet with its VML form controls (:class:`VmlControl`), the x14
  <control> entries (:class:`Entry`), and their hidden DrawingML copies (:class:`Twin`);
- the namespaces, :func:`q` ('{ns}tag') and :func:`short` ('mc:Choice') to name elements.

What a sheet must hold is for the tests to say (tests/test_excel_form.py, test_openxml_audit.py).
"""
from __future__ import annotations

import io
import posixpath
import re
import zipfile
from dataclasses import dataclass, field
from pathlib import Path
from urllib.parse import unquote
from xml.etree import ElementTree as ET

MAIN = "http://schemas.openxmlformats.org/spreadsheetml/2006/main"
R = "http://schemas.openxmlformats.org/officeDocument/2006/relationships"
MC = "http://schemas.openxmlformats.org/markup-compatibility/2006"
X14 = "http://schemas.microsoft.com/office/spreadsheetml/2009/9/main"
XDR = "http://schemas.openxmlformats.org/drawingml/2006/spreadsheetDrawing"
A = "http://schemas.openxmlformats.org/drawingml/2006/main"
A14 = "http://schemas.microsoft.com/office/drawing/2010/main"
PKG_REL = "http://schemas.openxmlformats.org/package/2006/relationships"
CT = "http://schemas.openxmlformats.org/package/2006/content-types"
V, O, X = ("urn:schemas-microsoft-com:vml", "urn:schemas-microsoft-com:office:office",  # noqa: E741
           "urn:schemas-microsoft-com:office:excel")
CTRL_PROP_TYPE = "application/vnd.ms-excel.controlproperties+xml"
PREFIXES = {MC: "mc", XDR: "xdr", A: "a", A14: "a14", X14: "x14", V: "v", O: "o", X: "x"}


def q(ns: str, tag: str) -> str:
    """ElementTree's name of an element or attribute: '{ns}tag'."""
    return f"{{{ns}}}{tag}"


def short(tag: str) -> str:
    """'{MC}Choice' -> 'mc:Choice', as the files spell it."""
    ns, _, local = tag[1:].rpartition("}")
    return f"{PREFIXES[ns]}:{local}" if ns in PREFIXES else local


# VML ObjectTypes of form controls ([MS-OI29500] / ECMA-376 Part 4 §19.1.2.19 ST_ObjectType);
# Note (a comment) and the picture and movie types are not form controls.
FORM_TYPES = {"Button", "Checkbox", "Dialog", "Drop", "Edit", "GBox", "Label", "LineA", "List",
              "Radio", "RectA", "Scroll", "Spin"}
NUMERIC_ID = re.compile(r"_x0000_s([0-9]+)")
"""A VML shape id of Excel's numeric form, _x0000_sN."""


@dataclass
class Xml:
    """A parsed part: its root, and for each element the namespaces in scope there."""

    root: ET.Element
    scope: dict[ET.Element, dict[str, str]]
    parent: dict[ET.Element, ET.Element]


def parse(raw: bytes, vml: bool = False) -> Xml:
    if vml:  # Excel's VML leaves <br> open (HTML heritage); close it as opc_check does
        raw = re.sub(rb"<br\s*>", b"<br/>", raw, flags=re.I)
    scope: dict[ET.Element, dict[str, str]] = {}
    parent: dict[ET.Element, ET.Element] = {}
    stack: list[tuple[ET.Element | None, dict[str, str]]] = [(None, {})]
    pending: dict[str, str] = {}
    root = None
    for event, item in ET.iterparse(io.BytesIO(raw), events=("start-ns", "start", "end")):
        if event == "start-ns":
            pending[item[0]] = item[1]
        elif event == "start":
            above, ns = stack[-1]
            ns = {**ns, **pending} if pending else ns
            pending = {}
            scope[item] = ns
            if above is not None:
                parent[item] = above
            else:
                root = item
            stack.append((item, ns))
        else:
            stack.pop()
    return Xml(root, scope, parent)


class Book:
    """An .xlsx/.xlsm package, its parts by name, read by following relationships."""

    def __init__(self, parts: dict[str, bytes], suffix: str):
        self.parts = parts
        self.suffix = suffix  # '.xlsx', '.xlsm': which macros the package may hold is the tests' to say
        self._xml: dict[str, Xml] = {}

    @classmethod
    def read(cls, path: Path) -> Book:
        with zipfile.ZipFile(path) as z:
            return cls({n: z.read(n) for n in z.namelist()}, path.suffix.lower())

    def xml(self, part: str) -> Xml:
        if part not in self._xml:
            self._xml[part] = parse(self.parts[part], vml=part.lower().endswith(".vml"))
        return self._xml[part]

    def rels(self, part: str) -> dict[str, tuple[str, str]]:
        """Relationship Id -> (type's last segment, target part name) of `part`."""
        folder, name = posixpath.split(part)
        rels_part = posixpath.join(folder, "_rels", name + ".rels")
        if rels_part not in self.parts:
            return {}
        out = {}
        for rel in self.xml(rels_part).root.iter(q(PKG_REL, "Relationship")):
            if rel.get("TargetMode") == "External":
                continue
            target = unquote(rel.get("Target", ""))
            target = (posixpath.normpath(target).lstrip("/") if target.startswith("/")
                      else posixpath.normpath(posixpath.join(folder, target)))
            out[rel.get("Id")] = (rel.get("Type", "").rsplit("/", 1)[-1], target)
        return out

    def sheets(self) -> dict[str, str]:
        """Sheet name -> worksheet part, from the workbook's <sheets>."""
        workbook = next(t for kind, t in self.rels("").values() if kind == "officeDocument")
        rels = self.rels(workbook)
        return {s.get("name"): rels[s.get(q(R, "id"))][1]
                for s in self.xml(workbook).root.iter(q(MAIN, "sheet"))}

    def ctrl_prop_parts(self) -> set[str]:
        """Every part that is a ctrlProp: by relationship from any part, or by content type."""
        found = set()
        for name in self.parts:
            if name.endswith(".rels") and "/_rels/" in "/" + name:
                folder, rels_name = posixpath.split(name)
                source = posixpath.join(posixpath.dirname(folder), rels_name[:-len(".rels")])
                found |= {t for kind, t in self.rels(source).values() if kind == "ctrlProp"}
        types = ET.fromstring(self.parts["[Content_Types].xml"]) \
            if "[Content_Types].xml" in self.parts else ET.Element("none")
        found |= {o.get("PartName", "").lstrip("/") for o in types.iter(q(CT, "Override"))
                  if o.get("ContentType") == CTRL_PROP_TYPE}
        return found


@dataclass
class VmlControl:
    shape: ET.Element
    kind: str  # the x:ClientData ObjectType
    id: str
    spid: str | None
    number: int | None  # N of _x0000_sN, from o:spid or else the id
    anchor: list[int] | None  # LeftCol, px, TopRow, px, RightCol, px, BottomRow, px

    @property
    def client(self) -> ET.Element:
        return self.shape.find(q(X, "ClientData"))

    def cells(self):
        a = self.anchor
        return None if a is None else ((a[0], a[2]), (a[4], a[6]))


@dataclass
class Entry:
    """One <control> of the sheet's x14 <controls> block."""

    control: ET.Element
    shape_id: int | None
    prop_part: str | None  # the ctrlProp part its r:id resolves to, if it does

    def anchor(self):
        """((col, colOff, row, rowOff) of from, of to) of <controlPr><anchor>, or None."""
        return anchor_ends(self.control.find(f"{q(MAIN, 'controlPr')}/{q(MAIN, 'anchor')}"), MAIN)


@dataclass
class Twin:
    """A DrawingML copy of a control: the drawing's top-level element holding a14:compatExt."""

    top: ET.Element  # the child of xdr:wsDr that holds it (Excel: an mc:AlternateContent)
    compat: ET.Element
    cnvpr: ET.Element | None
    number: int | None  # cNvPr id


@dataclass
class Sheet:
    book: Book
    name: str
    part: str
    xml: Xml
    rels: dict[str, tuple[str, str]]
    drawing: str | None = None  # the part <drawing r:id> points to
    vml: str | None = None  # the part <legacyDrawing r:id> points to
    vml_shapes: list[ET.Element] = field(default_factory=list)
    controls: list[VmlControl] = field(default_factory=list)
    blocks: list[ET.Element] = field(default_factory=list)  # worksheet children holding <controls>
    entries: list[Entry] = field(default_factory=list)
    twins: list[Twin] = field(default_factory=list)

    @property
    def root(self) -> ET.Element:
        return self.xml.root

    def entries_for(self, n: int) -> list[Entry]:
        return [e for e in self.entries if e.shape_id == n]

    def twins_for(self, n: int) -> list[Twin]:
        return [t for t in self.twins if t.number == n]

    def ctrl_props(self) -> list[str]:
        return [t for kind, t in self.rels.values() if kind == "ctrlProp"]


def as_int(text: str | None) -> int | None:
    """A whole number written in an attribute or element, None if it is missing or not one."""
    try:
        return int(text.strip())
    except (AttributeError, ValueError):
        return None


def anchor_ends(anchor: ET.Element | None, ns: str):
    """((col, colOff, row, rowOff) of <from>, of <to>) of an anchor whose ends are in namespace
    `ns` (their children in xdr's), or None where one is missing."""
    if anchor is None:
        return None
    ends = []
    for end in ("from", "to"):
        el = anchor.find(q(ns, end))
        if el is None:
            return None
        ends.append(tuple(as_int(el.findtext(q(XDR, t)))
                          for t in ("col", "colOff", "row", "rowOff")))
    return tuple(ends)


def shape_number(text: str | None) -> int | None:
    """N of a VML id _x0000_sN, None for any other id."""
    m = NUMERIC_ID.fullmatch(text or "")
    return int(m.group(1)) if m else None


def read_sheet(book: Book, name: str) -> Sheet:
    """The sheet `name` of the book, with its form controls, x14 entries and DrawingML copies."""
    part = book.sheets()[name]
    sheet = Sheet(book, name, part, book.xml(part), book.rels(part))
    for tag, attr in (("drawing", "drawing"), ("legacyDrawing", "vml")):
        el = sheet.root.find(q(MAIN, tag))
        if el is not None and el.get(q(R, "id")) in sheet.rels:
            setattr(sheet, attr, sheet.rels[el.get(q(R, "id"))][1])
    if sheet.vml in book.parts:
        for shape in book.xml(sheet.vml).root.iter(q(V, "shape")):
            sheet.vml_shapes.append(shape)
            client = shape.find(q(X, "ClientData"))
            kind = client.get("ObjectType") if client is not None else None
            if kind not in FORM_TYPES:
                continue
            spid = shape.get(q(O, "spid"))
            anchor = [as_int(v) for v in (client.findtext(q(X, "Anchor")) or "").split(",")]
            sheet.controls.append(VmlControl(
                shape, kind, shape.get("id", ""), spid,
                shape_number(spid) if spid is not None else shape_number(shape.get("id")),
                anchor if len(anchor) == 8 and None not in anchor else None))
    for child in sheet.root:
        if child.tag == q(MC, "AlternateContent") and child.find(
                f"{q(MC, 'Choice')}/{q(MAIN, 'controls')}") is not None:
            sheet.blocks.append(child)
    for control in sheet.root.iter(q(MAIN, "control")):
        rel = sheet.rels.get(control.get(q(R, "id")))
        sheet.entries.append(Entry(control, as_int(control.get("shapeId")),
                                   rel[1] if rel and rel[0] == "ctrlProp" else None))
    if sheet.drawing in book.parts:
        drawing = book.xml(sheet.drawing)
        for compat in drawing.root.iter(q(A14, "compatExt")):
            top, cnvpr = compat, None
            while drawing.parent.get(top) is not drawing.root and top in drawing.parent:
                top = drawing.parent[top]
                if top.tag == q(XDR, "cNvPr"):
                    cnvpr = top
            sheet.twins.append(Twin(top, compat, cnvpr,
                                    as_int(cnvpr.get("id")) if cnvpr is not None else None))
    return sheet
