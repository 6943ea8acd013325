"""Form controls: the package stays valid, LibreOffice and Gnumeric read them.

The workbook here is a small stand-in for the real one: two sheets, a formula on a linked cell,
a comment on each sheet (existing VML to merge into), five scroll bars and, on sheet 1, an
Animation button written by controls.py like the scroll bars.
"""

from __future__ import annotations

import gzip
import io
import json
import posixpath
import re
import shutil
import subprocess
import zipfile
from pathlib import Path
from xml.etree import ElementTree as ET

import openpyxl
import pytest
import xlsxwriter
from opc_check import check_package

from xlbuild.build.controls import Button, ScrollBar, add_controls

HERE = Path(__file__).resolve().parent
SYSTEM_PYTHON = "/usr/bin/python3"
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
    ScrollBar("TimeState", "A4:D4", "T3", max=360, value=0),  # unnamed: "Scroll Bar 3"
]
BUTTON = Button("MassSpring", "I2", "Animation", "Animation", 64, 20, "Animation button")
CONTROLS = [*BARS[:3], BUTTON, *BARS[3:]]


def xlsxwriter_book(comments: bool = True, button: bool = False) -> bytes:
    """Two sheets; C4 = T4/10 on MassSpring, F2 = T2*3 on TimeState; cached values match.
    `button`: XlsxWriter's own (VML-only) button, the Excel 2007 form Gnumeric is compared on."""
    buf = io.BytesIO()
    wb = xlsxwriter.Workbook(buf, {"in_memory": True})
    ms, ts = wb.add_worksheet("MassSpring"), wb.add_worksheet("TimeState")
    for row, value in ((4, 51), (5, 23), (6, 25)):
        ms.write(f"T{row}", value)
    ms.write_formula("C4", "=T4/10", None, 5.1)
    ms.set_column("D:D", 12)
    ts.write("T2", 30)
    ts.write("T3", 0)
    ts.write_formula("F2", "=T2*3", None, 90)
    if button:
        ms.insert_button("I2", {"macro": "Animation", "caption": "Animation"})
    if comments:
        ms.write_comment("A1", "Mass in kg")
        ts.write_comment("B2", "Rotation angles")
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
            *(f"xl/ctrlProps/ctrlProp{i}.xml" for i in range(1, 5)), "xl/drawings/drawing1.xml",
            "xl/ctrlProps/ctrlProp5.xml", "xl/ctrlProps/ctrlProp6.xml", "xl/drawings/drawing2.xml"]
        assert {i.date_time for i in z.infolist()} == {(1980, 1, 1, 0, 0, 0)}
        assert {i.compress_type for i in z.infolist()} == {zipfile.ZIP_DEFLATED}


def test_one_legacy_drawing_per_sheet_with_comments_button_and_bars(book):
    parts = parts_of(book.read_bytes())
    for sheet, vml, kinds in (
            ("sheet1", "vmlDrawing1", ["Note", "Scroll", "Scroll", "Scroll", "Button"]),
            ("sheet2", "vmlDrawing2", ["Note", "Scroll", "Scroll"])):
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
                   ("Scroll Bar 3", "TimeState!$T$3")]
    types = parts["[Content_Types].xml"].decode()
    for i in range(1, 7):
        assert (f'<Override PartName="/xl/ctrlProps/ctrlProp{i}.xml" '
                'ContentType="application/vnd.ms-excel.controlproperties+xml"/>') in types


def test_a_sheet_without_vml_gets_a_new_part_in_the_right_places(tmp_path):
    """No comments or buttons: the part, rel, <legacyDrawing> and vml Default are created;
    <legacyDrawing> goes after <drawing> (a chart) and the controls before <tableParts>."""
    buf = io.BytesIO()
    wb = xlsxwriter.Workbook(buf, {"in_memory": True})
    ms = wb.add_worksheet("MassSpring")
    wb.add_worksheet("TimeState")
    ms.add_table("A10:B12")
    chart = wb.add_chart({"type": "line"})
    chart.add_series({"values": "=MassSpring!$B$11:$B$12"})
    ms.insert_chart("E10", chart)
    wb.close()
    out = add_controls(buf.getvalue(), [ScrollBar("TimeState", "A1:C1", "T1", name="t"),
                                           ScrollBar("MassSpring", "A1:C1", "T1")])
    path = tmp_path / "fresh.xlsx"
    path.write_bytes(out)
    check_package(path)
    parts = parts_of(out)
    assert '<Default Extension="vml"' in parts["[Content_Types].xml"].decode()
    tail = parts["xl/worksheets/sheet1.xml"].decode().split("</sheetData>")[1]
    order = re.findall(r"<(drawing|legacyDrawing|mc:AlternateContent|tableParts)\b", tail)
    assert order[:3] == ["drawing", "legacyDrawing", "mc:AlternateContent"]
    assert order[-1] == "tableParts" and order.count("tableParts") == 1
    # sheets are handled in workbook order: MassSpring's VML first, each in its own id block
    blocks = [re.search(rb'data="(\d+)"', parts[f"xl/drawings/vmlDrawing{i}.vml"]).group(1)
              for i in (1, 2)]
    assert blocks == [b"1", b"2"]
    assert b"TimeState!$T$1" in parts["xl/drawings/vmlDrawing2.vml"]


