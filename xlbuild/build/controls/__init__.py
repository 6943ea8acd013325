"""Excel form controls (scroll bars and buttons), added to a package XlsxWriter has written.

XlsxWriter cannot write scroll bars, so :func:`add_controls` post-processes the zip. Each
:class:`ScrollBar` or :class:`Button` becomes, from the one description, what Excel 2010+ saves
(../shared/research/excel-form-controls.md, facts from 13 Excel-saved files):

* a VML shape (``ObjectType="Scroll"`` or ``"Button"``, id ``_x0000_sNNNN``) in the sheet's
  legacy drawing: the Excel 2007 form, and the only one LibreOffice and Gnumeric read; a
  control's macro is its ``<x:FmlaMacro>[0]!Name``;
* an ``xl/ctrlProps/ctrlPropN.xml`` part plus a ``<control>`` entry in the sheet, inside
  ``mc:AlternateContent Requires="x14"``; the macro goes on ``<controlPr macro="[0]!Name">``,
  never in the ctrlProp part, whose schema (CT_FormControlPr) has no such attribute;
* a hidden DrawingML copy in the sheet's drawing part, beside the charts
  (``<a14:compatExt spid="_x0000_sNNNN"/>`` inside ``mc:AlternateContent Requires="a14"``).

So a sheet never mixes the Excel 2007 and 2010 styles: every control on it has all three.
``x14=False`` writes the VML alone, the Excel 2007 storage (no ctrlProps, no copies).

Linked cells are written sheet-qualified (``MassSpring!$T$4``, quoted only when the name
needs it) in both parts: LibreOffice resolves an unqualified link against the *first* sheet,
and Excel accepts qualified links. ``<x:Horiz>True</x:Horiz>``, not Excel's empty form, which
Gnumeric reads as vertical; both are schema-valid.
"""

from __future__ import annotations

import io
import posixpath
import re
import zipfile
from dataclasses import dataclass
from xml.etree import ElementTree as ET
from xml.sax.saxutils import escape

from ...core import address

__all__ = ["Button", "ScrollBar", "add_controls"]

NS_MAIN = "http://schemas.openxmlformats.org/spreadsheetml/2006/main"
NS_R = "http://schemas.openxmlformats.org/officeDocument/2006/relationships"
NS_PKG_RELS = "http://schemas.openxmlformats.org/package/2006/relationships"
NS_MC = "http://schemas.openxmlformats.org/markup-compatibility/2006"
NS_X14 = "http://schemas.microsoft.com/office/spreadsheetml/2009/9/main"
NS_XDR = "http://schemas.openxmlformats.org/drawingml/2006/spreadsheetDrawing"
NS_V = "urn:schemas-microsoft-com:vml"
NS_O = "urn:schemas-microsoft-com:office:office"
NS_X = "urn:schemas-microsoft-com:office:excel"
NS_A = "http://schemas.openxmlformats.org/drawingml/2006/main"
NS_A14 = "http://schemas.microsoft.com/office/drawing/2010/main"
COMPAT_EXT = "{63B3BB69-23CF-44E3-9099-C40C66FF867C}"  # the a:ext that holds a14:compatExt

REL_OFFICE_DOC = NS_R + "/officeDocument"
REL_VML = NS_R + "/vmlDrawing"
REL_CTRL_PROP = NS_R + "/ctrlProp"
REL_DRAWING = NS_R + "/drawing"
CT_DRAWING = "application/vnd.openxmlformats-officedocument.drawing+xml"
CT_VML = "application/vnd.openxmlformats-officedocument.vmlDrawing"
CT_CTRL_PROP = "application/vnd.ms-excel.controlproperties+xml"

ZIP_DATE = (1980, 1, 1, 0, 0, 0)  # as XlsxWriter's in-memory mode
VALUE_LIMIT = 30000  # Excel's range for Min/Max/Val/Inc/Page
DX = 22  # scroll bar arrow width in px, Excel's default
EMU_PER_PX = 9525  # at 96 dpi

_SHAPE_ID = re.compile(r"^_x0000_s([0-9]+)$")
# A start, end or empty tag, with quoted attribute values (which may contain '>').
_TAG = re.compile(r"""<(/?)([A-Za-z_][\w.:-]*)"""
                  r"""((?:\s+[^\s=/>]+\s*=\s*(?:"[^"]*"|'[^']*'))*)\s*(/?)>""")

