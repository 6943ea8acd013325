"""The harness that opens workbooks in LibreOffice and Gnumeric works, and fails when it should.

Every workbook here is a tiny one built with XlsxWriter in a temporary folder, with cached values
chosen to be wrong (999 for =A1*2) so that "shows the stored value" and "recalculated" differ.
"""
from __future__ import annotations

import copy
import random
import struct
import subprocess
import threading
import zipfile
import zlib
from pathlib import Path
from types import SimpleNamespace

import pytest
import spreadsheets as ss
import xlsxwriter
from opc_check import check_package
from spreadsheets import (
    GNUMERIC_RELATIVE_PRECISION,
    LO_CSV_ABSOLUTE_PRECISION,
    LO_CSV_RELATIVE_PRECISION,
    RENDER_DIR,
    CellError,
    SpreadsheetProgramError,
    cell,
    count_colour_pixels,
    count_non_white,
    gnumeric_values,
    is_blank,
    libreoffice_values,
    render_png,
    require_programs,
    split_csv,
)

from xlbuild.core.errors import OfficeError
from xlbuild.grading import office
from xlbuild.grading.office import uno_python

SHEETS = ["First", "Second Sheet", "Üñí (3)", "Empty"]
BLUE, ORANGE = (0, 0, 255), (255, 128, 0)


def small_book(path: Path) -> Path:
    """Four sheets: formulas with stale cached values, errors, text/number/boolean look-alikes."""
    wb = xlsxwriter.Workbook(path)
    first, second, third, _ = (wb.add_worksheet(name) for name in SHEETS)
    first.write("A1", 21)
    first.write_formula("B1", "=A1*2", None, 999)  # stale on purpose: the truth is 42
    first.write_formula("C1", "=1/3", wb.add_format({"num_format": "0.00"}), 1 / 3)
    first.write_formula("D1", "=1/0", None, "#DIV/0!")
    first.write_formula("E1", "=NA()", None, "#N/A")
    first.write_formula("F1", "=SQRT(-1)", None, "#NUM!")
    first.write_string("A2", "1")
    first.write_number("B2", 1)
    first.write_boolean("C2", True)
    first.write_formula("D2", '=""', None, "")
    first.write_string("F2", 'a "quoted", two-line\ntext')
    first.write_number("A4", 0.25, wb.add_format({"num_format": "0%"}))
    second.write("A1", "hello")
    second.write_formula("B3", "=First!A1+1", None, 0)  # stale: the truth is 22
    third.write("C4", 3.5)  # nothing in A1:B3, so the address is all that places it
    wb.close()
    return path


def chart_book(path: Path) -> Path:
    """One page: a table and a thick blue straight-line scatter chart, fitted to the page."""
    wb = xlsxwriter.Workbook(path)
    ws = wb.add_worksheet("Chart")
    for i in range(11):
        ws.write_number(i, 0, i)
        ws.write_formula(i, 1, f"=A{i + 1}^2", None, i * i)
    chart = wb.add_chart({"type": "scatter", "subtype": "straight"})
    chart.add_series({"categories": "=Chart!$A$1:$A$11", "values": "=Chart!$B$1:$B$11",
                      "line": {"color": "#0000FF", "width": 3}, "marker": {"type": "none"}})
    chart.set_legend({"none": True})
    ws.insert_chart("D2", chart)
    ws.write_comment("A1", "a comment, drawn with VML")
    ws.insert_button("D20", {"caption": "Press", "macro": "Animate"})
    ws.print_area("A1:L30")
    ws.fit_to_pages(1, 1)
    wb.close()
    return path


@pytest.fixture(scope="module")
def book(tmp_path_factory) -> Path:
    return small_book(tmp_path_factory.mktemp("harness") / "small.xlsx")


@pytest.fixture(scope="module")
def lo_stored(book):
    return libreoffice_values(book, recalc=False)


@pytest.fixture(scope="module")
def lo_recalc(book):
    return libreoffice_values(book, recalc=True)


@pytest.fixture(scope="module")
def gnumeric(book):
    return gnumeric_values(book)


# -- recalculation ---------------------------------------------------------------------------

def test_libreoffice_shows_the_stored_values_unless_told_to_recalculate(lo_stored, lo_recalc):
    assert cell(lo_stored["First"], "B1") == 999
    assert cell(lo_stored["Second Sheet"], "B3") == 0
    assert cell(lo_recalc["First"], "B1") == 42
    assert cell(lo_recalc["Second Sheet"], "B3") == 22


