"""The gate for returned workbooks (xlbuild/grading/gate/): every hostile file of
tests/support/hostile.py refused with its one-line reason, quickly and in little memory; real
xlbuild files (and an .ods LibreOffice saved from one) accepted with their sheets, kind and the
student's identity; find() over a folder of mixed files."""
from __future__ import annotations

import hashlib
import io
import os
import shutil
import struct
import time
import tracemalloc
import xml.sax
import xml.sax.handler
import zipfile
import zlib
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import hostile
import olefile
import pytest

from xlbuild.core.layout import SHEETS
from xlbuild.grading import gate
from xlbuild.grading.gate import Package, Refused, book, find, inspect
from xlbuild.grading.gate import ole as gate_ole
from xlbuild.grading.gate.reasons import Refusal

MS, TS, NU = (SHEETS[k].name for k in ("mass_spring", "time_state", "numerics"))
BOOK = (MS, TS, NU)  # the sheets of an xlbuild workbook, in order
SECRET = "XXE-SECRET-7f3a9c41"
IDENTITY = {"xlbuild.student_id": "a/b 7", "xlbuild.student_name": "Inês Côrte-Real",
            "xlbuild.seed": "20240917"}
FAST_S = 3.0  # each inspect, hostile or not: ~0.3 s alone; a hang guard with room for a loaded
# 2-core machine (streaming, not reading a sheet whole, is test_bombs_are_refused_in_little_memory's)


@pytest.fixture(scope="module")
def corpus(tmp_path_factory) -> dict[str, Path]:
    """Every file of tests/support/hostile.py, written once: LibreOffice's (the .ods, the
    encrypted files) in threads while Python writes the rest."""
    d = tmp_path_factory.mktemp("corpus")
    outside = tmp_path_factory.mktemp("outside")
    secret = outside / "secret.txt"
    secret.write_text(SECRET + "\n")
    f: dict[str, Path] = {"secret": secret, "marker": outside / "macro-ran.txt"}
    f["classset"] = hostile.classset_xlsx(d)
    f["identity"] = hostile.classset_xlsx(d, IDENTITY["xlbuild.student_id"], IDENTITY["xlbuild.student_name"],
                                          int(IDENTITY["xlbuild.seed"]), name="identity.xlsx")
    with ThreadPoolExecutor(2) as pool:
        ods = pool.submit(hostile.classset_ods, d, f["identity"], "identity.ods")
        f["macro"] = hostile.macro_xlsm(d, f["marker"])
        saved = pool.submit(hostile.libreoffice_saved, d, f["identity"], f["macro"])
        f["xlsx"] = hostile.workbook_xlsx(d)
        f["xlsm"] = hostile.workbook_xlsm(d)
        f["exercise"] = hostile.exercise_xlsx(d)
        f["random"] = hostile.random_bytes(d)
        f["pdf"] = hostile.pdf_renamed(d)
        f["docx"] = hostile.docx(d)
        f["truncated"] = hostile.truncated(d)
        f["too_big"] = hostile.too_big_file(d)
        f["encrypted_ole"] = hostile.encrypted_ole(d)
        f["old_xls"] = hostile.old_xls(d)
        f["bomb"] = hostile.zip_bomb(d)
        f["bomb_lying"] = hostile.zip_bomb_lying(d)
        f["many"] = hostile.many_entries(d)
        f["laughs"] = hostile.billion_laughs(d)
        f["xxe"] = hostile.xxe(d, secret)
        f["utf16"] = hostile.utf16_dtd(d)
        f["utf16_no_bom"] = hostile.utf16_dtd(d, "utf16_no_bom.xlsx", bom=False)
        f["rows"] = hostile.huge_sheet(d)
        f["dimension_only"] = hostile.huge_sheet(d, "dimension_only.xlsx", rows=False)
        f["rows_only"] = hostile.huge_sheet(d, "rows_only.xlsx", dimension=False)
        f["external"] = hostile.external_link(d)
        f["linked_image"] = hostile.linked_image(d)
        f["webservice"] = hostile.webservice(d)
        f["slip"] = hostile.unsafe_name(d)
        f["escape"] = hostile.unsafe_name(d, "escape.xlsx", entry="\x1b[2J\x1b]0;pwned\x07" + "A" * 300)
        f["duplicate"] = hostile.duplicate_entry(d)
        f["renamed_sheet"] = hostile.renamed_sheet(d)
        f["zip64"] = hostile.zip64(d)
        f["ods"] = ods.result()
        f["gnumeric_xlsx"] = hostile.gnumeric_saved(d, f["identity"])
        f["gnumeric_ods"] = hostile.gnumeric_saved(d, f["identity"], ".ods")
        lo = saved.result()
        f["libreoffice_xlsx"], f["encrypted_xlsx"], f["encrypted_ods"] = lo["xlsx"], lo["encrypted_xlsx"], \
            lo["encrypted_ods"]
        f["macro_ods"] = lo["macro_ods"]
    f["external_ods"] = hostile.external_link_ods(d, f["ods"])
    f["repeated_ods"] = hostile.ods_repeated_rows(d, f["ods"])
    f["foreign_macro_ods"] = hostile.ods_foreign_macro(d, f["ods"])
    return f