# CT_Worksheet children that must come after <drawing>, after <legacyDrawing>, after <controls>.
_AFTER_DRAWING = {"legacyDrawing", "legacyDrawingHF", "drawingHF", "picture", "oleObjects",
                  "controls", "webPublishItems", "tableParts", "extLst", "AlternateContent"}
_AFTER_LEGACY = _AFTER_DRAWING - {"legacyDrawing"}
_AFTER_CONTROLS = {"webPublishItems", "tableParts", "extLst"}

SHAPETYPE_201 = (
    '<v:shapetype id="_x0000_t201" coordsize="21600,21600" o:spt="201" '
    'path="m,l,21600r21600,l21600,xe"><v:stroke joinstyle="miter"/>'
    '<v:path shadowok="f" o:extrusionok="f" strokeok="f" fillok="f" o:connecttype="rect"/>'
    '<o:lock v:ext="edit" shapetype="t"/></v:shapetype>'
)


@dataclass(frozen=True)
class ScrollBar:
    """One form-control scroll bar: where it sits, which cell it drives, its range and steps.

    ``anchor`` is the cell range the bar covers ("D4:G4"); ``link`` a cell on the same sheet
    ("T4"). Excel allows integers 0..30000 only: scale in a formula (``=T4/10``). LibreOffice
    picks the orientation from the shape (wider than tall = horizontal), so give a horizontal
    bar a wide anchor.
    """

    sheet: str
    anchor: str
    link: str
    min: int = 0
    max: int = 100
    inc: int = 1
    page: int = 10
    value: int = 0
    horizontal: bool = True
    name: str = ""
    macro: str = ""       # a macro the bar runs when moved (.xlsm), e.g. "ResetAnimation"

    def __post_init__(self) -> None:
        _cells(self.anchor)
        if not address.is_cell(self.link.upper()):
            raise ValueError(f"link must be one cell (column letters, row number), got {self.link!r}")
        for field in ("min", "max", "inc", "page", "value"):
            v = getattr(self, field)
            if not isinstance(v, int) or isinstance(v, bool) or not 0 <= v <= VALUE_LIMIT:
                raise ValueError(f"{field}={v!r}: must be an int in 0..{VALUE_LIMIT}")
        if not self.min <= self.value <= self.max:
            raise ValueError(f"need min <= value <= max, got {self.min}, {self.value}, {self.max}")
        if self.inc < 1 or self.page < 1:
            raise ValueError("inc and page must be >= 1")


@dataclass(frozen=True)
class Button:
    """A form-control command button that runs a macro (.xlsm): its top-left cell, its size in
    pixels, its caption and the macro it runs, e.g. the paper's Animation button."""

    sheet: str
    cell: str
    caption: str
    macro: str
    width: int = 64
    height: int = 20
    name: str = ""

    def __post_init__(self) -> None:
        if not address.is_cell(self.cell.upper()):
            raise ValueError(f"cell must be one cell (column letters, row number), got {self.cell!r}")
        if not self.macro or self.width < 1 or self.height < 1:
            raise ValueError("a button needs a macro and a positive size")


Control = ScrollBar | Button


def add_controls(package: bytes, controls: list[Control], *, x14: bool = True) -> bytes:
    """Return ``package`` (.xlsx/.xlsm bytes) with ``controls`` added; deterministic.

    ``x14=False`` writes the VML only (Excel 2007 storage), without ctrlProps, <controls> and
    the DrawingML copies. Only the parts read are inflated, only the parts changed or added are
    deflated again; every other entry is copied with its compressed bytes (:func:`_write_zip`).
    """
    parts = _read_zip(package)
    sheets = _sheet_parts(parts)
    for c in controls:
        if c.sheet not in sheets:
            raise ValueError(f"no sheet named {c.sheet!r}; sheets: {list(sheets)}")
    blocks = {b for name in parts if name.endswith(".vml")
              for b in _idmap_blocks(_parse_vml(parts[name]))}
    for sheet, part in sheets.items():  # workbook order: new parts get a fixed order
        mine = [c for c in controls if c.sheet == sheet]
        if mine:
            _add_to_sheet(parts, part, mine, blocks, x14)
    return _write_zip(parts)  # input order, then new parts as created


# -- one sheet ----------------------------------------------------------------------------------

@dataclass(frozen=True)
class _Placed:
    """A control with its shape id and its anchor: (col, px, row, px) of both corners."""

    control: Control
    sid: int
    start: tuple[int, int, int, int]
    end: tuple[int, int, int, int]

    @property
    def name(self) -> str:
        kind = "Button" if isinstance(self.control, Button) else "Scroll Bar"
        return self.control.name or f"{kind} {(self.sid - 1) % 1024 + 1}"


