"""The packaging fast paths give the bytes the slow ones gave.

controls.add_controls writes every entry as zipfile's writestr does with one fixed header, which
for XlsxWriter's parts gives the bytes XlsxWriter wrote; writer.Worksheet remembers
XlsxWriter's stored text of plain formulas. Both must be invisible in the output.
"""

from __future__ import annotations

import io
import zipfile

import pytest
import xlsxwriter
import xlsxwriter.worksheet

from xlbuild.build import controls, writer
from xlbuild.build.controls import ScrollBar, add_controls

BAR = ScrollBar("Sheet1", "D4:G4", "T4", max=200, value=51, name="Mass")


def small_book(compression: int = zipfile.ZIP_DEFLATED, extra: dict[str, bytes] | None = None) -> bytes:
    """One sheet with a formula, a chart (a part add_controls leaves alone), optionally
    re-zipped with `compression` and `extra` parts appended."""
    buf = io.BytesIO()
    wb = xlsxwriter.Workbook(buf, {"in_memory": True})
    ws = wb.add_worksheet()
    ws.write("T4", 51)
    ws.write_formula("C4", "=T4/10", None, 5.1)
    chart = wb.add_chart({"type": "line"})
    chart.add_series({"values": "=Sheet1!$T$4:$T$6"})
    ws.insert_chart("A8", chart)
    wb.close()
    data = buf.getvalue()
    if compression == zipfile.ZIP_DEFLATED and not extra:
        return data
    out = io.BytesIO()
    with zipfile.ZipFile(io.BytesIO(data)) as zin, zipfile.ZipFile(out, "w") as zout:
        for info in zin.infolist():
            zout.writestr(zipfile.ZipInfo(info.filename, info.date_time), zin.read(info), compression)
        for name, part in (extra or {}).items():
            zout.writestr(zipfile.ZipInfo(name, controls.ZIP_DATE), part, compression)
    return out.getvalue()


def rezipped(data: bytes) -> bytes:
    """Every part inflated and deflated again by zipfile, with the fixed date and create_system 0."""
    out = io.BytesIO()
    with zipfile.ZipFile(io.BytesIO(data)) as zin, zipfile.ZipFile(out, "w", zipfile.ZIP_DEFLATED) as zout:
        for src in zin.infolist():
            info = zipfile.ZipInfo(src.filename, controls.ZIP_DATE)
            info.compress_type = zipfile.ZIP_DEFLATED
            info.create_system = 0
            zout.writestr(info, zin.read(src))
    return out.getvalue()


def test_zip_is_zipfiles_and_keeps_xlsxwriters_compressed_bytes():
    src = small_book()
    out = add_controls(src, [BAR])
    assert out == rezipped(out)  # headers, central directory, end record: zipfile's own form
    with zipfile.ZipFile(io.BytesIO(out)) as z, zipfile.ZipFile(io.BytesIO(src)) as s:
        assert z.testzip() is None
        assert {(i.date_time, i.create_system, i.compress_type) for i in z.infolist()} == {
            (controls.ZIP_DATE, 0, zipfile.ZIP_DEFLATED)}
        changed = {"[Content_Types].xml", "xl/worksheets/sheet1.xml", "xl/drawings/drawing1.xml",
                   "xl/worksheets/_rels/sheet1.xml.rels"}
        kept = [i.filename for i in s.infolist() if i.filename not in changed]
        assert "xl/charts/chart1.xml" in kept
        for name in kept:  # XlsxWriter deflates as zipfile does: the same compressed bytes
            assert (z.getinfo(name).CRC, z.getinfo(name).compress_size) == (
                s.getinfo(name).CRC, s.getinfo(name).compress_size), name


@pytest.mark.parametrize("compression", [zipfile.ZIP_STORED, zipfile.ZIP_BZIP2])
def test_entries_not_deflated_are_deflated(compression):
    src = small_book(compression, {"customXml/note é.xml": b"<note>\xc3\xa9</note>"})
    out = add_controls(src, [BAR])
    assert out == rezipped(out) == add_controls(small_book(compression, {
        "customXml/note é.xml": b"<note>\xc3\xa9</note>"}), [BAR])
    with zipfile.ZipFile(io.BytesIO(out)) as z, zipfile.ZipFile(io.BytesIO(src)) as s:
        assert z.namelist()[:len(s.namelist())] == s.namelist()
        assert z.getinfo("customXml/note é.xml").flag_bits & 0x800  # a UTF-8 name
        assert z.read("customXml/note é.xml") == s.read("customXml/note é.xml")
        assert z.read("xl/charts/chart1.xml") == s.read("xl/charts/chart1.xml")


FORMULAS = ["=T4/10", "=SUM(A1:A3)", "=STDEV.S(A1:A3)", "=_xlfn.STDEV.S(A1:A3)",
            "=UNIQUE(A1:A3)", "=SUM(A1:.A10)", "{=SUM(A1:A2*B1:B2)}", '="a&b<c"&T4']


def sheet_xml(cls, future: bool) -> bytes:
    buf = io.BytesIO()
    wb = xlsxwriter.Workbook(buf, {"in_memory": True, "use_future_functions": future})
    ws = wb.add_worksheet(worksheet_class=cls)
    for row, formula in enumerate(FORMULAS * 2):
        ws.write_formula(row, 2, formula, None, row)
    wb.close()
    with zipfile.ZipFile(buf) as z:
        return z.read("xl/worksheets/sheet1.xml")


class _Numbers(writer.Worksheet):
    """writer.Worksheet without its formula memo (XlsxWriter's own _write_formula)."""

    _write_formula = xlsxwriter.worksheet.Worksheet._write_formula


@pytest.mark.parametrize("future", [False, True])
def test_formula_memo_writes_xlsxwriters_text(future):
    plain = sheet_xml(_Numbers, future)
    assert sheet_xml(writer.Worksheet, future) == plain
    assert sheet_xml(writer.Worksheet, future) == plain  # now from the memo
    stored = writer.Worksheet._stored
    assert ("=STDEV.S(A1:A3)", future) in stored
    assert not any(f in ("=UNIQUE(A1:A3)", "=SUM(A1:.A10)", "{=SUM(A1:A2*B1:B2)}")
                   for f, _ in stored)  # dynamic-array and {...} formulas: XlsxWriter's each time
