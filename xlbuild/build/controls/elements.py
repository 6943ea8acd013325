"""One writer per element the controls add, each as Excel 2010+ writes it: the VML part and its
shapes, a ctrlProp part, an x14 <control> and the <controls> block around them, the hidden
DrawingML copy, and the small entries of existing parts (<legacyDrawing>, a relationship, a
content type). Each writes into a :class:`~.xmlwriter.Writer`.

Imports the standard library only (and this package's model and writer).
"""

from __future__ import annotations

from .model import DX, Button, Control, Corner, Placed, ScrollBar, link
from .xmlwriter import Writer

NS_MC = "http://schemas.openxmlformats.org/markup-compatibility/2006"
NS_X14 = "http://schemas.microsoft.com/office/spreadsheetml/2009/9/main"
NS_XDR = "http://schemas.openxmlformats.org/drawingml/2006/spreadsheetDrawing"
NS_V = "urn:schemas-microsoft-com:vml"
NS_O = "urn:schemas-microsoft-com:office:office"
NS_X = "urn:schemas-microsoft-com:office:excel"
NS_A = "http://schemas.openxmlformats.org/drawingml/2006/main"
NS_A14 = "http://schemas.microsoft.com/office/drawing/2010/main"
COMPAT_EXT = "{63B3BB69-23CF-44E3-9099-C40C66FF867C}"  # the a:ext that holds a14:compatExt
EMU_PER_PX = 9525  # at 96 dpi


# -- VML (the Excel 2007 form, and the one LibreOffice and Gnumeric read) ----------------------

def vml_part(w: Writer, block: int, placed: list[Placed]) -> None:
    """A sheet's VML part: its id block (``<o:idmap data>``), the form-control shape type,
    then one shape per control. No XML declaration, as Excel writes it."""
    w.start_tag("xml", [("xmlns:v", NS_V), ("xmlns:o", NS_O), ("xmlns:x", NS_X)])
    w.start_tag("o:shapelayout", [("v:ext", "edit")])
    w.empty_tag("o:idmap", [("v:ext", "edit"), ("data", block)])
    w.end_tag("o:shapelayout")
    shapetype_201(w)
    for p in placed:
        (vml_button if isinstance(p.control, Button) else vml_scroll_bar)(w, p)
    w.end_tag("xml")


def shapetype_201(w: Writer) -> None:
    """``_x0000_t201``, the shape type of every form control (LibreOffice needs it)."""
    w.start_tag("v:shapetype", [("id", "_x0000_t201"), ("coordsize", "21600,21600"),
                                ("o:spt", "201"), ("path", "m,l,21600r21600,l21600,xe")])
    w.empty_tag("v:stroke", [("joinstyle", "miter")])
    w.empty_tag("v:path", [("shadowok", "f"), ("o:extrusionok", "f"), ("strokeok", "f"),
                           ("fillok", "f"), ("o:connecttype", "rect")])
    w.empty_tag("o:lock", [("v:ext", "edit"), ("shapetype", "t")])
    w.end_tag("v:shapetype")


def vml_scroll_bar(w: Writer, p: Placed) -> None:
    """The <v:shape> of one scroll bar (Excel's form, as for its Spinner); ``<x:Horiz>True``,
    not Excel's empty form, which Gnumeric reads as vertical (both are schema-valid)."""
    c = p.control
    assert isinstance(c, ScrollBar)
    w.start_tag("v:shape", [*_shape(p), ("strokecolor", "windowText [64]"),
                            ("o:insetmode", "auto")])
    w.empty_tag("o:lock", [("v:ext", "edit"), ("rotation", "t"), ("text", "t")])
    w.start_tag("x:ClientData", [("ObjectType", "Scroll")])
    _vml_anchor(w, p)
    w.data_element("x:FmlaLink", link(c))
    for tag, value in (("x:Val", c.value), ("x:Min", c.min), ("x:Max", c.max),
                       ("x:Inc", c.inc), ("x:Page", c.page)):
        w.data_element(tag, value)
    if c.horizontal:
        w.data_element("x:Horiz", "True")
    w.data_element("x:Dx", DX)
    _vml_macro(w, c)
    w.end_tag("x:ClientData")
    w.end_tag("v:shape")