def test_stored_values_read_the_file_itself(book):
    stored = ss.stored_values(book)
    assert list(stored) == SHEETS
    assert [cell(stored["First"], r) for r in ("B1", "A2", "B2", "C2", "D1")] == \
        [999, "1", 1.0, True, "#DIV/0!"]
    assert cell(stored["Second Sheet"], "B3") == 0 and stored["Üñí (3)"][3] == [None, None, 3.5]


def test_gnumeric_recalculates_and_can_show_the_stored_values(book, gnumeric):
    assert cell(gnumeric["First"], "B1") == 42
    assert cell(gnumeric["Second Sheet"], "B3") == 22
    stored = gnumeric_values(book, recalc=False)
    assert cell(stored["First"], "B1") == 999
    assert cell(stored["Second Sheet"], "B3") == 0


# -- shape and types -------------------------------------------------------------------------

@pytest.mark.parametrize("program", ["lo_stored", "lo_recalc", "gnumeric"])
def test_every_sheet_comes_back_by_name_in_order_at_its_address(program, request):
    values = request.getfixturevalue(program)
    assert list(values) == SHEETS
    assert values["Üñí (3)"] == [[None] * 3] * 3 + [[None, None, 3.5]]
    assert values["Empty"] == []
    assert cell(values["Second Sheet"], "A1") == "hello"
    assert cell(values["Second Sheet"], "Z99") is None
    for rows in values.values():
        assert len({len(r) for r in rows}) <= 1  # a rectangle


@pytest.mark.parametrize("program", ["lo_stored", "lo_recalc", "gnumeric"])
def test_an_error_cell_is_an_error_marker(program, request):
    first = request.getfixturevalue(program)["First"]
    for ref, error in [("D1", "#DIV/0!"), ("E1", "#N/A")]:
        assert isinstance(cell(first, ref), CellError) and cell(first, ref) == error
    # LibreOffice's own code for an invalid argument, even as stored: it recomputes cells whose
    # stored value is an error. Gnumeric gives Excel's spelling.
    assert cell(first, "F1") == ("#NUM!" if program == "gnumeric" else "Err:502")


@pytest.mark.parametrize("program", ["lo_recalc", "gnumeric"])
def test_text_numbers_booleans_and_empty_cells_are_told_apart(program, request):
    first = request.getfixturevalue(program)["First"]
    assert [cell(first, r) for r in ("A2", "B2", "C2", "D2", "E2")] == ["1", 1.0, True, "", None]
    assert type(cell(first, "A2")) is str and type(cell(first, "B2")) is float
    assert type(cell(first, "C2")) is bool
    assert cell(first, "F2") == 'a "quoted", two-line\ntext'
    assert cell(first, "A4") == 0.25  # LibreOffice writes "25%"


def test_numbers_come_back_unformatted_at_full_precision(lo_stored, lo_recalc, gnumeric):
    """C1 holds 1/3 formatted "0.00": the CSV must carry 0.333333333333333, not 0.33."""
    for values in (lo_stored, lo_recalc):
        got = cell(values["First"], "C1")
        assert abs(got - 1 / 3) <= LO_CSV_RELATIVE_PRECISION / 3
        assert got != 1 / 3  # 15 significant digits: 0.333333333333333
    assert cell(gnumeric["First"], "C1") == 1 / 3


def test_the_precision_constants_hold_and_are_tight(tmp_path):
    """Numbers over 1e-30..1e30, incl. LibreOffice's plain-decimal range 1e-15..1e-5."""
    rng = random.Random(7)
    numbers = [rng.uniform(1, 10) * 10.0 ** rng.randint(-30, 30) * rng.choice((1, -1))
               for _ in range(400)]
    wb = xlsxwriter.Workbook(tmp_path / "numbers.xlsx")
    ws = wb.add_worksheet("N")
    for i, x in enumerate(numbers):
        ws.write_number(i, 0, x)
    wb.close()
    stored = [float(f"{x:.16G}") for x in numbers]  # what XlsxWriter writes (16 digits)
    lo = [r[0] for r in libreoffice_values(tmp_path / "numbers.xlsx", recalc=False)["N"]]
    gn = [r[0] for r in gnumeric_values(tmp_path / "numbers.xlsx")["N"]]
    for want, got_lo, got_gn in zip(stored, lo, gn):
        assert abs(got_lo - want) <= (LO_CSV_RELATIVE_PRECISION * abs(want)
                                      + LO_CSV_ABSOLUTE_PRECISION)
        assert abs(got_gn - want) <= GNUMERIC_RELATIVE_PRECISION * abs(want)
    worst = max(abs(g - w) / abs(w) for w, g in zip(stored, lo) if not 1e-15 <= abs(w) < 1e-5)
    assert worst > LO_CSV_RELATIVE_PRECISION / 5  # the bound is what LibreOffice really does


