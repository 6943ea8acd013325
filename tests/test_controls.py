"""Form controls: the package stays valid, LibreOffice and Gnumeric read them, and each element
is written as Excel writes it.

The workbook here is a small stand-in for the real one, as workbook.py has XlsxWriter write it:
two sheets, each with a chart (the drawing part the DrawingML copies go into), a formula on a
linked cell, five scroll bars and, on sheet 1, an Animation button written by controls like the
scroll bars. The LibreOffice and Gnumeric tests fail, never skip, when a program is missing.
"""

from __future__ import annotations

import gzip
import io
import json
import posixpath
import re
import subprocess
import zipfile
from pathlib import Path
from xml.etree import ElementTree as ET

import openpyxl
import pytest
import xlsxwriter
from opc_check import check_package
from spreadsheets import require_programs, uno_python

from xlbuild.build.controls import Button, ScrollBar, add_controls, elements, splice
from xlbuild.build.controls import parts as package_parts
from xlbuild.build.controls.grid import Grid
from xlbuild.build.controls.model import Placed
from xlbuild.build.controls.xmlwriter import escape, written

HERE = Path(__file__).resolve().parent
V, O, X = ("{urn:schemas-microsoft-com:vml}", "{urn:schemas-microsoft-com:office:office}",  # noqa: E741
           "{urn:schemas-microsoft-com:office:excel}")
MAIN = "{http://schemas.openxmlformats.org/spreadsheetml/2006/main}"
R = "{http://schemas.openxmlformats.org/officeDocument/2006/relationships}"
XDR = "{http://schemas.openxmlformats.org/drawingml/2006/spreadsheetDrawing}"
CTRL_PROP = "http://schemas.openxmlformats.org/officeDocument/2006/relationships/ctrlProp"

BARS = [
    ScrollBar("MassSpring", "D4:G4", "T4", min=1, max=200, inc=1, page=10, value=51, name="Mass"),
    ScrollBar("MassSpring", "D5:G5", "T5", min=0, max=100, inc=2, page=5, value=23, name="Damping"),
    ScrollBar("MassSpring", "H4:H8", "T6", min=0, max=500, inc=5, page=50, value=25,
              horizontal=False, name="Stiffness"),
    ScrollBar("TimeState", "A2:D2", "T2", max=360, inc=3, page=15, value=30, name="Theta v"),
    ScrollBar("TimeState", "A4:D4", "T3", max=360, value=0),  # unnamed: "Scroll Bar 2"
]
BUTTON = Button("MassSpring", "I2", "Animation", "Animation", 64, 20, "Animation button")
CONTROLS = [*BARS[:3], BUTTON, *BARS[3:]]


def xlsxwriter_book(button: bool = False, comments: bool = False, table: bool = False,
                    charts: tuple[str, ...] = ("MassSpring", "TimeState")) -> bytes:
    """Two sheets; a title in A1, C4 = T4/10 on MassSpring, F2 = T2*3 on TimeState; cached
    values match; a chart on each sheet in `charts`. `button`: XlsxWriter's own (VML-only) button, the Excel
    2007 form Gnumeric is compared on; `comments`: a comment on MassSpring (VML too); `table`:
    a table on MassSpring (its <tableParts> comes last in the sheet)."""
    buf = io.BytesIO()
    wb = xlsxwriter.Workbook(buf, {"in_memory": True})
    ms, ts = wb.add_worksheet("MassSpring"), wb.add_worksheet("TimeState")
    ms.write("A1", "Mass spring")  # a title: Gnumeric's CSV starts at A1
    for row, value in ((4, 51), (5, 23), (6, 25)):
        ms.write(f"T{row}", value)
    ms.write_formula("C4", "=T4/10", None, 5.1)
    ms.set_column("D:D", 12)
    ts.write("T2", 30)
    ts.write("T3", 0)
    ts.write_formula("F2", "=T2*3", None, 90)
    for sheet in (ms, ts):
        if sheet.name in charts:
            chart = wb.add_chart({"type": "scatter"})
            chart.add_series({"categories": f"={sheet.name}!$S$2:$S$6",
                              "values": f"={sheet.name}!$T$2:$T$6"})
            sheet.insert_chart("K10", chart)
    if button:
        ms.insert_button("I2", {"macro": "Animation", "caption": "Animation"})
    if comments:
        ms.write_comment("A1", "Mass in kg")
    if table:
        ms.add_table("A20:B22")
    wb.close()
    return buf.getvalue()