def vml_button(w: Writer, p: Placed) -> None:
    """The <v:shape> of a command button: Excel 2007's form, caption centred."""
    c = p.control
    assert isinstance(c, Button)
    w.start_tag("v:shape", [*_shape(p, ";mso-wrap-style:tight"), ("o:button", "t"),
                            ("fillcolor", "buttonFace [67]"), ("strokecolor", "windowText [64]"),
                            ("o:insetmode", "auto")])
    w.empty_tag("v:fill", [("color2", "buttonFace [67]"), ("o:detectmouseclick", "t")])
    w.empty_tag("o:lock", [("v:ext", "edit"), ("rotation", "t")])
    w.start_tag("v:textbox", [("style", "mso-direction-alt:auto"), ("o:singleclick", "f")])
    w.start_tag("div", [("style", "text-align:center")])
    w.data_element("font", c.caption, [("face", "Calibri"), ("size", "220"), ("color", "#000000")])
    w.end_tag("div")
    w.end_tag("v:textbox")
    w.start_tag("x:ClientData", [("ObjectType", "Button")])
    _vml_anchor(w, p)
    w.data_element("x:PrintObject", "False")
    w.data_element("x:AutoFill", "False")
    _vml_macro(w, c)
    w.data_element("x:TextHAlign", "Center")
    w.data_element("x:TextVAlign", "Center")
    w.end_tag("x:ClientData")
    w.end_tag("v:shape")


def _shape(p: Placed, extra_style: str = "") -> list[tuple[str, object]]:
    """The shape's id (Excel's ``_x0000_sNNNN``; the readable name lives in the x14 <control
    name>), type, CSS position and, if named, its alternative text."""
    left, top, width, height = p.box
    style = (f"position:absolute;margin-left:{_pt(left)}pt;margin-top:{_pt(top)}pt;"
             f"width:{_pt(width)}pt;height:{_pt(height)}pt;z-index:{p.z}{extra_style}")
    attrs: list[tuple[str, object]] = [("id", f"_x0000_s{p.sid}"), ("type", "#_x0000_t201"),
                                       ("style", style)]
    return attrs + ([("alt", p.control.name)] if p.control.name else [])


def _vml_anchor(w: Writer, p: Placed) -> None:
    """<x:Anchor>: columns, rows and pixel offsets of both corners."""
    w.data_element("x:Anchor", ", ".join(str(n) for n in (*p.start, *p.end)))


def _vml_macro(w: Writer, c: Control) -> None:
    """The control's assigned macro, as Excel writes it in VML: [0]!Name."""
    if c.macro:
        w.data_element("x:FmlaMacro", f"[0]!{c.macro}")


def _pt(px: int) -> str:
    return f"{px * 0.75:.2f}".rstrip("0").rstrip(".")


# -- x14 (Excel 2010+) --------------------------------------------------------------------------

def ctrl_prop(w: Writer, c: Control) -> None:
    """A ctrlProp part: the control's type and state, never its macro (CT_FormControlPr has no
    such attribute); a scroll bar's attributes in Excel's (alphabetical) order."""
    if isinstance(c, Button):
        attrs: list[tuple[str, object]] = [("objectType", "Button"), ("lockText", "1")]
    else:
        attrs = [("objectType", "Scroll"), ("dx", DX), ("fmlaLink", link(c)),
                 *([("horiz", "1")] if c.horizontal else []), ("inc", c.inc), ("max", c.max),
                 ("min", c.min), ("page", c.page), ("val", c.value)]
    w.declaration()
    w.empty_tag("formControlPr", [("xmlns", NS_X14), *attrs])


def x14_controls(w: Writer, controls: list[tuple[Placed, str]]) -> None:
    """The sheet's <controls> inside ``mc:AlternateContent Requires="x14"``: one <control> per
    (placed control, r:id of its ctrlProp part)."""
    w.start_tag("mc:AlternateContent", [("xmlns:mc", NS_MC)])
    w.start_tag("mc:Choice", [("Requires", "x14")])
    w.start_tag("controls")
    for p, rid in controls:
        x14_control(w, p, rid)
    w.end_tag("controls")
    w.end_tag("mc:Choice")
    w.end_tag("mc:AlternateContent")


def x14_control(w: Writer, p: Placed, rid: str) -> None:
    """One <control>, in its own ``mc:AlternateContent``: the VML shape's id, the ctrlProp
    relationship, the macro on <controlPr>, the anchor in EMU."""
    c = p.control
    flags = [("print", "0"), ("autoFill", "0")] if isinstance(c, Button) else []
    w.start_tag("mc:AlternateContent", [("xmlns:mc", NS_MC)])
    w.start_tag("mc:Choice", [("Requires", "x14")])
    w.start_tag("control", [("shapeId", p.sid), ("r:id", rid), ("name", p.name)])
    w.start_tag("controlPr", [("defaultSize", "0"), *flags, ("autoPict", "0"),
                              *([("macro", f"[0]!{c.macro}")] if c.macro else []),
                              *([("altText", c.name)] if c.name else [])])
    w.start_tag("anchor", [("moveWithCells", "1"), ("sizeWithCells", "1")])
    _corner(w, "from", p.start)
    _corner(w, "to", p.end)
    w.end_tag("anchor")
    w.end_tag("controlPr")
    w.end_tag("control")
    w.end_tag("mc:Choice")
    w.end_tag("mc:AlternateContent")