def timed(path: Path) -> Package | Refused:
    start = time.perf_counter()
    result = inspect(path)
    elapsed = time.perf_counter() - start
    assert elapsed < FAST_S, f"{path.name}: {elapsed:.2f} s"
    return result


# -- valid files ------------------------------------------------------------------------------

@pytest.mark.parametrize("key, kind, sheets", [
    ("xlsx", "xlsx", BOOK),
    ("xlsm", "xlsm", BOOK),
    ("exercise", "xlsx", (*BOOK, SHEETS["tasks"].name)),
    ("macro", "xlsm", BOOK),  # a Workbook_Open macro: a valid workbook, never run
    ("zip64", "xlsx", BOOK),  # every size in zip64 fields
])
def test_xlbuild_files_pass(corpus, key, kind, sheets):
    got = timed(corpus[key])
    assert got == Package(corpus[key], kind, sheets, {}, hashlib.sha256(corpus[key].read_bytes()).hexdigest())


def test_classset_file_gives_its_student(corpus):
    got = timed(corpus["classset"])
    assert isinstance(got, Package) and got.kind == "xlsx" and got.sheets == BOOK
    assert got.properties == {"xlbuild.student_id": "s1", "xlbuild.student_name": "Ada", "xlbuild.seed": "0"}
    assert timed(corpus["identity"]).properties == IDENTITY  # a slash, accents, an 8-digit seed


def test_ods_saved_by_libreoffice_keeps_the_identity(corpus):
    """LibreOffice 7.4 keeps the custom properties as <meta:user-defined> in meta.xml (the seed
    as meta:value-type="float", text unchanged) and adds docProps/app.xml's AppVersion."""
    got = timed(corpus["ods"])
    assert isinstance(got, Package), got
    assert (got.kind, got.sheets) == ("ods", BOOK)
    assert got.properties == {**IDENTITY, "AppVersion": "12.0000"}
    content = zipfile.ZipFile(corpus["ods"]).read("content.xml")
    assert b'table:number-rows-repeated="10' in content  # trailing empty rows to 1,048,576: not held rows


@pytest.mark.parametrize("key, kind", [("libreoffice_xlsx", "xlsx"), ("gnumeric_xlsx", "xlsx"),
                                       ("gnumeric_ods", "ods")])
def test_files_saved_by_other_programs_pass(corpus, key, kind):
    """A student may return the file saved by LibreOffice or Gnumeric: both keep the identity
    (Gnumeric's .ods adds its own user-defined properties)."""
    got = timed(corpus[key])
    assert isinstance(got, Package), got
    assert (got.kind, got.sheets) == (kind, BOOK)
    assert {k: got.properties.get(k) for k in IDENTITY} == IDENTITY


def test_ods_with_the_documents_own_macros_passes(corpus):
    """The macro .xlsm saved as .ods by LibreOffice: its Basic libraries start with the DOCTYPE
    LibreOffice always writes there (allowed, only there), its scroll bars run the document's
    own macros (location=document: allowed, as an .xlsm's VBA). LibreOffice did not run
    Workbook_Open while converting (macros off)."""
    with zipfile.ZipFile(corpus["macro_ods"]) as z:
        assert z.read("Basic/VBAProject/script-lb.xml").count(b"<!DOCTYPE") == 1
        assert b"Workbook_Open" in z.read("Basic/VBAProject/ThisWorkbook.xml")
        assert b"location=document" in z.read("content.xml")
    got = timed(corpus["macro_ods"])
    assert isinstance(got, Package) and (got.kind, got.sheets) == ("ods", BOOK), got
    assert not corpus["marker"].exists()