# -- failing loudly --------------------------------------------------------------------------

def test_unlisted_output_fails_the_call(book, monkeypatch):
    """soffice always warns about javaldx; without that allow-list entry the call must fail."""
    noise = {k: v for k, v in ss.SOFFICE_NOISE.items() if k != "javaldx"}
    monkeypatch.setattr(ss, "SOFFICE_NOISE", noise)
    with pytest.raises(SpreadsheetProgramError, match="javaldx"):
        libreoffice_values(book, recalc=False)


def test_allow_list_entries_match_whole_lines_only():
    noise = {"javaldx": ss.SOFFICE_NOISE["javaldx"], **ss.SSCONVERT_NOISE}
    harmless = ("Warning: failed to launch javaldx - java may not function correctly\n"
                "Unexpected element 'x:FmlaMacro' in state : \n"
                "\t{catch all)} -> shape -> ClientData\n"
                "Unhandled object of type Note\n")
    assert ss.unexpected_output(harmless, noise) == []
    bad = "Unexpected element 'c' in state : \n\tworksheet -> sheetData -> row\n"
    assert ss.unexpected_output(bad, noise) == bad.splitlines()
    assert ss.unexpected_output("Unhandled object of type Note, and more", noise)


def test_gnumeric_reports_a_damaged_part_that_libreoffice_loads_silently(book, tmp_path):
    damaged = rewrite(book, tmp_path / "damaged.xlsx", {"xl/styles.xml": lambda d: d[:len(d) // 2]})
    with pytest.raises(SpreadsheetProgramError, match="damaged"):
        gnumeric_values(damaged)
    assert cell(libreoffice_values(damaged, recalc=False)["First"], "A1") == 21  # not a word
    with pytest.raises(AssertionError, match="styles.xml: not well-formed"):
        check_package(damaged)


def test_a_missing_csv_fails_the_call(book, monkeypatch):
    monkeypatch.setattr(ss, "sheet_names", lambda path: SHEETS + ["Ghost"])
    with pytest.raises(SpreadsheetProgramError, match="expected one CSV per sheet"):
        libreoffice_values(book, recalc=True)


def test_not_a_workbook_is_refused(tmp_path):
    junk = tmp_path / "junk.xlsx"
    junk.write_text("not a zip")
    with pytest.raises(ValueError, match="not a readable workbook"):
        libreoffice_values(junk, recalc=False)
    with pytest.raises(SpreadsheetProgramError, match="ssconvert failed"):
        gnumeric_values(junk)
    with pytest.raises(FileNotFoundError):
        gnumeric_values(tmp_path / "absent.xlsx")


def test_a_hung_soffice_is_killed_and_the_next_call_works(book, monkeypatch):
    with monkeypatch.context() as m:
        m.setattr(ss, "SOFFICE_TIMEOUT", 0.3)
        with pytest.raises(SpreadsheetProgramError, match="timed out"):
            libreoffice_values(book, recalc=True)
    assert cell(libreoffice_values(book, recalc=True)["First"], "B1") == 42


def test_concurrent_calls_take_turns_with_the_profile(book):
    results, errors = [], []

    def work():
        try:
            results.append(libreoffice_values(book, recalc=True))
        except Exception as exc:  # reported below
            errors.append(exc)

    threads = [threading.Thread(target=work) for _ in range(3)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert not errors
    assert len(results) == 3 and all(r == results[0] for r in results)


def test_split_csv_keeps_quoting_commas_and_newlines():
    assert split_csv('1,"a,b",,"say ""hi"""\r\n"x\ny",TRUE,\n') == [
        [("1", False), ("a,b", True), ("", False), ('say "hi"', True)],
        [("x\ny", True), ("TRUE", False), ("", False)]]
    assert split_csv("\n") == [[("", False)]]


# -- programs --------------------------------------------------------------------------------

def test_require_programs_names_the_package(monkeypatch, tmp_path):
    require_programs()
    monkeypatch.setenv("PATH", str(tmp_path))
    with pytest.raises(RuntimeError, match=r"ssconvert \(apt-get install gnumeric\).*poppler"):
        require_programs()


def test_uno_python_is_the_checkers_and_imports_uno(monkeypatch):
    """The UNO helpers run under the Python xlbuild check finds (one lookup, not a copy); it
    imports uno, and where no Python does, the error names the package to install."""
    assert ss.uno_python is office.uno_python
    python = uno_python()
    assert subprocess.run([python, "-c", "import uno"], capture_output=True).returncode == 0
    refuse = lambda cmd, **kw: subprocess.CompletedProcess(cmd, 1)  # every Python lacks uno
    monkeypatch.setattr(office, "subprocess",
                        SimpleNamespace(run=refuse, TimeoutExpired=subprocess.TimeoutExpired))
    with pytest.raises(OfficeError, match="python3-uno"):
        uno_python()


# -- pictures --------------------------------------------------------------------------------

def test_render_png_draws_the_blue_chart(tmp_path):
    book = chart_book(tmp_path / "chart.xlsx")
    pages = render_png(book, RENDER_DIR / "harness")
    assert [p.name for p in pages] == ["chart-1.png"]
    assert (RENDER_DIR / "harness" / "chart.pdf").is_file()
    assert not is_blank(pages[0]) and count_non_white(pages[0]) > 1000
    assert count_colour_pixels(pages[0], BLUE, tol=60) > 300
    assert count_colour_pixels(pages[0], "#FF8000", tol=60) == 0


def write_png(path: Path, rows: list[list[tuple[int, ...]]], colour_type: int = 2) -> Path:
    """A PNG of the given pixels, rows alternating filter None (0) and Up (2)."""
    channels = {2: 3, 6: 4}[colour_type]
    raw, prior = b"", bytes(len(rows[0]) * channels)
    for y, row in enumerate(rows):
        line = bytes(v for px in row for v in px)
        if y % 2:
            raw += b"\x02" + bytes((a - b) & 255 for a, b in zip(line, prior))
        else:
            raw += b"\x00" + line
        prior = line

    def chunk(kind, body):
        crc = struct.pack(">I", zlib.crc32(kind + body))
        return struct.pack(">I", len(body)) + kind + body + crc

    header = struct.pack(">IIBBBBB", len(rows[0]), len(rows), 8, colour_type, 0, 0, 0)
    path.write_bytes(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", header)
                     + chunk(b"IDAT", zlib.compress(raw)) + chunk(b"IEND", b""))
    return path


def test_pixel_counting_on_hand_made_pictures(tmp_path):
    white = [[(255, 255, 255)] * 4 for _ in range(3)]
    assert is_blank(write_png(tmp_path / "white.png", white))
    dots = copy.deepcopy(white)
    dots[1][2], dots[2][0] = (250, 10, 10), (0, 0, 250)
    png = write_png(tmp_path / "dots.png", dots)
    assert not is_blank(png) and count_non_white(png) == 2
    assert count_colour_pixels(png, (255, 0, 0), tol=10) == 1
    assert count_colour_pixels(png, "#0000FF", tol=10) == 1
    clear = [[(0, 0, 0, 0)] * 4 for _ in range(3)]  # fully transparent black shows white
    assert is_blank(write_png(tmp_path / "clear.png", clear, colour_type=6))


# -- package checks --------------------------------------------------------------------------

def rewrite(src: Path, dest: Path, changes: dict) -> Path:
    """A copy of a zip package; ``changes`` maps a part to None (drop it) or bytes -> bytes."""
    with zipfile.ZipFile(src) as z, zipfile.ZipFile(dest, "w", zipfile.ZIP_DEFLATED) as out:
        for info in z.infolist():
            data = z.read(info.filename)
            if info.filename in changes:
                if changes[info.filename] is None:
                    continue
                data = changes[info.filename](data)
            out.writestr(info.filename, data)
    return dest


@pytest.fixture(scope="module")
def package(tmp_path_factory) -> Path:
    """Chart, drawing, comment and button VML, theme: the parts a real workbook has."""
    return chart_book(tmp_path_factory.mktemp("opc") / "chart.xlsx")


def test_check_package_passes_a_sound_workbook(package, book):
    check_package(package)
    check_package(book)


def test_check_package_finds_a_deleted_part(package, tmp_path):
    broken = rewrite(package, tmp_path / "no-chart.xlsx", {"xl/charts/chart1.xml": None})
    with pytest.raises(AssertionError) as info:
        check_package(broken)
    assert "Override for /xl/charts/chart1.xml, which is not in the package" in str(info.value)
    assert ("xl/drawings/_rels/drawing1.xml.rels: rId1 (chart) -> ../charts/chart1.xml: "
            "no part xl/charts/chart1.xml") in str(info.value)


def test_check_package_finds_broken_xml(package, tmp_path):
    broken = rewrite(package, tmp_path / "cut.xlsx",
                     {"xl/worksheets/sheet1.xml": lambda d: d[:-20],
                      "xl/drawings/vmlDrawing1.vml":
                          lambda d: d.replace(b"</x:ClientData>", b"", 1)})
    with pytest.raises(AssertionError) as info:
        check_package(broken)
    assert "xl/worksheets/sheet1.xml: not well-formed XML" in str(info.value)
    assert "xl/drawings/vmlDrawing1.vml: not well-formed XML" in str(info.value)


def test_check_package_tolerates_excels_open_br_in_vml_only(package, tmp_path):
    def open_br(data):
        return data.replace(b"<div", b"<div><br></div><div", 1)
    check_package(rewrite(package, tmp_path / "br.xlsx", {"xl/drawings/vmlDrawing1.vml": open_br}))
    with pytest.raises(AssertionError, match="comments1.xml: not well-formed"):
        check_package(rewrite(package, tmp_path / "br2.xlsx",
                              {"xl/comments1.xml": lambda d: d.replace(b"<t>", b"<t><br>", 1)}))


def test_check_package_finds_a_part_without_content_type(package, tmp_path):
    def drop(pattern):
        return lambda d: d.replace(pattern, b"", 1)
    no_override = rewrite(package, tmp_path / "no-override.xlsx", {"[Content_Types].xml": drop(
        b'<Override PartName="/xl/theme/theme1.xml" '
        b'ContentType="application/vnd.openxmlformats-officedocument.theme+xml"/>')})
    with pytest.raises(AssertionError, match="xl/theme/theme1.xml: content type 'application/xml', "
                       "but as the target of a theme relationship it needs application/vnd"):
        check_package(no_override)  # typed by the Default for .xml, wrongly
    no_vml = rewrite(package, tmp_path / "no-vml.xlsx", {"[Content_Types].xml": drop(
        b'<Default Extension="vml" ContentType="application/vnd.openxmlformats-officedocument.'
        b'vmlDrawing"/>')})
    with pytest.raises(AssertionError, match=r"vmlDrawing1.vml: no content type \(no Override"):
        check_package(no_vml)
    no_default = rewrite(package, tmp_path / "no-default.xlsx", {"[Content_Types].xml": drop(
        b'<Default Extension="rels" '
        b'ContentType="application/vnd.openxmlformats-package.relationships+xml"/>')})
    with pytest.raises(AssertionError, match=r"_rels/\.rels: no content type"):
        check_package(no_default)


def test_check_package_resolves_absolute_and_skips_external_targets(package, tmp_path):
    def retarget(data):
        data = data.replace(b'Target="../charts/chart1.xml"', b'Target="/xl/charts/chart1.xml"')
        return data.replace(b"</Relationships>", b'<Relationship Id="rId9" Type="http://schemas.'
                            b'openxmlformats.org/officeDocument/2006/relationships/hyperlink" '
                            b'Target="https://example.org/x" TargetMode="External"/>'
                            b'</Relationships>')
    rels = "xl/drawings/_rels/drawing1.xml.rels"
    fixed = rewrite(package, tmp_path / "abs.xlsx", {rels: retarget})
    check_package(fixed)
    dangling = rewrite(fixed, tmp_path / "abs-missing.xlsx", {
        rels: lambda d: d.replace(b"/xl/charts/chart1.xml", b"/xl/charts/chart9.xml")})
    with pytest.raises(AssertionError, match="no part xl/charts/chart9.xml"):
        check_package(dangling)