# -- DrawingML ----------------------------------------------------------------------------------

def drawing_copy(w: Writer, p: Placed) -> None:
    """One control's hidden DrawingML copy: a zero-size rectangle tied to its VML shape
    (``a14:compatExt spid``), inside ``mc:AlternateContent Requires="a14"``."""
    w.start_tag("mc:AlternateContent", [("xmlns:mc", NS_MC)])
    w.start_tag("mc:Choice", [("xmlns:a14", NS_A14), ("Requires", "a14")])
    w.start_tag("xdr:twoCellAnchor")
    _corner(w, "xdr:from", p.start)
    _corner(w, "xdr:to", p.end)
    w.start_tag("xdr:sp", [("macro", ""), ("textlink", "")])
    w.start_tag("xdr:nvSpPr")
    w.start_tag("xdr:cNvPr", [("id", p.sid), ("name", p.name),
                              *([("descr", p.control.name)] if p.control.name else []),
                              ("hidden", "1")])
    w.start_tag("a:extLst")
    w.start_tag("a:ext", [("uri", COMPAT_EXT)])
    w.empty_tag("a14:compatExt", [("spid", f"_x0000_s{p.sid}")])
    w.end_tag("a:ext")
    w.end_tag("a:extLst")
    w.end_tag("xdr:cNvPr")
    w.empty_tag("xdr:cNvSpPr")
    w.end_tag("xdr:nvSpPr")
    _hidden_shape_properties(w)
    w.end_tag("xdr:sp")
    w.empty_tag("xdr:clientData")
    w.end_tag("xdr:twoCellAnchor")
    w.end_tag("mc:Choice")
    w.empty_tag("mc:Fallback")
    w.end_tag("mc:AlternateContent")


def _hidden_shape_properties(w: Writer) -> None:
    """<xdr:spPr> of the copy: zero size, a rectangle, no fill, Excel's default line."""
    w.start_tag("xdr:spPr", [("bwMode", "auto")])
    w.start_tag("a:xfrm")
    w.empty_tag("a:off", [("x", "0"), ("y", "0")])
    w.empty_tag("a:ext", [("cx", "0"), ("cy", "0")])
    w.end_tag("a:xfrm")
    w.start_tag("a:prstGeom", [("prst", "rect")])
    w.empty_tag("a:avLst")
    w.end_tag("a:prstGeom")
    w.empty_tag("a:noFill")
    w.start_tag("a:ln", [("w", "9525")])
    w.empty_tag("a:miter", [("lim", "800000")])
    w.empty_tag("a:headEnd")
    w.empty_tag("a:tailEnd")
    w.end_tag("a:ln")
    w.end_tag("xdr:spPr")


def _corner(w: Writer, tag: str, corner: Corner) -> None:
    """A DrawingML cell corner: column and row, offsets in EMU."""
    col, col_px, row, row_px = corner
    w.start_tag(tag)
    w.data_element("xdr:col", col)
    w.data_element("xdr:colOff", col_px * EMU_PER_PX)
    w.data_element("xdr:row", row)
    w.data_element("xdr:rowOff", row_px * EMU_PER_PX)
    w.end_tag(tag)


# -- entries in the parts XlsxWriter wrote ------------------------------------------------------

def legacy_drawing(w: Writer, rid: str) -> None:
    """The sheet's <legacyDrawing>, naming its VML part."""
    w.empty_tag("legacyDrawing", [("r:id", rid)])


def relationship(w: Writer, rid: str, rel_type: str, target: str) -> None:
    w.empty_tag("Relationship", [("Id", rid), ("Type", rel_type), ("Target", target)])


def content_type_default(w: Writer, extension: str, content_type: str) -> None:
    w.empty_tag("Default", [("Extension", extension), ("ContentType", content_type)])


def content_type_override(w: Writer, part: str, content_type: str) -> None:
    w.empty_tag("Override", [("PartName", "/" + part), ("ContentType", content_type)])