def _anchor(c: Control, grid) -> tuple[tuple[int, int, int, int], tuple[int, int, int, int]]:
    """The corners a control covers: a scroll bar its cells, a button its size from its cell."""
    if isinstance(c, ScrollBar):
        (c1, r1), (c2, r2) = _cells(c.anchor)
        return (c1, 0, r1, 0), (c2 + 1, 0, r2 + 1, 0)
    col, row = _cell(c.cell.upper())
    return (col, 0, row, 0), (*grid.col_at(grid.x(col) + c.width),
                              *grid.row_at(grid.y(row) + c.height))


def _add_to_sheet(parts: dict, sheet_part: str, controls: list[Control], blocks: set,
                  x14: bool) -> None:
    """Merge the sheet's controls into its VML (creating it if needed), its x14 block and its
    drawing part."""
    xml = parts[sheet_part].decode("utf-8")
    rels = _rels(parts, sheet_part)
    tail = _tail(xml)
    legacy = next((t for t in tail if t[0] == "legacyDrawing"), None)
    if legacy:
        rid = _attr(xml[legacy[1]:legacy[2]], "r:id")
        vml_part = _resolve(sheet_part, rels[rid][1])
        vml = parts[vml_part].decode("utf-8")
    else:
        vml_part = _new_name(parts, "xl/drawings/vmlDrawing", ".vml")
        block = max(blocks, default=0) + 1
        blocks.add(block)
        vml = (f'<xml xmlns:v="{NS_V}" xmlns:o="{NS_O}" xmlns:x="{NS_X}">'
               f'<o:shapelayout v:ext="edit"><o:idmap v:ext="edit" data="{block}"/>'
               "</o:shapelayout></xml>")
        rid = _add_rel(parts, sheet_part, REL_VML, vml_part)
        at = next((s for name, s, _ in tail if name in _AFTER_LEGACY), xml.rindex("</worksheet>"))
        xml = xml[:at] + f'<legacyDrawing r:id="{rid}"/>' + xml[at:]
    grid = _Grid(xml)
    vml, shape_ids = _merge_vml(vml, controls, grid, blocks)
    parts[vml_part] = vml.encode("utf-8")
    placed = [_Placed(c, sid, *_anchor(c, grid)) for c, sid in zip(controls, shape_ids)]
    if x14:
        xml = _add_x14(parts, sheet_part, xml, placed)
        xml = _add_copies(parts, sheet_part, xml, placed)
    parts[sheet_part] = _declare(xml, {"r": NS_R}).encode("utf-8")
    if not re.search(rb'<Default\s+Extension="vml"', parts["[Content_Types].xml"], re.I):
        _add_content_type(parts, f'<Default Extension="vml" ContentType="{CT_VML}"/>')