MARGIN = 10  # a real file passes with each size limit this many times smaller
SIZE_LIMITS = ("MAX_FILE_BYTES", "MAX_ENTRIES", "MAX_TOTAL_BYTES", "MAX_ENTRY_BYTES", "MAX_ROWS", "MAX_CELLS",
               "MAX_ELEMENTS")


@pytest.mark.parametrize("key", ["identity", "exercise", "ods", "libreoffice_xlsx", "gnumeric_ods"])
def test_real_files_pass_with_a_tenth_of_each_size_limit(corpus, key, monkeypatch):
    """The workbook grew a sheet (Numerics: ~9,000 more cells); a returned file, the finished
    workbook of a class set as the fullest, still passes comfortably: with every size limit
    (file, entries, bytes, rows, cells, XML elements) divided by MARGIN."""
    for name in SIZE_LIMITS:
        monkeypatch.setattr(gate, name, getattr(gate, name) // MARGIN)
    got = timed(corpus[key])
    assert isinstance(got, Package), got


def test_renamed_files_keep_their_content(corpus, tmp_path):
    """The kind and the identity come from the bytes, not the file name."""
    renamed = tmp_path / "Homework FINAL (2).xlsx"
    shutil.copy(corpus["identity"], renamed)
    got, original = timed(renamed), timed(corpus["identity"])
    assert got.properties == IDENTITY and got.sha256 == original.sha256 and got.path == renamed
    ods_as_xlsx = shutil.copy(corpus["ods"], tmp_path / "book.xlsx")
    xlsm_as_xlsx = shutil.copy(corpus["xlsm"], tmp_path / "macros.xlsx")
    assert timed(Path(ods_as_xlsx)).kind == "ods"
    assert timed(Path(xlsm_as_xlsx)).kind == "xlsm"


@pytest.mark.filterwarnings("ignore::DeprecationWarning")  # oletools' use of pyparsing
def test_the_macro_file_really_runs_code_on_open(corpus):
    """The accepted .xlsm is what it says: its ThisWorkbook has a Workbook_Open writing a file."""
    from oletools.olevba import VBA_Parser

    parser = VBA_Parser(os.fspath(corpus["macro"]))
    try:
        code = {stream: text for _, stream, _, text in parser.extract_all_macros()}
    finally:
        parser.close()
    assert "Private Sub Workbook_Open()" in code["VBA/ThisWorkbook"]
    assert str(corpus["marker"].resolve()) in code["VBA/ThisWorkbook"]
    assert not corpus["marker"].exists()


# -- hostile files ----------------------------------------------------------------------------

HOSTILE = {  # corpus key -> words its reason must hold
    "random": ("not a spreadsheet", "unrecognised content"),
    "pdf": ("not a spreadsheet", "PDF"),
    "docx": ("not a spreadsheet", "Word document"),
    "truncated": ("damaged", "truncated zip"),
    "too_big": ("too large", "21 MB", "limit 20 MB"),
    "encrypted_xlsx": ("password-protected",),
    "encrypted_ods": ("password-protected",),
    "encrypted_ole": ("password-protected",),
    "old_xls": ("not an .xlsx", "old binary .xls"),
    "bomb": ("too large", "1.1 GB uncompressed", "limit 100 MB"),
    "bomb_lying": ("too large", "sheet1.xml", "beyond its declared 5.0 MB"),
    "many": ("too large", "zip entries", "limit 2000"),
    "laughs": ("hostile XML", "DTD", "xl/sharedStrings.xml"),
    "xxe": ("hostile XML", "DTD", "xl/worksheets/sheet1.xml"),
    "utf16": ("hostile XML", "not UTF-8", "sheet1.xml"),
    "utf16_no_bom": ("hostile XML", "UTF-16", "sheet1.xml"),
    "rows": ("too large", f"sheet {TS} declares 1048576 rows", "limit 100000"),
    "dimension_only": ("too large", f"sheet {TS} declares 1048576 rows"),
    "rows_only": ("too large", f"sheet {TS} holds rows to 100001"),
    "repeated_ods": ("too large", f"sheet {MS} holds rows to 1048576"),
    "external": ("links to other files", "external link", "not opened"),
    "linked_image": ("links to other files", "external link"),
    "external_ods": ("links to other files", "external link"),
    "foreign_macro_ods": ("runs a macro that is not the document's own", "not opened"),
    "webservice": ("links to other files", "WEBSERVICE formula", MS),
    "slip": ("damaged", "unsafe entry name ../../evil.xml"),
    "escape": ("damaged", "unsafe entry name"),
    "duplicate": ("damaged", "two zip entries named xl/workbook.xml"),
    "renamed_sheet": ("layout not recognised", f"no sheet {MS}"),
}


@pytest.mark.parametrize("key", HOSTILE)
def test_hostile_file_refused_with_its_reason(corpus, key):
    got = timed(corpus[key])
    assert isinstance(got, Refused), got
    assert got.path == corpus[key]
    for word in HOSTILE[key]:
        assert word in got.reason, got.reason
    assert got.reason.isprintable() and len(got.reason) <= 120, got.reason


BROKEN_ZIPS = {  # hostile.broken_zip's case -> the start of its reason
    "case_duplicate": "damaged: two zip entries named XL/WORKBOOK.XML",
    "names_disagree": "damaged: a zip entry's names disagree",
    "headers_disagree": f"damaged: the headers of {hostile.SHEET1} disagree",
    "overlapping": "damaged: overlapping zip entries",
    "overlaps_directory": "damaged: zip entries overlap its directory",
    "long": f"too large: {hostile.SHEET1} inflates beyond its declared ",
    "short": f"damaged: {hostile.SHEET1} is not the size it declares",
    "crc": f"damaged: {hostile.SHEET1} fails its CRC check",
    "not_deflated": f"damaged: {hostile.SHEET1} is not deflated data",
    "miscounted": "damaged: a broken zip directory",
    "gap": "damaged: a broken zip directory",
    "split": "damaged: a split zip",
    "no_zip64": "damaged: truncated zip (no zip64 directory)",
    "encrypted": "password-protected (encrypted zip entries)",
    "not_utf8": "damaged: an entry name that is not UTF-8",
    "method": f"damaged: unsupported compression (method 12) in {hostile.SHEET1}",
    "impossible": f"damaged: impossible sizes declared for {hostile.SHEET1}",
    "ratio": "too large: ",
}


@pytest.mark.parametrize("case", hostile.BROKEN_ZIPS)
def test_broken_zips_are_refused_with_their_reason(case, tmp_path):
    """Each way a zip can lie that zipfile lets through (a name twice, headers that disagree,
    entries that overlap, sizes that lie, a directory miscounted or out of place), and each
    fault zipfile meets while reading, is refused with its own reason."""
    got = timed(hostile.broken_zip(tmp_path, case))
    assert isinstance(got, Refused) and got.reason.startswith(BROKEN_ZIPS[case]), got
    assert case != "ratio" or got.reason.endswith("times (limit 200; a zip bomb?)"), got


def test_hostile_files_are_real_workbooks_but_for_one_thing(corpus):
    """Each file refused for XML, links, rows or names is xlbuild's workbook with one change:
    the same workbook unchanged passes (test_xlbuild_files_pass), and here each change is
    really in the file."""
    def part(key, name):
        return zipfile.ZipFile(corpus[key]).read(name)

    assert part("laughs", "xl/sharedStrings.xml").count(b"<!ENTITY lol") == 10
    assert b"<t>&lol9;</t>" in part("laughs", "xl/sharedStrings.xml")
    assert part("utf16", hostile.SHEET1).startswith(b"\xff\xfe<\x00?\x00x\x00")
    assert part("utf16_no_bom", hostile.SHEET1).startswith("<!DOCTYPE".encode("utf-16-le"))
    assert b"<!DOCTYPE" not in part("utf16_no_bom", hostile.SHEET1)  # invisible to an ASCII scan
    assert b"TargetMode=\"External\"" in part("linked_image", "xl/drawings/_rels/drawing1.xml.rels")
    assert b"http://192.0.2.1/x.ods" in part("external_ods", "content.xml")
    assert b"<dimension ref=\"A1:A10\"/>" in part("rows_only", hostile.SHEET2)
    assert b'<row r="1048576">' in part("rows_only", hostile.SHEET2)
    assert b'<row r="1048576">' not in part("dimension_only", hostile.SHEET2)


def test_xxe_file_would_leak_the_secret_but_the_gate_never_does(corpus, capsys):
    """A parser that resolves external entities reads the secret from the sheet (so the file is
    a real XXE); the gate's verdict, printed or not, never holds it."""
    class Text(xml.sax.handler.ContentHandler):
        def __init__(self):
            super().__init__()
            self.text = []

        def characters(self, content):
            self.text.append(content)

    naive = xml.sax.make_parser()
    naive.setFeature(xml.sax.handler.feature_external_ges, True)
    handler = Text()
    naive.setContentHandler(handler)
    naive.parse(io.BytesIO(zipfile.ZipFile(corpus["xxe"]).read(hostile.SHEET1)))
    assert SECRET in "".join(handler.text)

    got = inspect(corpus["xxe"])
    print(got, got.reason)
    out = capsys.readouterr()
    assert isinstance(got, Refused)
    for text in (repr(got), got.reason, out.out, out.err):
        assert SECRET not in text and "secret.txt" not in text


def test_zip_bombs_are_real(corpus):
    """The honest bomb declares and inflates to over 1 GiB (zipfile checks its CRC); the lying
    one declares 5 MB for the same stream."""
    with zipfile.ZipFile(corpus["bomb"]) as z:
        info = z.getinfo(hostile.SHEET1)
        assert info.file_size > hostile.BOMB_BYTES and info.compress_size < info.file_size / 500
        total = 0
        with z.open(info) as f:
            while block := f.read(1 << 23):
                total += len(block)
        assert total == info.file_size
    with zipfile.ZipFile(corpus["bomb_lying"]) as z:
        info = z.getinfo(hostile.SHEET1)
        assert info.file_size == hostile.BOMB_DECLARED
        raw = corpus["bomb_lying"].read_bytes()
        nlen, xlen = struct.unpack_from("<HH", raw, info.header_offset + 26)
        start = info.header_offset + 30 + nlen + xlen
        d = zlib.decompressobj(-15)
        out = d.decompress(raw[start:start + info.compress_size], 2 * hostile.BOMB_DECLARED)
        assert len(out) == 2 * hostile.BOMB_DECLARED  # and more to come


@pytest.mark.parametrize("key", ["bomb", "bomb_lying", "rows_only"])
def test_bombs_are_refused_in_little_memory(corpus, key):
    tracemalloc.start()
    try:
        got = inspect(corpus[key])
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert isinstance(got, Refused) and got.reason.startswith("too large")
    size = corpus[key].stat().st_size
    assert peak < size + 8_000_000, f"{peak / 1e6:.1f} MB for a {size / 1e6:.1f} MB file"


def test_password_protected_files_are_what_they_say(corpus):
    """LibreOffice's encrypted .xlsx is an OLE file with EncryptionInfo (olefile agrees), its
    encrypted .ods a zip whose manifest holds encryption data; the synthetic OLE file too."""
    for key in ("encrypted_xlsx", "encrypted_ole"):
        assert corpus[key].read_bytes().startswith(gate.OLE_MAGIC)
        with olefile.OleFileIO(os.fspath(corpus[key])) as ole:
            assert ole.exists("EncryptionInfo") and ole.exists("EncryptedPackage")
    manifest = zipfile.ZipFile(corpus["encrypted_ods"]).read("META-INF/manifest.xml")
    assert b"manifest:encryption-data" in manifest
    assert gate_ole.names(corpus["old_xls"].read_bytes()) >= {"Workbook"}


def test_a_declaration_across_a_chunk_boundary_is_found(tmp_path):
    """The scan keeps the end of each chunk: '<!DOC' in one, 'TYPE' in the next."""
    for cut in (1, 3, 5, 8):
        entries = hostile._entries(hostile.workbook_bytes())
        entries["xl/media/note.xml"] = b" " * (gate.CHUNK - cut) + b'<!DOCTYPE x [<!ENTITY a "b">]><x/>'
        path = tmp_path / f"split{cut}.xlsx"
        path.write_bytes(hostile._zip(entries))
        got = inspect(path)
        assert isinstance(got, Refused) and got.reason == "hostile XML: a DTD in xl/media/note.xml"


def test_only_libreoffices_own_library_doctype_is_allowed(corpus, tmp_path):
    """The DOCTYPE atop a Basic library passes there; with an internal subset, or in another
    part, it is refused."""
    entries = hostile._entries(corpus["macro_ods"].read_bytes())
    lib = "Basic/VBAProject/script-lb.xml"
    library = entries[lib]
    start = library.index(b"<!DOCTYPE")
    doctype = library[start:library.index(b">", start) + 1]
    assert isinstance(inspect(corpus["macro_ods"]), Package)
    cases = {
        "subset": {lib: library.replace(doctype, doctype[:-1] + b' [<!ENTITY a "b">]>')},
        "system": {lib: library.replace(b'"library.dtd"', b'"http://192.0.2.1/x.dtd"')},
        "elsewhere": {"meta.xml": entries["meta.xml"].replace(b"?>", b"?>" + doctype, 1)},
    }
    for case, change in cases.items():
        path = tmp_path / f"{case}.ods"
        path.write_bytes(hostile._zip({**entries, **change}, ods=True))
        got = inspect(path)
        assert isinstance(got, Refused) and got.reason.startswith("hostile XML: a DTD in "), (case, got)


@pytest.mark.parametrize("formula, refused", [
    ('_xlfn.WEBSERVICE("http://192.0.2.1/")', "a WEBSERVICE formula"),
    ('webservice ("x")', "a WEBSERVICE formula"),
    ('DDE("soffice";"/etc/passwd";"A1")', "a DDE formula"),
    ("of:=['file:///home/x.ods'#$Sheet1.A1]", "a formula naming a URL"),
    ("'https://192.0.2.1/[x.xlsx]Sheet1'!A1", "a formula naming a URL"),
    ("HIDDEN(A1)+ADDRESS(1;1)", None),
    ("'Time State'!A1*SUM(B2:B9)", None),
    ('HYPERLINK("http://192.0.2.1/")', None),  # a click, not a fetch
])
def test_formulas_that_reach_out(formula, refused):
    if refused is None:
        book.check_formula(formula, MS)
    else:
        with pytest.raises(Refusal, match=refused):
            book.check_formula(formula, MS)


def test_messages_echo_little_and_only_printable(corpus):
    reason = inspect(corpus["escape"]).reason
    echoed = reason.removeprefix("damaged: an unsafe entry name ")
    assert "\x1b" not in reason and "\x07" not in reason and reason.isprintable()
    assert len(echoed) <= gate.MAX_SHOWN and echoed.endswith("…")


def test_not_regular_files_do_not_block(tmp_path):
    fifo = tmp_path / "pipe.xlsx"
    os.mkfifo(fifo)
    assert timed(fifo) == Refused(fifo, "not a regular file")  # opening it for reading would wait
    assert timed(tmp_path) == Refused(tmp_path, "not a regular file")
    missing = tmp_path / "missing.xlsx"
    assert timed(missing) == Refused(missing, "cannot read: No such file or directory")
    empty = tmp_path / "empty.xlsx"
    empty.write_bytes(b"")
    assert timed(empty) == Refused(empty, "not a spreadsheet (an empty file)")


# -- find -------------------------------------------------------------------------------------

def test_find_keeps_spreadsheets_and_reports_the_rest(corpus, tmp_path):
    top = tmp_path / "returned"
    (top / "sub" / "deeper").mkdir(parents=True)
    (top / ".git").mkdir()
    for name in ("a.xlsx", "sub/b.ods", "sub/deeper/c.XLSM", ".hidden.xlsx", ".git/d.xlsx"):
        shutil.copy(corpus["classset"], top / name)
    (top / "essay.docx").write_bytes(b"PK")
    (top / "notes.txt").write_text("hi")
    (top / "README").write_text("hi")
    (top / "link_out.xlsx").symlink_to(corpus["xlsx"])  # outside the folder
    (top / "link_in.xlsx").symlink_to(top / "a.xlsx")
    (top / "link_dir").symlink_to(top / "sub")
    (top / "sub" / "up").symlink_to(top)  # a loop, were links to folders followed
    lone = tmp_path / "report.pdf"
    lone.write_bytes(b"%PDF")
    missing = tmp_path / "gone.xlsx"

    kept, refused = find([top, lone, missing, top / "a.xlsx"])
    assert kept == [top / "a.xlsx", top / "link_in.xlsx", top / "sub/b.ods", top / "sub/deeper/c.XLSM"]
    assert refused == [
        Refused(missing, "no such file or folder"),
        Refused(lone, "not a spreadsheet (.pdf)"),
        Refused(top / "README", "not a spreadsheet (no suffix)"),
        Refused(top / "essay.docx", "not a spreadsheet (.docx)"),
        Refused(top / "link_dir", "a link to a folder: not followed"),
        Refused(top / "link_out.xlsx", "a link out of the folder: not followed"),
        Refused(top / "notes.txt", "not a spreadsheet (.txt)"),
        Refused(top / "sub/up", "a link to a folder: not followed"),
    ]
    assert find(top) == find([top]) == find([top, top])  # one path or many; deterministic
    assert all(isinstance(inspect(p), Package) for p in kept)