def test_adding_twice_joins_the_existing_blocks(tmp_path):
    once = add_controls(xlsxwriter_book(), CONTROLS[:1])
    twice = add_controls(once, CONTROLS[1:])
    path = tmp_path / "twice.xlsx"
    path.write_bytes(twice)
    check_package(path)
    sheet = parts_of(twice)["xl/worksheets/sheet1.xml"].decode()
    assert sheet.count("<controls>") == 1 and sheet.count("<control ") == 4
    assert sheet.count("<legacyDrawing ") == 1 and sheet.count("<drawing ") == 1
    ids = shape_ids(parts_of(twice)["xl/drawings/vmlDrawing1.vml"])
    assert len(ids) == len(set(ids)) == 5  # the comment, three bars and the button
    assert parts_of(twice)["xl/drawings/drawing1.xml"].count(b"a14:compatExt") == 4


@pytest.mark.parametrize("kwargs", [
    dict(min=5, max=4, value=5), dict(value=30001, max=30001), dict(inc=0), dict(value=-1),
    dict(value=2.5), dict(anchor="D4:"), dict(link="T4:T5")])
def test_invalid_scroll_bars_are_refused(kwargs):
    args = dict(sheet="MassSpring", anchor="D4:G4", link="T4") | kwargs
    with pytest.raises(ValueError):
        ScrollBar(**args)


def test_unknown_sheet_is_refused():
    with pytest.raises(ValueError, match="no sheet named"):
        add_controls(xlsxwriter_book(), [ScrollBar("Nope", "A1:B1", "T1")])


# -- LibreOffice --------------------------------------------------------------------------------

needs_soffice = pytest.mark.skipif(shutil.which("soffice") is None,
                                   reason="LibreOffice not installed")
needs_uno = pytest.mark.skipif(shutil.which("soffice") is None or not Path(SYSTEM_PYTHON).exists(),
                               reason="LibreOffice / system Python with python3-uno not installed")
needs_gnumeric = pytest.mark.skipif(shutil.which("ssconvert") is None,
                                    reason="Gnumeric not installed")

FORM = "urn:oasis:names:tc:opendocument:xmlns:form:1.0"
# What LibreOffice's ODS export leaves out when a property has its default value.
ODS_DEFAULTS = {"step-size": "1", "page-step-size": "10", "orientation": "horizontal"}


@pytest.fixture(scope="module")
def ods_content(book, tmp_path_factory) -> ET.Element:
    out = tmp_path_factory.mktemp("ods")
    subprocess.run(["soffice", f"-env:UserInstallation=file://{out}/profile", "--headless",
                    "--convert-to", "ods", "--outdir", str(out), str(book)],
                   check=True, capture_output=True, timeout=180)
    with zipfile.ZipFile(out / "controls.ods") as z:
        return ET.fromstring(z.read("content.xml"))


@needs_soffice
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


@needs_soffice
def test_libreoffice_keeps_the_comments_and_the_button(ods_content):
    office = "{urn:oasis:names:tc:opendocument:xmlns:office:1.0}"
    notes = ["".join(a.itertext()) for a in ods_content.iter(office + "annotation")]
    assert [n[-len(want):] for n, want in zip(notes, ("Mass in kg", "Rotation angles"))] == \
        ["Mass in kg", "Rotation angles"]  # after the annotation's date
    buttons = [b.get(f"{{{FORM}}}label") for b in ods_content.iter(f"{{{FORM}}}button")]
    assert buttons == ["Animation"]


@needs_uno
def test_moving_a_bar_in_libreoffice_writes_the_linked_cell_and_recalculates(book):
    """Setting the control model's ScrollValue is enough: its OCellValueBinding writes T4."""
    cells = ["MassSpring!T4", "MassSpring!C4", "TimeState!T2", "TimeState!F2"]
    cmd = [SYSTEM_PYTHON, str(HERE / "support" / "uno_scrollbars.py"), str(book),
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
    run = subprocess.run(["ssconvert", str(src), str(dest)], capture_output=True, text=True,
                         timeout=120)
    assert run.returncode == 0, run.stderr
    return run.stderr


@needs_gnumeric
def test_gnumeric_converts_without_new_warnings(book, tmp_path):
    """Gnumeric complains about our button's VML as about XlsxWriter's (the same Excel 2007
    form) and the comments', and about nothing the controls add."""
    plain = tmp_path / "plain.xlsx"
    plain.write_bytes(xlsxwriter_book(button=True))
    baseline = ssconvert(plain, tmp_path / "plain.csv")
    stderr = ssconvert(book, tmp_path / "controls.csv")
    print("ssconvert stderr:\n" + stderr)
    assert sorted(stderr.splitlines()) == sorted(baseline.splitlines())  # shapes' order differs
    assert not re.search(r"(?i)scroll|ctrlProp|control|anchor|legacy", stderr)
    assert (tmp_path / "controls.csv").read_text().splitlines()[3].split(",")[2] == "5.1"

    bare = tmp_path / "bare.xlsx"  # scroll bars only: nothing at all on stderr
    bare.write_bytes(add_controls(xlsxwriter_book(comments=False), BARS))
    assert ssconvert(bare, tmp_path / "bare.csv") == ""


@needs_gnumeric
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