@pytest.fixture(scope="module")
def book(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("controls") / "controls.xlsx"
    path.write_bytes(add_controls(xlsxwriter_book(), CONTROLS))
    return path


def parts_of(data: bytes) -> dict[str, bytes]:
    with zipfile.ZipFile(io.BytesIO(data)) as z:
        return {i.filename: z.read(i) for i in z.infolist()}


# -- the package --------------------------------------------------------------------------------
def test_package_is_well_formed(book):
    """Every XML part parses, every relationship target exists, every part has a content type."""
    check_package(book)


def test_openpyxl_still_loads_it(book):
    wb = openpyxl.load_workbook(book)
    assert wb.sheetnames == ["MassSpring", "TimeState"]
    assert wb["MassSpring"]["C4"].value == "=T4/10"
    assert wb["TimeState"]["T2"].value == 30


def test_same_input_gives_the_same_bytes():
    first = add_controls(xlsxwriter_book(), CONTROLS)
    assert add_controls(xlsxwriter_book(), CONTROLS) == first
    with zipfile.ZipFile(io.BytesIO(first)) as z, \
            zipfile.ZipFile(io.BytesIO(xlsxwriter_book())) as src:
        names = z.namelist()
        assert names[:len(src.namelist())] == src.namelist()  # input order kept, new parts after
        assert names[len(src.namelist()):] == [
            "xl/drawings/vmlDrawing1.vml", *(f"xl/ctrlProps/ctrlProp{i}.xml" for i in range(1, 5)),
            "xl/drawings/vmlDrawing2.vml", "xl/ctrlProps/ctrlProp5.xml", "xl/ctrlProps/ctrlProp6.xml"]
        assert {i.date_time for i in z.infolist()} == {(1980, 1, 1, 0, 0, 0)}
        assert {i.compress_type for i in z.infolist()} == {zipfile.ZIP_DEFLATED}


def test_one_legacy_drawing_per_sheet_with_the_button_and_bars(book):
    parts = parts_of(book.read_bytes())
    for sheet, vml, kinds in (("sheet1", "vmlDrawing1", ["Scroll", "Scroll", "Scroll", "Button"]),
                              ("sheet2", "vmlDrawing2", ["Scroll", "Scroll"])):
        assert parts[f"xl/worksheets/{sheet}.xml"].count(b"<legacyDrawing ") == 1
        root = ET.fromstring(parts[f"xl/drawings/{vml}.vml"])
        assert [cd.get("ObjectType") for cd in root.iter(X + "ClientData")] == kinds
        shapetypes = [t.get("id") for t in root.iter(V + "shapetype")]
        assert shapetypes.count("_x0000_t201") == 1
    assert not any(n.startswith("xl/drawings/vmlDrawing3") for n in parts)


def shape_ids(vml: bytes) -> list[int]:
    return [int(m) for m in re.findall(rb'(?:o:spid|\bid)="_x0000_s(\d+)"', vml)]


def test_shape_ids_are_unique_and_inside_each_parts_idmap_block(book):
    parts = parts_of(book.read_bytes())
    seen = []
    for name in ("xl/drawings/vmlDrawing1.vml", "xl/drawings/vmlDrawing2.vml"):
        block = int(re.search(rb'<o:idmap v:ext="edit" data="(\d+)"', parts[name]).group(1))
        ids = shape_ids(parts[name])
        assert all(block * 1024 < i <= (block + 1) * 1024 for i in ids), (name, ids)
        seen += ids
    assert len(seen) == len(set(seen))


def test_x14_controls_mirror_the_vml(book):
    """Each <control> names the VML shape's id, its ctrlProp repeats the VML's numbers."""
    parts = parts_of(book.read_bytes())
    got = []
    for sheet, vml in (("sheet1", "vmlDrawing1"), ("sheet2", "vmlDrawing2")):
        xml = parts[f"xl/worksheets/{sheet}.xml"].decode()
        root_tag = xml[:xml.index(">", xml.index("<worksheet"))]
        for prefix in ("mc", "x14", "xdr", "r"):
            assert f"xmlns:{prefix}=" in root_tag
        tail = xml[xml.index("</sheetData>"):]
        assert tail.index("<legacyDrawing") < tail.index("<mc:AlternateContent")
        rels_xml = ET.fromstring(parts[f"xl/worksheets/_rels/{sheet}.xml.rels"])
        rels = {r.get("Id"): r for r in rels_xml}
        clients = {}
        for shape in ET.fromstring(parts[f"xl/drawings/{vml}.vml"]).iter(V + "shape"):
            spid = shape.get(O + "spid") or shape.get("id")
            clients[int(spid[len("_x0000_s"):])] = shape.find(X + "ClientData")
        for control in ET.fromstring(xml).iter(MAIN + "control"):
            rel = rels[control.get(R + "id")]
            assert rel.get("Type") == CTRL_PROP
            prop = ET.fromstring(parts[posixpath.normpath("xl/worksheets/" + rel.get("Target"))])
            client = clients[int(control.get("shapeId"))]
            if prop.get("objectType") == "Button":
                assert client.get("ObjectType") == "Button" and prop.get("lockText") == "1"
                assert client.findtext(X + "FmlaMacro") == "[0]!Animation"
                assert control.find(MAIN + "controlPr").get("macro") == "[0]!Animation"
                continue
            assert client.get("ObjectType") == prop.get("objectType") == "Scroll"
            for tag, attr in (("FmlaLink", "fmlaLink"), ("Min", "min"), ("Max", "max"),
                              ("Inc", "inc"), ("Page", "page"), ("Val", "val"), ("Dx", "dx")):
                assert client.findtext(X + tag) == prop.get(attr), tag
            assert (client.findtext(X + "Horiz") == "True") == (prop.get("horiz") == "1")
            anchor = control.find(f"{MAIN}controlPr/{MAIN}anchor")
            x14_anchor = [int(anchor.find(MAIN + end).findtext(XDR + t)) for end in ("from", "to")
                          for t in ("col", "colOff", "row", "rowOff")]
            assert [int(v) for v in client.findtext(X + "Anchor").split(",")] == x14_anchor
            got.append((control.get("name"), prop.get("fmlaLink")))
    assert got == [("Mass", "MassSpring!$T$4"), ("Damping", "MassSpring!$T$5"),
                   ("Stiffness", "MassSpring!$T$6"), ("Theta v", "TimeState!$T$2"),
                   ("Scroll Bar 2", "TimeState!$T$3")]  # its number in the sheet's id block
    types = parts["[Content_Types].xml"].decode()
    for i in range(1, 7):
        assert (f'<Override PartName="/xl/ctrlProps/ctrlProp{i}.xml" '
                'ContentType="application/vnd.ms-excel.controlproperties+xml"/>') in types


def test_legacy_drawing_and_controls_go_in_ct_worksheet_order(tmp_path):
    """<legacyDrawing> after <drawing> (the chart), the controls before <tableParts>, the vml
    Default once; sheets in workbook order, each VML part in its own id block."""
    out = add_controls(xlsxwriter_book(table=True), [ScrollBar("TimeState", "A1:C1", "T1", name="t"),
                                                     ScrollBar("MassSpring", "A1:C1", "T1")])
    path = tmp_path / "table.xlsx"
    path.write_bytes(out)
    check_package(path)
    parts = parts_of(out)
    assert parts["[Content_Types].xml"].decode().count('<Default Extension="vml"') == 1
    tail = parts["xl/worksheets/sheet1.xml"].decode().split("</sheetData>")[1]
    order = re.findall(r"<(drawing|legacyDrawing|mc:AlternateContent|tableParts)\b", tail)
    assert order[:3] == ["drawing", "legacyDrawing", "mc:AlternateContent"]
    assert order[-1] == "tableParts" and order.count("tableParts") == 1
    blocks = [re.search(rb'data="(\d+)"', parts[f"xl/drawings/vmlDrawing{i}.vml"]).group(1)
              for i in (1, 2)]
    assert blocks == [b"1", b"2"]
    assert b"TimeState!$T$1" in parts["xl/drawings/vmlDrawing2.vml"]


@pytest.mark.parametrize("book_args, controls, error", [
    ({}, [ScrollBar("Nope", "A1:B1", "T1")], "no sheet named"),
    ({"comments": True}, BARS, "VML parts already"),  # XlsxWriter's comment VML
    ({"button": True}, BARS, "VML parts already"),  # XlsxWriter's own button
    ({"charts": ("MassSpring",)}, BARS, "no drawing part"),  # TimeState has no chart
    ({}, [BARS[0], ScrollBar("MassSpring", "A9:C9", "T9", name="Mass")], "used twice"),
])
def test_what_the_workbook_never_writes_is_refused(book_args, controls, error):
    with pytest.raises(ValueError, match=error):
        add_controls(xlsxwriter_book(**book_args), controls)


def test_a_second_call_is_refused():
    once = add_controls(xlsxwriter_book(), CONTROLS[:1])
    with pytest.raises(ValueError, match="VML parts already"):
        add_controls(once, CONTROLS[1:])


@pytest.mark.parametrize("kwargs", [
    dict(min=5, max=4, value=5), dict(value=30001, max=30001), dict(inc=0), dict(value=-1),
    dict(value=2.5), dict(anchor="D4:"), dict(link="T4:T5")])
def test_invalid_scroll_bars_are_refused(kwargs):
    args = dict(sheet="MassSpring", anchor="D4:G4", link="T4") | kwargs
    with pytest.raises(ValueError):
        ScrollBar(**args)


# -- each element as Excel writes it ------------------------------------------------------------
# The expected strings are Excel's, from the Excel-saved files quoted in
# ../shared/research/excel-form-controls.md and form-controls.md (§1.1: Excel 16's Control.xlsm;
# fact 1: 62629_target.xlsm), with Excel's line breaks and indentation between elements left
# out. Where controls deliberately differs from the sample, the comment says how.

def test_escaping_is_done_once_for_attributes_and_text():
    assert escape('a & b < c > d "e" \'f\'') == "a &amp; b &lt; c &gt; d &quot;e&quot; 'f'"
    bar = ScrollBar("Sheet1", "A1:C1", "T1", name='"m" & <k>')
    assert ' alt="&quot;m&quot; &amp; &lt;k&gt;"' in written(elements.vml_scroll_bar, placed(bar))


def placed(c, sid=1025, z=1, start=(0, 0, 0, 0), end=(3, 0, 1, 0), box=(0, 0, 192, 20)):
    return Placed(c, sid, z, start, end, box)


SPINNER_LIKE = ScrollBar("Sheet1", "H20:H28", "K22", max=30000, inc=3, page=10, value=18,
                         horizontal=False)
SPINNER_AT = dict(sid=1034, z=8, start=(7, 26, 19, 13), end=(7, 60, 28, 19),
                  box=(474, 393, 34, 186))  # 355.5pt, 294.75pt, 25.5pt, 139.5pt in pixels


def test_vml_scroll_bar_is_excels_spinner_shape():
    """Control.xlsm's Spinner shape, as a (vertical) scroll bar: ObjectType "Scroll" instead of
    "Spin", no alt text (the bar has no name), the link sheet-qualified (fact 5 allows it)."""
    assert written(elements.vml_scroll_bar, placed(SPINNER_LIKE, **SPINNER_AT)) == (
        '<v:shape id="_x0000_s1034" type="#_x0000_t201" style="position:absolute;'
        'margin-left:355.5pt;margin-top:294.75pt;width:25.5pt;height:139.5pt;z-index:8" '
        'strokecolor="windowText [64]" o:insetmode="auto">'
        '<o:lock v:ext="edit" rotation="t" text="t"/>'
        '<x:ClientData ObjectType="Scroll">'
        "<x:Anchor>7, 26, 19, 13, 7, 60, 28, 19</x:Anchor>"
        "<x:FmlaLink>Sheet1!$K$22</x:FmlaLink>"
        "<x:Val>18</x:Val><x:Min>0</x:Min><x:Max>30000</x:Max><x:Inc>3</x:Inc>"
        "<x:Page>10</x:Page><x:Dx>22</x:Dx>"
        "</x:ClientData></v:shape>")


def test_vml_part_with_a_button_is_xlsxwriters_excel_2007_button():
    """XlsxWriter's insert_button VML, which its test suite holds byte for byte to Excel 2007's
    button01.xlsx (form-controls.md §1.2): the whole part, head, shape type and shape."""
    buf = io.BytesIO()
    wb = xlsxwriter.Workbook(buf, {"in_memory": True})
    wb.add_worksheet().insert_button("C2", {"macro": "Button1_Click"})
    wb.close()
    with zipfile.ZipFile(buf) as z:
        excel_2007 = z.read("xl/drawings/vmlDrawing1.vml").decode()
    button = Button("Sheet1", "C2", "Button 1", "Button1_Click")
    ours = written(elements.vml_part, 1, [placed(button, start=(2, 0, 1, 0), end=(3, 0, 2, 0),
                                                 box=(128, 20, 64, 20))])
    assert ours == excel_2007


def test_ctrl_prop_parts_are_excels():
    """Fact 1: a button's ctrlProp is only objectType and lockText; a scroll bar's attributes
    follow Control.xlsm's Spinner (alphabetical after objectType), with the values of the
    quoted Excel scroll bar (form-controls.md §1.3); controls also writes min="0"."""
    head = ('<?xml version="1.0" encoding="UTF-8" standalone="yes"?>\n<formControlPr '
            'xmlns="http://schemas.microsoft.com/office/spreadsheetml/2009/9/main" ')
    button = Button("Sheet1", "C6", "Button 1", "Picture_AO")
    assert written(elements.ctrl_prop, button) == head + 'objectType="Button" lockText="1"/>'
    vertical = ScrollBar("Sheet1", "D2:D10", "D6", min=5, max=95, inc=2, page=10, value=40,
                         horizontal=False)
    assert written(elements.ctrl_prop, vertical) == head + (
        'objectType="Scroll" dx="22" fmlaLink="Sheet1!$D$6" inc="2" max="95" min="5" page="10" '
        'val="40"/>')
    horizontal = ScrollBar("Sheet1", "D2:G2", "D6", max=100, value=0)
    assert written(elements.ctrl_prop, horizontal) == head + (
        'objectType="Scroll" dx="22" fmlaLink="Sheet1!$D$6" horiz="1" inc="1" max="100" min="0" '
        'page="10" val="0"/>')


MC = 'xmlns:mc="http://schemas.openxmlformats.org/markup-compatibility/2006"'


def test_x14_control_is_excels_button_1():
    """Control.xlsm's first <control> (a button, with its macro on <controlPr>, fact 1)."""
    button = Button("Sheet1", "C6", "Button 1", "Button1_Click")
    at = dict(start=(2, 50, 5, 5), end=(3, 53, 6, 5))  # 476250, 47625, 504825 EMU in pixels
    assert written(elements.x14_control, placed(button, **at), "rId4") == (
        f'<mc:AlternateContent {MC}><mc:Choice Requires="x14">'
        '<control shapeId="1025" r:id="rId4" name="Button 1">'
        '<controlPr defaultSize="0" print="0" autoFill="0" autoPict="0" macro="[0]!Button1_Click">'
        '<anchor moveWithCells="1" sizeWithCells="1">'
        "<from><xdr:col>2</xdr:col><xdr:colOff>476250</xdr:colOff><xdr:row>5</xdr:row>"
        "<xdr:rowOff>47625</xdr:rowOff></from>"
        "<to><xdr:col>3</xdr:col><xdr:colOff>504825</xdr:colOff><xdr:row>6</xdr:row>"
        "<xdr:rowOff>47625</xdr:rowOff></to>"
        "</anchor></controlPr></control></mc:Choice></mc:AlternateContent>")


def test_x14_controls_block_and_a_named_control():
    """The outer mc:AlternateContent around <controls> (§1.1) and Control.xlsm's Spinner 10, as
    a scroll bar named "Scroll Bar 10": controls writes a given name both as the name and as
    altText (the sample's altText, "alt Text_x000a_", is its own)."""
    bar = ScrollBar("Sheet1", "H20:H28", "K22", name="Scroll Bar 10", horizontal=False)
    assert written(elements.x14_controls, [(placed(bar, **SPINNER_AT), "rId10")]) == (
        f'<mc:AlternateContent {MC}><mc:Choice Requires="x14"><controls>'
        f'<mc:AlternateContent {MC}><mc:Choice Requires="x14">'
        '<control shapeId="1034" r:id="rId10" name="Scroll Bar 10">'
        '<controlPr defaultSize="0" autoPict="0" altText="Scroll Bar 10">'
        '<anchor moveWithCells="1" sizeWithCells="1">'
        "<from><xdr:col>7</xdr:col><xdr:colOff>247650</xdr:colOff><xdr:row>19</xdr:row>"
        "<xdr:rowOff>123825</xdr:rowOff></from>"
        "<to><xdr:col>7</xdr:col><xdr:colOff>571500</xdr:colOff><xdr:row>28</xdr:row>"
        "<xdr:rowOff>180975</xdr:rowOff></to>"
        "</anchor></controlPr></control></mc:Choice></mc:AlternateContent>"
        "</controls></mc:Choice></mc:AlternateContent>")


def test_drawing_copy_is_excels_spinner_twin():
    """Control.xlsm's hidden DrawingML twin of its Spinner (fact 2), without the
    a16:creationId extension (Excel's own revision id, which controls does not write); the
    name is the scroll bar's default and there is no descr (no name given)."""
    assert written(elements.drawing_copy, placed(SPINNER_LIKE, **SPINNER_AT)) == (
        f'<mc:AlternateContent {MC}><mc:Choice '
        'xmlns:a14="http://schemas.microsoft.com/office/drawing/2010/main" Requires="a14">'
        "<xdr:twoCellAnchor>"
        "<xdr:from><xdr:col>7</xdr:col><xdr:colOff>247650</xdr:colOff><xdr:row>19</xdr:row>"
        "<xdr:rowOff>123825</xdr:rowOff></xdr:from>"
        "<xdr:to><xdr:col>7</xdr:col><xdr:colOff>571500</xdr:colOff><xdr:row>28</xdr:row>"
        "<xdr:rowOff>180975</xdr:rowOff></xdr:to>"
        '<xdr:sp macro="" textlink=""><xdr:nvSpPr>'
        '<xdr:cNvPr id="1034" name="Scroll Bar 10" hidden="1"><a:extLst>'
        '<a:ext uri="{63B3BB69-23CF-44E3-9099-C40C66FF867C}"><a14:compatExt spid="_x0000_s1034"/>'
        "</a:ext></a:extLst></xdr:cNvPr><xdr:cNvSpPr/></xdr:nvSpPr>"
        '<xdr:spPr bwMode="auto"><a:xfrm><a:off x="0" y="0"/><a:ext cx="0" cy="0"/></a:xfrm>'
        '<a:prstGeom prst="rect"><a:avLst/></a:prstGeom><a:noFill/>'
        '<a:ln w="9525"><a:miter lim="800000"/><a:headEnd/><a:tailEnd/></a:ln></xdr:spPr>'
        "</xdr:sp><xdr:clientData/></xdr:twoCellAnchor></mc:Choice><mc:Fallback/>"
        "</mc:AlternateContent>")
    named = ScrollBar("Sheet1", "H20:H28", "K22", name="alt Text", horizontal=False)
    assert ('<xdr:cNvPr id="1034" name="alt Text" descr="alt Text" hidden="1">'
            in written(elements.drawing_copy, placed(named, **SPINNER_AT)))


def test_entries_in_existing_parts_are_excels():
    """Control.xlsm's sheet rels, [Content_Types].xml and sheet tail (§1.1)."""
    sheet = "xl/worksheets/sheet1.xml"
    rels = (("rId3", package_parts.REL_VML, "xl/drawings/vmlDrawing1.vml"),
            ("rId10", package_parts.REL_CTRL_PROP, "xl/ctrlProps/ctrlProp7.xml"))
    assert [written(elements.relationship, rid, typ, package_parts.relative_target(sheet, part))
            for rid, typ, part in rels] == [
        '<Relationship Id="rId3" Type="http://schemas.openxmlformats.org/officeDocument/2006/'
        'relationships/vmlDrawing" Target="../drawings/vmlDrawing1.vml"/>',
        '<Relationship Id="rId10" Type="http://schemas.openxmlformats.org/officeDocument/2006/'
        'relationships/ctrlProp" Target="../ctrlProps/ctrlProp7.xml"/>']
    assert written(elements.content_type_default, "vml", package_parts.CT_VML) == (
        '<Default Extension="vml" ContentType="application/vnd.openxmlformats-officedocument.'
        'vmlDrawing"/>')
    assert written(elements.content_type_override, "xl/ctrlProps/ctrlProp7.xml",
                   package_parts.CT_CTRL_PROP) == (
        '<Override PartName="/xl/ctrlProps/ctrlProp7.xml" '
        'ContentType="application/vnd.ms-excel.controlproperties+xml"/>')
    assert written(elements.legacy_drawing, "rId3") == '<legacyDrawing r:id="rId3"/>'


def test_part_names_and_targets():
    assert package_parts.rels_name("xl/worksheets/sheet1.xml") == "xl/worksheets/_rels/sheet1.xml.rels"
    assert package_parts.rels_name("") == "_rels/.rels"
    assert package_parts.target_part("xl/worksheets/sheet1.xml", "../drawings/drawing1.xml") == \
        "xl/drawings/drawing1.xml"
    assert package_parts.target_part("xl/workbook.xml", "/xl/worksheets/sheet2.xml") == \
        "xl/worksheets/sheet2.xml"
    assert package_parts.next_rid(["rId1", "rId7", "anysvml"]) == 8


def test_places_in_existing_parts_come_from_the_parser():
    """Offsets from expat, whatever the whitespace, comments or '>' in attribute values; the
    grid's attributes read from the elements where CT_Worksheet puts them."""
    data = (b'<?xml version="1.0" encoding="UTF-8"?>\n<worksheet xmlns="urn:x" xmlns:r="urn:r" note="a>b">\n'
            b'<!-- <drawing/> --><sheetFormatPr defaultRowHeight="20"/>'
            b'<cols><col min="2" max="3" width="20"/></cols><sheetData><row r="2" ht="30">'
            b'<c r="A2"><v>1</v></c></row><row r="4" hidden="1"/></sheetData>'
            b'<drawing r:id="rId1"/><tableParts count="1"/></worksheet>')
    sheet = splice.read_worksheet(data)
    assert data[:sheet.head_end + 1].endswith(b'note="a>b">')
    assert [e.local for e in sheet.tail] == ["drawing", "tableParts"]
    assert data[sheet.before({"tableParts", "extLst"}):].startswith(b"<tableParts ")
    assert data[sheet.before({"extLst"}):] == b"</worksheet>"
    assert sheet.child("drawing").attrs == {"r:id": "rId1"}
    assert sheet.rows == [{"r": "2", "ht": "30"}, {"r": "4", "hidden": "1"}]
    grid = Grid(sheet.sheet_format, sheet.cols, sheet.rows)
    assert (grid.x(3), grid.y(4)) == (64 + 140 + 140, 27 + 40 + 27 + 0)
    assert splice.insert(b"abc", [(1, "X"), (0, "Z"), (1, "Y")]) == b"ZaXYbc"
    with pytest.raises(ValueError, match="empty"):
        splice.read_root(b"<Relationships/>")


# -- LibreOffice --------------------------------------------------------------------------------

FORM = "urn:oasis:names:tc:opendocument:xmlns:form:1.0"
# What LibreOffice's ODS export leaves out when a property has its default value.
ODS_DEFAULTS = {"step-size": "1", "page-step-size": "10", "orientation": "horizontal"}


@pytest.fixture(scope="module")
def ods_content(book, tmp_path_factory) -> ET.Element:
    require_programs("soffice")
    out = tmp_path_factory.mktemp("ods")
    subprocess.run(["soffice", f"-env:UserInstallation=file://{out}/profile", "--headless",
                    "--convert-to", "ods", "--outdir", str(out), str(book)],
                   check=True, capture_output=True, timeout=180)
    with zipfile.ZipFile(out / "controls.ods") as z:
        return ET.fromstring(z.read("content.xml"))


def test_libreoffice_imports_every_scroll_bar(ods_content):
    def field(el, name):
        return el.get(f"{{{FORM}}}{name}", ODS_DEFAULTS.get(name))

    bars = {el.get(f"{{{FORM}}}linked-cell"): el
            for el in ods_content.iter(f"{{{FORM}}}value-range")}
    assert list(bars) == [f"{c.sheet}.{c.link}" for c in BARS]  # one per bar, in order
    for c in BARS:
        el = bars[f"{c.sheet}.{c.link}"]
        assert field(el, "control-implementation") == "ooo:com.sun.star.form.component.ScrollBar"
        assert field(el, "linked-cell") == f"{c.sheet}.{c.link}"
        assert (field(el, "min-value"), field(el, "max-value")) == (str(c.min), str(c.max))
        assert (field(el, "step-size"), field(el, "page-step-size")) == (str(c.inc), str(c.page))
        assert field(el, "orientation") == ("horizontal" if c.horizontal else "vertical")
        assert field(el, "value") == str(c.value)


def test_libreoffice_imports_the_button(ods_content):
    buttons = [b.get(f"{{{FORM}}}label") for b in ods_content.iter(f"{{{FORM}}}button")]
    assert buttons == ["Animation"]


def test_moving_a_bar_in_libreoffice_writes_the_linked_cell_and_recalculates(book):
    """Setting the control model's ScrollValue is enough: its OCellValueBinding writes T4."""
    require_programs("soffice")
    cells = ["MassSpring!T4", "MassSpring!C4", "TimeState!T2", "TimeState!F2"]
    cmd = [uno_python(), str(HERE / "support" / "uno_scrollbars.py"), str(book),
           "--set", "MassSpring!T4=80", "--set", "TimeState!T2=90"]
    for cell in cells:
        cmd += ["--cell", cell]
    run = subprocess.run(cmd, capture_output=True, text=True, timeout=180)
    assert run.returncode == 0, run.stderr
    result = json.loads(run.stdout)
    controls = {c["linked_cell"]: c for c in result["controls"]}
    assert list(controls) == [f"{c.sheet}!{c.link}" for c in BARS]
    for c in BARS:
        got = controls[f"{c.sheet}!{c.link}"]
        assert got["binding"] == "com.sun.star.comp.sheet.OCellValueBinding"
        assert got["linked_cell"] == f"{c.sheet}!{c.link}"
        assert (got["min"], got["max"], got["inc"], got["page"], got["value"]) == \
            (c.min, c.max, c.inc, c.page, c.value)
        assert got["orientation"] == ("horizontal" if c.horizontal else "vertical")
    assert result["before"] == {"MassSpring!T4": 51, "MassSpring!C4": 5.1,
                                "TimeState!T2": 30, "TimeState!F2": 90}
    expected = {"MassSpring!T4": 80, "MassSpring!C4": 8, "TimeState!T2": 90, "TimeState!F2": 270}
    assert result["after_set"] == expected  # written and recalculated at once (autocalc)
    assert result["after_recalc"] == expected


# -- Gnumeric -----------------------------------------------------------------------------------

def ssconvert(src: Path, dest: Path) -> str:
    require_programs("ssconvert")
    run = subprocess.run(["ssconvert", str(src), str(dest)], capture_output=True, text=True,
                         timeout=120)
    assert run.returncode == 0, run.stderr
    return run.stderr


def test_gnumeric_converts_without_new_warnings(book, tmp_path):
    """Gnumeric complains about our button's VML as about XlsxWriter's (the same Excel 2007
    form), and about nothing the controls add."""
    plain = tmp_path / "plain.xlsx"
    plain.write_bytes(xlsxwriter_book(button=True))
    baseline = ssconvert(plain, tmp_path / "plain.csv")
    stderr = ssconvert(book, tmp_path / "controls.csv")
    print("ssconvert stderr:\n" + stderr)
    assert sorted(stderr.splitlines()) == sorted(baseline.splitlines())  # shapes' order differs
    assert not re.search(r"(?i)scroll|ctrlProp|control|anchor|legacy", stderr)
    assert (tmp_path / "controls.csv").read_text().splitlines()[3].split(",")[2] == "5.1"

    bare = tmp_path / "bare.xlsx"  # scroll bars only: nothing at all on stderr
    bare.write_bytes(add_controls(xlsxwriter_book(), BARS))
    assert ssconvert(bare, tmp_path / "bare.csv") == ""


def test_gnumeric_reads_every_scroll_bar(book, tmp_path):
    ssconvert(book, tmp_path / "controls.gnumeric")
    xml = gzip.decompress((tmp_path / "controls.gnumeric").read_bytes()).decode()
    bars = re.findall(r"<gnm:SheetWidgetScrollbar\b[^>]*>", xml)
    got = sorted(tuple(re.search(f'{k}="([^"]*)"', b).group(1)
                       for k in ("Input", "Min", "Max", "Inc", "Page", "Value", "Horizontal"))
                 for b in bars)
    want = sorted((f"{c.sheet}!${c.link[0]}${c.link[1:]}", str(c.min), str(c.max), str(c.inc),
                   str(c.page), str(c.value), "1" if c.horizontal else "0") for c in BARS)
    assert got == want