def _merge_vml(vml: str, controls: list[Control], grid, blocks: set) -> tuple[str, list[int]]:
    """Append the controls' shapes to a VML part; return it and the new numeric shape ids."""
    root = _parse_vml(vml.encode("utf-8"))
    head = re.search(r"<xml\b[^>]*>", vml).group(0)
    prefixes = dict(re.findall(r'xmlns:(\w+)="([^"]*)"', head))
    if any(prefixes.get(p) != uri for p, uri in (("v", NS_V), ("o", NS_O), ("x", NS_X))):
        vml = _normalise_vml(root)  # e.g. openpyxl's ns0:/ns1: prefixes
    used = {int(m.group(1)) for el in root.iter() for key in ("id", f"{{{NS_O}}}spid")
            if (m := _SHAPE_ID.match(el.get(key, "")))}
    own = _idmap_blocks(root)
    ids = _new_ids(sorted(own), used, len(controls), blocks)
    new_own = sorted(own | {(i - 1) // 1024 for i in ids})
    if not own:
        vml = re.sub(r"(<xml\b[^>]*>)", r'\1<o:shapelayout v:ext="edit"><o:idmap v:ext="edit" '
                     'data="{}"/></o:shapelayout>'.format(",".join(map(str, new_own))), vml, count=1)
    elif new_own != sorted(own):
        vml = re.sub(r'(<o:idmap\b[^>]*\bdata=")[^"]*"', r'\g<1>{}"'.format(",".join(map(str, new_own))),
                     vml, count=1)
    has_type = any(el.get("id") == "_x0000_t201" for el in root.iter(f"{{{NS_V}}}shapetype"))
    z = sum(1 for _ in root.iter(f"{{{NS_V}}}shape"))
    names = set()
    new = [] if has_type else [SHAPETYPE_201]
    for k, (c, sid) in enumerate(zip(controls, ids), start=1):
        if c.name and c.name in names:
            raise ValueError(f"control name {c.name!r} is used twice on sheet {c.sheet!r}")
        names.add(c.name)
        start, end = _anchor(c, grid)
        shape = _vml_button if isinstance(c, Button) else _vml_scroll_bar
        new.append(shape(c, sid, z + k, start, end, grid))
    end = vml.rindex("</xml>")
    return vml[:end] + "".join(new) + vml[end:], ids


def _vml_geometry(sid: int, z: int, start, end, grid, extra_style: str = "") -> tuple[str, str]:
    """The shape's id and CSS position (Excel's ``_x0000_sNNNN``; the readable name lives in
    the x14 <control name>), and its x:Anchor: columns, rows and pixel offsets."""
    left, top = grid.x(start[0]) + start[1], grid.y(start[2]) + start[3]
    width, height = grid.x(end[0]) + end[1] - left, grid.y(end[2]) + end[3] - top
    style = (f"position:absolute;margin-left:{_pt(left)}pt;margin-top:{_pt(top)}pt;"
             f"width:{_pt(width)}pt;height:{_pt(height)}pt;z-index:{z}{extra_style}")
    anchor = ", ".join(str(n) for n in (*start, *end))
    return f'id="_x0000_s{sid}" type="#_x0000_t201" style="{style}"', f"<x:Anchor>{anchor}</x:Anchor>"


def _vml_scroll_bar(c: ScrollBar, sid: int, z: int, start, end, grid) -> str:
    """The VML <v:shape> of one scroll bar (Excel's form, as for its Spinner)."""
    shape, anchor = _vml_geometry(sid, z, start, end, grid)
    alt = f' alt="{_esc(c.name)}"' if c.name else ""
    horiz = "<x:Horiz>True</x:Horiz>" if c.horizontal else ""  # Gnumeric needs "True"
    return (
        f'<v:shape {shape}{alt} strokecolor="windowText [64]" o:insetmode="auto">'
        '<o:lock v:ext="edit" rotation="t" text="t"/><x:ClientData ObjectType="Scroll">'
        f"{anchor}<x:FmlaLink>{_esc(_link(c))}</x:FmlaLink><x:Val>{c.value}</x:Val>"
        f"<x:Min>{c.min}</x:Min><x:Max>{c.max}</x:Max><x:Inc>{c.inc}</x:Inc>"
        f"<x:Page>{c.page}</x:Page>{horiz}<x:Dx>{DX}</x:Dx>{_macro_vml(c)}</x:ClientData></v:shape>"
    )


def _vml_button(c: Button, sid: int, z: int, start, end, grid) -> str:
    """The VML <v:shape> of a command button: Excel 2007's form, caption centred."""
    shape, anchor = _vml_geometry(sid, z, start, end, grid, ";mso-wrap-style:tight")
    alt = f' alt="{_esc(c.name)}"' if c.name else ""
    return (
        f'<v:shape {shape}{alt} o:button="t" fillcolor="buttonFace [67]" '
        'strokecolor="windowText [64]" o:insetmode="auto">'
        '<v:fill color2="buttonFace [67]" o:detectmouseclick="t"/><o:lock v:ext="edit" rotation="t"/>'
        '<v:textbox style="mso-direction-alt:auto" o:singleclick="f"><div style="text-align:center">'
        f'<font face="Calibri" size="220" color="#000000">{_esc(c.caption)}</font></div></v:textbox>'
        f'<x:ClientData ObjectType="Button">{anchor}<x:PrintObject>False</x:PrintObject>'
        f"<x:AutoFill>False</x:AutoFill>{_macro_vml(c)}<x:TextHAlign>Center</x:TextHAlign>"
        "<x:TextVAlign>Center</x:TextVAlign></x:ClientData></v:shape>"
    )


def _macro_vml(c: Control) -> str:
    """The control's assigned macro, as Excel writes it in VML: [0]!Name."""
    return f"<x:FmlaMacro>[0]!{_esc(c.macro)}</x:FmlaMacro>" if c.macro else ""


def _ctrl_prop(c: Control) -> str:
    """The ctrlProp part: the control's type and state, never its macro (CT_FormControlPr)."""
    if isinstance(c, Button):
        body = 'objectType="Button" lockText="1"'
    else:
        horiz = ' horiz="1"' if c.horizontal else ""
        body = (f'objectType="Scroll" dx="{DX}" fmlaLink="{_esc(_link(c))}"{horiz} '
                f'inc="{c.inc}" max="{c.max}" min="{c.min}" page="{c.page}" val="{c.value}"')
    return ('<?xml version="1.0" encoding="UTF-8" standalone="yes"?>\n'
            f'<formControlPr xmlns="{NS_X14}" {body}/>')


def _add_x14(parts: dict, sheet_part: str, xml: str, placed: list[_Placed]) -> str:
    """Write one ctrlProp part per control and its <control> entry in the sheet's x14 block."""
    items = []
    for p in placed:
        c = p.control
        prop = _new_name(parts, "xl/ctrlProps/ctrlProp", ".xml")
        parts[prop] = _ctrl_prop(c).encode("utf-8")
        _add_content_type(parts, f'<Override PartName="/{prop}" ContentType="{CT_CTRL_PROP}"/>')
        rid = _add_rel(parts, sheet_part, REL_CTRL_PROP, prop)
        flags = ' print="0" autoFill="0"' if isinstance(c, Button) else ""
        macro = f' macro="[0]!{_esc(c.macro)}"' if c.macro else ""
        alt = f' altText="{_esc(c.name)}"' if c.name else ""
        items.append(
            f'<mc:AlternateContent xmlns:mc="{NS_MC}"><mc:Choice Requires="x14">'
            f'<control shapeId="{p.sid}" r:id="{rid}" name="{_esc(p.name)}">'
            f'<controlPr defaultSize="0"{flags} autoPict="0"{macro}{alt}>'
            '<anchor moveWithCells="1" sizeWithCells="1">'
            f"<from>{_xdr(*p.start)}</from><to>{_xdr(*p.end)}</to>"
            "</anchor></controlPr></control></mc:Choice></mc:AlternateContent>"
        )
    xml = _declare(xml, {"xdr": NS_XDR, "x14": NS_X14, "mc": NS_MC})
    tail = _tail(xml)
    existing = next((e for name, s, e in tail
                     if name == "AlternateContent" and "<controls>" in xml[s:e]), None)
    if existing is not None:  # a second call: join the block that is already there
        at = xml.rindex("</controls>", 0, existing)
        return xml[:at] + "".join(items) + xml[at:]
    block = (f'<mc:AlternateContent xmlns:mc="{NS_MC}"><mc:Choice Requires="x14"><controls>'
             + "".join(items) + "</controls></mc:Choice></mc:AlternateContent>")
    at = next((s for name, s, _ in tail if name in _AFTER_CONTROLS), xml.rindex("</worksheet>"))
    return xml[:at] + block + xml[at:]


def _add_copies(parts: dict, sheet_part: str, xml: str, placed: list[_Placed]) -> str:
    """Each control's hidden DrawingML copy in the sheet's drawing part (created if the sheet
    has none), as Excel 2010+ writes it; returns the sheet XML, with <drawing> if it was new."""
    tail = _tail(xml)
    drawing = next((t for t in tail if t[0] == "drawing"), None)
    if drawing:
        rid = _attr(xml[drawing[1]:drawing[2]], "r:id")
        part = _resolve(sheet_part, _rels(parts, sheet_part)[rid][1])
    else:
        part = _new_name(parts, "xl/drawings/drawing", ".xml")
        parts[part] = ('<?xml version="1.0" encoding="UTF-8" standalone="yes"?>\n'
                       f'<xdr:wsDr xmlns:xdr="{NS_XDR}" xmlns:a="{NS_A}"></xdr:wsDr>').encode()
        _add_content_type(parts, f'<Override PartName="/{part}" ContentType="{CT_DRAWING}"/>')
        rid = _add_rel(parts, sheet_part, REL_DRAWING, part)
        at = next((s for name, s, _ in tail if name in _AFTER_DRAWING), xml.rindex("</worksheet>"))
        xml = xml[:at] + f'<drawing r:id="{rid}"/>' + xml[at:]
    text = parts[part].decode("utf-8")
    root = re.search(r"<xdr:wsDr\b[^>]*>", text)
    if root is None or f'xmlns:a="{NS_A}"' not in root.group(0):
        raise ValueError(f"{part}: expected <xdr:wsDr> declaring xmlns:a")
    copies = "".join(_copy(p) for p in placed)
    end = text.rindex("</xdr:wsDr>")
    parts[part] = (text[:end] + copies + text[end:]).encode("utf-8")
    return xml


def _copy(p: _Placed) -> str:
    """One control's hidden DrawingML copy: a zero-size rectangle tied to its VML shape."""
    descr = f' descr="{_esc(p.control.name)}"' if p.control.name else ""
    return (
        f'<mc:AlternateContent xmlns:mc="{NS_MC}"><mc:Choice xmlns:a14="{NS_A14}" Requires="a14">'
        f"<xdr:twoCellAnchor><xdr:from>{_xdr(*p.start)}</xdr:from><xdr:to>{_xdr(*p.end)}</xdr:to>"
        '<xdr:sp macro="" textlink=""><xdr:nvSpPr>'
        f'<xdr:cNvPr id="{p.sid}" name="{_esc(p.name)}"{descr} hidden="1"><a:extLst>'
        f'<a:ext uri="{COMPAT_EXT}"><a14:compatExt spid="_x0000_s{p.sid}"/></a:ext>'
        "</a:extLst></xdr:cNvPr><xdr:cNvSpPr/></xdr:nvSpPr>"
        '<xdr:spPr bwMode="auto"><a:xfrm><a:off x="0" y="0"/><a:ext cx="0" cy="0"/></a:xfrm>'
        '<a:prstGeom prst="rect"><a:avLst/></a:prstGeom><a:noFill/>'
        '<a:ln w="9525"><a:miter lim="800000"/><a:headEnd/><a:tailEnd/></a:ln></xdr:spPr>'
        "</xdr:sp><xdr:clientData/></xdr:twoCellAnchor></mc:Choice><mc:Fallback/>"
        "</mc:AlternateContent>"
    )


# -- package plumbing ---------------------------------------------------------------------------

def _read_zip(package: bytes) -> dict[str, bytes]:
    """The package's parts by name, in zip order (a repeated name: the last)."""
    with zipfile.ZipFile(io.BytesIO(package)) as zin:
        return {info.filename: zin.read(info) for info in zin.infolist()}


def _write_zip(parts: dict[str, bytes]) -> bytes:
    """The zip of ``parts``, in their order, each deflated with the same header (``ZIP_DATE``,
    ``create_system`` 0, mode 0600), so the bytes do not depend on the platform or the clock."""
    out = io.BytesIO()
    with zipfile.ZipFile(out, "w") as zout:
        for name, data in parts.items():
            info = zipfile.ZipInfo(name, ZIP_DATE)
            info.compress_type = zipfile.ZIP_DEFLATED
            info.create_system = 0
            info.external_attr = 0o600 << 16
            zout.writestr(info, data)
    return out.getvalue()


def _sheet_parts(parts: dict) -> dict[str, str]:
    """Map sheet name -> worksheet part, in workbook order (via _rels/.rels and workbook rels)."""
    root_rels = _rels(parts, "")
    book = next(_resolve("", t) for typ, t in root_rels.values() if typ == REL_OFFICE_DOC)
    book_rels = _rels(parts, book)
    sheets = ET.fromstring(parts[book]).iter(f"{{{NS_MAIN}}}sheet")
    return {s.get("name"): _resolve(book, book_rels[s.get(f"{{{NS_R}}}id")][1]) for s in sheets}


def _rels_name(part: str) -> str:
    folder, base = posixpath.split(part)
    return posixpath.join(folder, "_rels", base + ".rels")


def _rels(parts: dict, part: str) -> dict[str, tuple[str, str]]:
    """The relationships of ``part`` ("" for the package): Id -> (Type, Target)."""
    data = parts.get(_rels_name(part))
    if data is None:
        return {}
    return {r.get("Id"): (r.get("Type"), r.get("Target"))
            for r in ET.fromstring(data).iter(f"{{{NS_PKG_RELS}}}Relationship")}


def _add_rel(parts: dict, part: str, rel_type: str, target_part: str) -> str:
    """Add a relationship from ``part`` to ``target_part``; return its new, unused rId."""
    name = _rels_name(part)
    ids = set(_rels(parts, part))
    rid = f"rId{1 + max((int(i[3:]) for i in ids if re.fullmatch(r'rId[0-9]+', i)), default=0)}"
    target = posixpath.relpath(target_part, posixpath.dirname(part) or ".")
    rel = f'<Relationship Id="{rid}" Type="{rel_type}" Target="{target}"/>'
    xml = parts.get(name, b'<?xml version="1.0" encoding="UTF-8" standalone="yes"?>\n'
                          b'<Relationships xmlns="%s"></Relationships>' % NS_PKG_RELS.encode())
    xml = xml.decode("utf-8")
    end = xml.rfind("</Relationships>")
    if end < 0:  # <Relationships .../>
        xml = re.sub(r"<Relationships\b([^>]*?)\s*/>", r"<Relationships\1></Relationships>", xml)
        end = xml.rfind("</Relationships>")
    parts[name] = (xml[:end] + rel + xml[end:]).encode("utf-8")
    return rid


def _add_content_type(parts: dict, entry: str) -> None:
    xml = parts["[Content_Types].xml"].decode("utf-8")
    end = xml.rindex("</Types>")
    parts["[Content_Types].xml"] = (xml[:end] + entry + xml[end:]).encode("utf-8")


def _resolve(source: str, target: str) -> str:
    """A relationship target as a part name (zip entry name)."""
    if target.startswith("/"):
        return target[1:]
    return posixpath.normpath(posixpath.join(posixpath.dirname(source), target))


def _new_name(parts: dict, stem: str, ext: str) -> str:
    """``stem<N>ext`` with N one more than the highest such part already present."""
    pat = re.compile(re.escape(stem) + r"(\d+)" + re.escape(ext) + "$")
    n = max((int(m.group(1)) for p in parts if (m := pat.match(p))), default=0)
    return f"{stem}{n + 1}{ext}"


# -- sheet XML ----------------------------------------------------------------------------------

def _tail(xml: str) -> list[tuple[str, int, int]]:
    """Top-level worksheet children after <sheetData>: (local name, start, end) offsets."""
    m = re.search(r"</sheetData>|<sheetData\b[^>]*/>", xml)
    if not m:
        raise ValueError("worksheet has no <sheetData>")
    out, depth, start = [], 0, 0
    for t in _TAG.finditer(xml, m.end(), xml.rindex("</worksheet>")):
        closing, empty = t.group(1), t.group(4)
        if not closing and depth == 0:
            start = t.start()
        depth += 0 if empty else (-1 if closing else 1)
        if depth == 0:
            out.append((t.group(2).split(":")[-1], start, t.end()))
    return out


def _declare(xml: str, prefixes: dict[str, str]) -> str:
    """Declare namespace ``prefixes`` on the <worksheet> root where they are missing."""
    m = re.search(r"<worksheet\b[^>]*>", xml)
    head = m.group(0)
    for prefix, uri in prefixes.items():
        found = re.search(rf'\sxmlns:{prefix}="([^"]*)"', head)
        if found and found.group(1) != uri:
            raise ValueError(f"prefix {prefix!r} is bound to {found.group(1)!r} on <worksheet>")
        if not found:
            head = head[:-1] + f' xmlns:{prefix}="{uri}">'
    return xml[:m.start()] + head + xml[m.end():]


class _Grid:
    """Column widths and row heights in pixels, read from the sheet, for the VML CSS style."""

    def __init__(self, xml: str):
        fmt = re.search(r"<sheetFormatPr\b[^>]*>", xml)
        fmt = fmt.group(0) if fmt else ""
        width = _attr(fmt, "defaultColWidth")
        self.col_px = _col_px(float(width)) if width else 64
        self.row_px = round(float(_attr(fmt, "defaultRowHeight") or 15) * 4 / 3)
        self.cols: dict[int, int] = {}
        for col in re.findall(r"<col\b[^>]*>", xml):
            hidden = _attr(col, "hidden") in ("1", "true")
            px = 0 if hidden else _col_px(float(_attr(col, "width") or 0))
            for i in range(int(_attr(col, "min")) - 1, min(int(_attr(col, "max")), 16384)):
                self.cols[i] = px
        self.rows: dict[int, int] = {}
        for row in re.findall(r"<row\b[^>]*>", xml):
            if _attr(row, "hidden") in ("1", "true"):
                self.rows[int(_attr(row, "r")) - 1] = 0
            elif _attr(row, "ht"):
                self.rows[int(_attr(row, "r")) - 1] = round(float(_attr(row, "ht")) * 4 / 3)

    def x(self, col: int) -> int:
        return sum(self.cols.get(i, self.col_px) for i in range(col))

    def y(self, row: int) -> int:
        return sum(self.rows.get(i, self.row_px) for i in range(row))

    def col_at(self, x: int) -> tuple[int, int]:
        """(column, pixels into it) of the point x pixels from the sheet's left edge."""
        col = 0
        while self.x(col + 1) <= x:
            col += 1
        return col, x - self.x(col)

    def row_at(self, y: int) -> tuple[int, int]:
        """(row, pixels into it) of the point y pixels from the sheet's top edge."""
        row = 0
        while self.y(row + 1) <= y:
            row += 1
        return row, y - self.y(row)


def _col_px(width: float) -> int:
    """Pixels of a stored <col width> (characters of Calibri 11, max digit width 7 px)."""
    return int(((256 * width + int(128 / 7)) / 256) * 7)


# -- VML ----------------------------------------------------------------------------------------

def _parse_vml(data: bytes) -> ET.Element:
    """Parse VML, tolerating the unclosed HTML ``<br>`` Excel's VML writer leaves in text boxes."""
    return ET.fromstring(re.sub(rb"<br\s*>", b"<br/>", data, flags=re.I))


def _idmap_blocks(root: ET.Element) -> set[int]:
    """The 1024-id blocks a VML part owns (``<o:idmap data="1,2">``)."""
    el = root.find(f".//{{{NS_O}}}idmap")
    data = el.get("data", "") if el is not None else ""
    return {int(b) for b in re.split(r"[,\s]+", data) if b}


def _new_ids(own: list[int], used: set[int], count: int, blocks: set) -> list[int]:
    """``count`` shape ids above the part's highest, inside its blocks; claim new blocks if full."""
    floor, ids, own = max(used, default=0), [], list(own)
    if not own:
        own.append(max(blocks, default=0) + 1)
        blocks.add(own[0])
    b = 0
    while len(ids) < count:
        if b == len(own):
            own.append(max(blocks) + 1)
            blocks.add(own[-1])
        lo = own[b] * 1024 + 1
        ids += list(range(max(lo, floor + 1), lo + 1024))[:count - len(ids)]
        b += 1
    return ids


def _normalise_vml(root: ET.Element) -> str:
    """Re-serialise a VML part with Excel's v:/o:/x: prefixes (registers them in ElementTree)."""
    for prefix, uri in (("v", NS_V), ("o", NS_O), ("x", NS_X)):
        ET.register_namespace(prefix, uri)
    return ET.tostring(root, encoding="unicode")


# -- small helpers ------------------------------------------------------------------------------

def _cells(ref: str) -> tuple[tuple[int, int], tuple[int, int]]:
    """'D4:G4' -> ((3, 3), (6, 3)): zero-based (col, row) of the top-left and bottom-right."""
    ends = ref.upper().split(":")
    if len(ends) > 2 or not all(address.is_cell(e) for e in ends):
        raise ValueError(f"anchor must be a cell or a range of two cells, got {ref!r}")
    a, b = (_cell(e) for e in (ends if len(ends) == 2 else ends * 2))
    return (min(a[0], b[0]), min(a[1], b[1])), (max(a[0], b[0]), max(a[1], b[1]))


def _cell(ref: str) -> tuple[int, int]:
    """'D4' -> (3, 3): zero-based (col, row), the order of VML and DrawingML anchors."""
    row, col = address.rc(ref)
    return col, row


def _link(c: ScrollBar) -> str:
    """The linked cell as Excel writes a formula reference: ``MassSpring!$T$4``."""
    col, row = address.split(c.link.upper())
    sheet = c.sheet
    if not re.fullmatch(r"[A-Za-z_][A-Za-z0-9_.]*", sheet) or re.fullmatch(
            r"(?i)[A-Z]{1,3}[0-9]+|R[0-9]*C[0-9]*|R|C|TRUE|FALSE", sheet):
        sheet = "'" + sheet.replace("'", "''") + "'"
    return f"{sheet}!${col}${row}"


def _xdr(col: int, col_px: int, row: int, row_px: int) -> str:
    """A DrawingML cell corner: column and row, offsets in EMU."""
    return (f"<xdr:col>{col}</xdr:col><xdr:colOff>{col_px * EMU_PER_PX}</xdr:colOff>"
            f"<xdr:row>{row}</xdr:row><xdr:rowOff>{row_px * EMU_PER_PX}</xdr:rowOff>")


def _attr(tag: str, name: str) -> str | None:
    m = re.search(rf'\s{re.escape(name)}="([^"]*)"', tag)
    return m.group(1) if m else None


def _esc(text: str) -> str:
    return escape(text, {'"': "&quot;"})


def _pt(px: int) -> str:
    return f"{px * 0.75:.2f}".rstrip("0").rstrip(".")
