"""Hostile returned files for `xlbuild check`, and the valid files they are made from.

Each writer puts one file into `folder` and returns its path. The valid ones are real xlbuild
output (and an .ods LibreOffice saved from one); every hostile one is a real workbook with one
thing done to it, so that a gate refusing it refuses it for that thing. Nothing here runs the
files, and nothing big is held in memory: the 1 GiB zip bombs are streamed (one deflated MiB
repeated).

    from hostile import zip_bomb, xxe
    path = zip_bomb(tmp_path)
"""
from __future__ import annotations

import functools
import io
import os
import random
import re
import shutil
import signal
import struct
import subprocess
import tempfile
import warnings
import zipfile
import zlib
from pathlib import Path

TEST_NET = "http://192.0.2.1/x.xlsx"  # RFC 5737 TEST-NET-1: documentation only, never routed
TEST_NET_ODS = "http://192.0.2.1/x.ods"
BOMB_BYTES = 1 << 30  # what a zip bomb inflates to
BOMB_DECLARED = 5_000_000  # what the lying one says it inflates to
MIB = 1 << 20
SHEET1 = "xl/worksheets/sheet1.xml"
SHEET2 = "xl/worksheets/sheet2.xml"
STRINGS = "xl/sharedStrings.xml"
LIBREOFFICE_TIMEOUT_S = 180


# -- valid files: real xlbuild output ---------------------------------------------------------

@functools.cache
def workbook_bytes(macros: bool = False) -> bytes:
    """xlbuild's default workbook (built once per process: every hostile file starts from it)."""
    from xlbuild.build import workbook

    return workbook.package(workbook.build(), macros=macros)


def workbook_xlsx(folder: Path, name: str = "workbook.xlsx") -> Path:
    return _write(folder / name, workbook_bytes())


def workbook_xlsm(folder: Path, name: str = "workbook.xlsm") -> Path:
    return _write(folder / name, workbook_bytes(macros=True))


def exercise_xlsx(folder: Path, name: str = "exercise.xlsx") -> Path:
    from xlbuild.build import exercise

    return _write(folder / name, exercise.package(exercise.build()))


def classset_xlsx(folder: Path, student_id: str = "s1", student: str = "Ada", seed: int = 0,
                  name: str = "s1_Ada.xlsx") -> Path:
    """One class-set workbook, its student's id, name and seed in its custom properties."""
    from xlbuild.classroom import classset
    from xlbuild.core.params import Params

    path = folder / name
    classset.build_one(classset.Job(Params(), student_id, student, seed, None, False, os.fspath(path)))
    return path


def classset_ods(folder: Path, source: Path, name: str | None = None) -> Path:
    """`source` saved as .ods by LibreOffice (headless, a private profile)."""
    out = Path(tempfile.mkdtemp(prefix="hostile-ods-"))
    try:
        _soffice(["--convert-to", "ods", "--outdir", os.fspath(out), os.fspath(source)])
        made = out / (source.stem + ".ods")
        if not made.is_file():
            raise RuntimeError(f"LibreOffice did not write {made.name}")
        return Path(shutil.move(made, folder / (name or made.name)))
    finally:
        shutil.rmtree(out, ignore_errors=True)


# -- not a workbook ---------------------------------------------------------------------------

def random_bytes(folder: Path, name: str = "random.xlsx") -> Path:
    data = random.Random(14).randbytes(4096)
    assert not data.startswith((b"PK", b"\xd0\xcf"))
    return _write(folder / name, data)


def pdf_renamed(folder: Path, name: str = "homework.xlsx") -> Path:
    pdf = (b"%PDF-1.4\n1 0 obj <</Type /Catalog /Pages 2 0 R>> endobj\n"
           b"2 0 obj <</Type /Pages /Kids [] /Count 0>> endobj\n"
           b"trailer <</Root 1 0 R>>\n%%EOF\n")
    return _write(folder / name, pdf)


def docx(folder: Path, name: str = "essay.xlsx") -> Path:
    """A minimal Word document (renamed .xlsx unless `name` says otherwise)."""
    w = "http://schemas.openxmlformats.org/wordprocessingml/2006/main"
    parts = {
        "[Content_Types].xml": '<?xml version="1.0" encoding="UTF-8"?><Types xmlns="http://schemas.'
        'openxmlformats.org/package/2006/content-types"><Default Extension="rels" ContentType="'
        'application/vnd.openxmlformats-package.relationships+xml"/><Default Extension="xml" '
        'ContentType="application/xml"/><Override PartName="/word/document.xml" ContentType="'
        'application/vnd.openxmlformats-officedocument.wordprocessingml.document.main+xml"/></Types>',
        "_rels/.rels": '<?xml version="1.0" encoding="UTF-8"?><Relationships xmlns="http://schemas.'
        'openxmlformats.org/package/2006/relationships"><Relationship Id="rId1" Type="http://'
        'schemas.openxmlformats.org/officeDocument/2006/relationships/officeDocument" '
        'Target="word/document.xml"/></Relationships>',
        "word/document.xml": f'<?xml version="1.0" encoding="UTF-8"?><w:document xmlns:w="{w}">'
        "<w:body><w:p><w:r><w:t>Hello</w:t></w:r></w:p></w:body></w:document>",
    }
    return _write(folder / name, _zip({k: v.encode() for k, v in parts.items()}))


def truncated(folder: Path, name: str = "truncated.xlsx") -> Path:
    data = workbook_bytes()
    return _write(folder / name, data[:len(data) // 2])


def too_big_file(folder: Path, name: str = "huge.xlsx", size: int = 21_000_000) -> Path:
    """A sparse file of `size` bytes (nothing written but its length)."""
    path = folder / name
    with open(path, "wb") as f:
        f.truncate(size)
    return path


# -- password-protected -----------------------------------------------------------------------

_UNO_SAVE = r"""
import os, sys
sys.path.insert(0, sys.argv[8])
import uno
from com.sun.star.beans import NamedValue
from uno_office import load, office, prop

source, plain, xlsx, ods, profile, macros, macro_ods = sys.argv[1:8]

def named(name, value):
    v = NamedValue()
    v.Name, v.Value = name, value
    return v

def url(path):
    return uno.systemPathToFileUrl(os.path.abspath(path))

with office(profile, 150) as (desktop, _):
    doc = load(desktop, source)
    doc.storeToURL(url(plain), (prop("FilterName", "Calc MS Excel 2007 XML"),))
    data = prop("EncryptionData", None)
    data.Value = uno.Any("[]com.sun.star.beans.NamedValue",
                         (named("OOXPassword", "secret"), named("CryptoType", "Standard")))
    uno.invoke(doc, "storeToURL", (url(xlsx), (prop("FilterName", "Calc MS Excel 2007 XML"), data)))
    doc.storeToURL(url(ods), (prop("FilterName", "calc8"), prop("Password", "secret")))
    doc.close(True)
    if macros:
        doc = load(desktop, macros)  # macros never run (MacroExecutionMode 0)
        doc.storeToURL(url(macro_ods), (prop("FilterName", "calc8"),))
        doc.close(True)
"""


def libreoffice_saved(folder: Path, source: Path, macros: Path | None = None,
                      stem: str = "libreoffice") -> dict[str, Path]:
    """`source` saved by LibreOffice (one UNO session): "xlsx", as a student using LibreOffice
    returns it; and with the password "secret", "encrypted_xlsx" (an OLE compound file holding
    EncryptionInfo and EncryptedPackage) and "encrypted_ods" (a zip whose manifest describes the
    encryption); with `macros` (an .xlsm), "macro_ods": it saved as .ods, its VBA as LibreOffice
    Basic libraries (Basic/*.xml) and its controls bound to them. Through UNO: 7.4's
    --convert-to JSON options reach the filter's FilterData, not the EncryptionData the OOXML
    export encrypts with; and its default CryptoType (Agile) fails to write, so Standard."""
    from spreadsheets import uno_python

    out = {"xlsx": folder / f"{stem}.xlsx", "encrypted_xlsx": folder / f"{stem}_encrypted.xlsx",
           "encrypted_ods": folder / f"{stem}_encrypted.ods"}
    macro_ods = folder / f"{stem}_macros.ods"
    profile = tempfile.mkdtemp(prefix="hostile-uno-")
    try:
        _run([uno_python(), "-c", _UNO_SAVE, os.fspath(source), *map(os.fspath, out.values()), profile,
              os.fspath(macros) if macros else "", os.fspath(macro_ods), os.fspath(Path(__file__).parent)])
    finally:
        shutil.rmtree(profile, ignore_errors=True)
    if macros:
        out["macro_ods"] = macro_ods
    missing = [p.name for p in out.values() if not p.is_file()]
    if missing:
        raise RuntimeError(f"LibreOffice did not write {missing}")
    return out


def gnumeric_saved(folder: Path, source: Path, suffix: str = ".xlsx", stem: str = "gnumeric") -> Path:
    """`source` saved by Gnumeric's ssconvert as `suffix` (.xlsx or .ods)."""
    target = folder / (stem + suffix)
    _run(["ssconvert", os.fspath(source), os.fspath(target)])
    return target


def encrypted_ole(folder: Path, name: str = "encrypted_ole.xlsx") -> Path:
    """A minimal OLE compound file with EncryptionInfo and EncryptedPackage streams, as a
    password-protected .xlsx is stored (the encryption itself is not real)."""
    from xlbuild.build.vba.cfb import Entry, build

    info = struct.pack("<HHI", 4, 4, 0x40) + (
        b'<?xml version="1.0" encoding="UTF-8" standalone="yes"?>\r\n<encryption xmlns='
        b'"http://schemas.microsoft.com/office/2006/encryption"><keyData saltSize="16" '
        b'blockSize="16" keyBits="256" hashSize="64" cipherAlgorithm="AES" cipherChaining='
        b'"ChainingModeCBC" hashAlgorithm="SHA512" saltValue="AAAAAAAAAAAAAAAAAAAAAA=="/></encryption>')
    package = struct.pack("<Q", 200_000) + random.Random(7).randbytes(8192)
    return _write(folder / name, build([Entry("EncryptionInfo", 2, info),
                                             Entry("EncryptedPackage", 2, package)]))


def old_xls(folder: Path, name: str = "old.xls.xlsx") -> Path:
    """An OLE compound file with a Workbook stream, as an Excel 97-2003 .xls (renamed)."""
    from xlbuild.build.vba.cfb import Entry, build

    return _write(folder / name, build([Entry("Workbook", 2, b"\x09\x08" + bytes(5000))]))


# -- zip bombs --------------------------------------------------------------------------------

def zip_bomb(folder: Path, name: str = "bomb.xlsx") -> Path:
    """A real workbook whose sheet1.xml inflates to 1 GiB (its XML with a GiB of spaces inside
    <sheetData>), declared honestly: about 1 MB on disk."""
    return _bomb(folder / name, lie=False)


def zip_bomb_lying(folder: Path, name: str = "bomb_lying.xlsx") -> Path:
    """The same bomb, its local and central headers declaring BOMB_DECLARED bytes for sheet1.xml
    (a ratio of ~5, under any limit): only a reader that counts what it inflates stops it."""
    return _bomb(folder / name, lie=True)


def _bomb(path: Path, lie: bool) -> Path:
    entries = _entries(workbook_bytes())
    head, sep, tail = entries[SHEET1].partition(b"<sheetData>")
    head += sep
    block = zlib.compressobj(9, zlib.DEFLATED, -15)
    spaces = block.compress(b" " * MIB) + block.flush(zlib.Z_FULL_FLUSH)  # stands alone: repeatable
    first = zlib.compressobj(9, zlib.DEFLATED, -15)
    opening = first.compress(head) + first.flush(zlib.Z_FULL_FLUSH)
    last = zlib.compressobj(9, zlib.DEFLATED, -15)
    closing = last.compress(tail) + last.flush()
    count = BOMB_BYTES // MIB
    crc = zlib.crc32(head)
    chunk = b" " * MIB
    for _ in range(count):
        crc = zlib.crc32(chunk, crc)
    crc = zlib.crc32(tail, crc)
    size = len(head) + BOMB_BYTES + len(tail)

    def pieces():
        yield opening
        for _ in range(count):
            yield spaces
        yield closing

    members = []
    for entry, data in entries.items():
        if entry == SHEET1:
            members.append((entry, crc, BOMB_DECLARED if lie else size,
                            len(opening) + count * len(spaces) + len(closing), pieces()))
        else:
            packed = zlib.compressobj(6, zlib.DEFLATED, -15)
            body = packed.compress(data) + packed.flush()
            members.append((entry, zlib.crc32(data), len(data), len(body), iter([body])))
    _raw_zip(path, members)
    return path


def _raw_zip(path: Path, members) -> None:
    """Write a zip of deflated members (name, crc, declared size, compressed size, pieces of the
    compressed stream), streaming the pieces: the sizes are written as given, true or not."""
    central = []
    with open(path, "wb") as f:
        for name, crc, size, csize, pieces in members:
            raw, offset = name.encode(), f.tell()
            f.write(struct.pack("<4s5H3L2H", b"PK\x03\x04", 20, 0, 8, 0, 0x21, crc, csize, size, len(raw), 0))
            f.write(raw)
            written = 0
            for piece in pieces:
                f.write(piece)
                written += len(piece)
            assert written == csize
            central.append(struct.pack("<4s6H3L5H2L", b"PK\x01\x02", 20, 20, 0, 8, 0, 0x21, crc, csize,
                                       size, len(raw), 0, 0, 0, 0, 0, offset) + raw)
        directory, at = b"".join(central), f.tell()
        f.write(directory)
        f.write(struct.pack("<4s4H2LH", b"PK\x05\x06", 0, 0, len(central), len(central), len(directory),
                            at, 0))


def many_entries(folder: Path, name: str = "many.xlsx", extra: int = 2000) -> Path:
    """A real workbook with `extra` more (empty) entries."""
    entries = _entries(workbook_bytes())
    entries.update({f"xl/media/pad{i}.bin": b"" for i in range(extra)})
    return _write(folder / name, _zip(entries))


# -- hostile XML ------------------------------------------------------------------------------

_LOLS = ["lol", *(f"lol{i}" for i in range(1, 10))]
LAUGHS = ('<!DOCTYPE sst [\n <!ENTITY lol "lol">\n'
          + "".join(f' <!ENTITY {name} "{f"&{prev};" * 10}">\n' for prev, name in zip(_LOLS, _LOLS[1:]))
          + "]>")  # &lol9; is 10**9 'lol's


def billion_laughs(folder: Path, name: str = "laughs.xlsx") -> Path:
    """A real workbook whose sharedStrings.xml declares nested entities (10**9 'lol's) and uses
    the last as its first string."""
    entries = _entries(workbook_bytes())
    text = entries[STRINGS].decode()
    decl, rest = text.split("?>", 1)
    rest = re.sub(r"<si><t>[^<]*</t></si>", "<si><t>&lol9;</t></si>", rest, count=1)
    entries[STRINGS] = (decl + "?>\n" + LAUGHS + rest).encode()
    return _write(folder / name, _zip(entries))


def xxe(folder: Path, secret: Path, name: str = "xxe.xlsx") -> Path:
    """A real workbook whose sheet1.xml declares an external entity reading `secret` and shows
    it in A1 (an inline string)."""
    entries = _entries(workbook_bytes())
    text = entries[SHEET1].decode()
    decl, rest = text.split("?>", 1)
    dtd = f'<!DOCTYPE worksheet [<!ENTITY xxe SYSTEM "{secret.resolve().as_uri()}">]>'
    rest = re.sub(r'<c r="A1"[^>]*>.*?</c>', '<c r="A1" t="inlineStr"><is><t>&xxe;</t></is></c>', rest,
                  count=1)
    assert "&xxe;" in rest
    entries[SHEET1] = (decl + "?>" + dtd + rest).encode()
    return _write(folder / name, _zip(entries))


def utf16_dtd(folder: Path, name: str = "utf16.xlsx", bom: bool = True) -> Path:
    """sheet1.xml in UTF-16 with a DTD: with `bom`, a declared UTF-16 document; without, the DTD
    first and no prolog (a byte scan for ASCII '<!DOCTYPE' sees neither)."""
    entries = _entries(workbook_bytes())
    rest = entries[SHEET1].decode().split("?>", 1)[1]
    dtd = '<!DOCTYPE worksheet [<!ENTITY a "b">]>'
    if bom:
        entries[SHEET1] = ('<?xml version="1.0" encoding="UTF-16"?>' + dtd + rest).encode("utf-16")
    else:
        entries[SHEET1] = (dtd + rest).encode("utf-16-le")
    return _write(folder / name, _zip(entries))


# -- too many rows ----------------------------------------------------------------------------

WORKSHEET = ('<?xml version="1.0" encoding="UTF-8" standalone="yes"?>\n<worksheet xmlns="http://schemas.'
             'openxmlformats.org/spreadsheetml/2006/main" xmlns:r="http://schemas.openxmlformats.org/'
             'officeDocument/2006/relationships"><dimension ref="{ref}"/><sheetData>')


def huge_sheet(folder: Path, name: str = "rows.xlsx", dimension: bool = True, rows: bool = True) -> Path:
    """A real workbook whose TimeState sheet declares (`dimension`: A1:A1048576, else A1:A10)
    and/or holds (`rows`: a number in each of rows 1 to 1,048,576, else rows 1 to 10) Excel's
    whole height (~36 MB of XML, ~2 MB deflated)."""
    entries = _entries(workbook_bytes())
    head = WORKSHEET.format(ref="A1:A1048576" if dimension else "A1:A10")
    body = "".join(f'<row r="{i}"><c><v>1</v></c></row>' for i in range(1, (1 << 20) + 1 if rows else 11))
    entries[SHEET2] = (head + body + "</sheetData></worksheet>").encode()
    return _write(folder / name, _zip(entries, level=1))


# -- links out --------------------------------------------------------------------------------

def external_link(folder: Path, name: str = "external.xlsx", url: str = TEST_NET) -> Path:
    """A real workbook linked, as Excel stores it, to the workbook at `url`: an externalLink part
    (its target External), the workbook's externalReferences, and a formula =[1]Sheet1!$A$1."""
    entries = _entries(workbook_bytes())
    main = "http://schemas.openxmlformats.org/spreadsheetml/2006/main"
    rel_ns = "http://schemas.openxmlformats.org/officeDocument/2006/relationships"
    entries["xl/externalLinks/externalLink1.xml"] = (
        f'<?xml version="1.0" encoding="UTF-8" standalone="yes"?>\n<externalLink xmlns="{main}" '
        f'xmlns:r="{rel_ns}"><externalBook r:id="rId1"><sheetNames><sheetName val="Sheet1"/></sheetNames>'
        '<sheetDataSet><sheetData sheetId="0"><row r="1"><cell r="A1"><v>42</v></cell></row></sheetData>'
        "</sheetDataSet></externalBook></externalLink>").encode()
    entries["xl/externalLinks/_rels/externalLink1.xml.rels"] = _relationships(
        f'<Relationship Id="rId1" Type="{rel_ns}/externalLinkPath" Target="{url}" TargetMode="External"/>')
    rels = entries["xl/_rels/workbook.xml.rels"].decode()
    entries["xl/_rels/workbook.xml.rels"] = rels.replace("</Relationships>", (
        f'<Relationship Id="rId99" Type="{rel_ns}/externalLink" '
        'Target="externalLinks/externalLink1.xml"/></Relationships>')).encode()
    book = entries["xl/workbook.xml"].decode()
    entries["xl/workbook.xml"] = book.replace("</sheets>", (
        '</sheets><externalReferences><externalReference r:id="rId99"/></externalReferences>')).encode()
    types = entries["[Content_Types].xml"].decode()
    entries["[Content_Types].xml"] = types.replace("</Types>", (
        '<Override PartName="/xl/externalLinks/externalLink1.xml" ContentType="application/vnd.'
        'openxmlformats-officedocument.spreadsheetml.externalLink+xml"/></Types>')).encode()
    entries[SHEET1] = _add_row(entries[SHEET1], '<c r="A600"><f>[1]Sheet1!$A$1</f><v>42</v></c>')
    return _write(folder / name, _zip(entries))


def linked_image(folder: Path, name: str = "linked_image.xlsx", url: str = "http://192.0.2.1/x.png") -> Path:
    """A real workbook whose first drawing has an image relationship to `url` (TargetMode
    External): no externalLinks part, only the relationship."""
    entries = _entries(workbook_bytes())
    rels = "xl/drawings/_rels/drawing1.xml.rels"
    entries[rels] = entries[rels].decode().replace("</Relationships>", (
        '<Relationship Id="rId90" Type="http://schemas.openxmlformats.org/officeDocument/2006/'
        f'relationships/image" Target="{url}" TargetMode="External"/></Relationships>')).encode()
    return _write(folder / name, _zip(entries))


def webservice(folder: Path, name: str = "webservice.xlsx", url: str = "http://192.0.2.1/") -> Path:
    """A real workbook with a formula =WEBSERVICE(url), which fetches `url` when recalculated."""
    entries = _entries(workbook_bytes())
    entries[SHEET1] = _add_row(entries[SHEET1],
                               f'<c r="A600" t="str"><f>_xlfn.WEBSERVICE("{url}")</f><v></v></c>')
    return _write(folder / name, _zip(entries))


def external_link_ods(folder: Path, ods: Path, name: str = "external.ods", url: str = TEST_NET_ODS) -> Path:
    """`ods` (from LibreOffice) with one more sheet linked to the spreadsheet at `url`
    (table:table-source), as LibreOffice stores Sheet > Insert Sheet from File > Link."""
    entries = _entries(ods.read_bytes())
    content = entries["content.xml"].decode()
    linked = (f'<table:table table:name="Linked"><table:table-source xlink:type="simple" xlink:href="{url}" '
              'table:filter-name="calc8" table:table-name="Sheet1" table:mode="copy-all"/>'
              "<table:table-column/>"
              '<table:table-row><table:table-cell office:value-type="float" office:value="42">'
              "<text:p>42</text:p></table:table-cell></table:table-row></table:table>")
    at = content.rindex("</table:table>") + len("</table:table>")
    entries["content.xml"] = (content[:at] + linked + content[at:]).encode()
    return _write(folder / name, _zip(entries, ods=True))


def ods_repeated_rows(folder: Path, ods: Path, name: str = "repeated.ods") -> Path:
    """`ods` (from LibreOffice) whose first non-empty row of MassSpring is repeated down to row
    1,048,576 (a few bytes more; LibreOffice would fill a million rows)."""
    entries = _entries(ods.read_bytes())
    content = entries["content.xml"].decode()
    at = content.index("<table:table-row ")
    assert "number-rows-repeated" not in content[at:content.index(">", at)]
    content = content[:at] + '<table:table-row table:number-rows-repeated="1048576" ' + content[at + 17:]
    entries["content.xml"] = content.encode()
    return _write(folder / name, _zip(entries, ods=True))


def ods_foreign_macro(folder: Path, ods: Path, name: str = "foreign_macro.ods",
                      macro: str = "Tools.Misc.GetProductName") -> Path:
    """`ods` (from LibreOffice) running `macro` from LibreOffice's own installed libraries when
    it is opened (a dom:load event bound to location=application: the CVE-2019-9851 route
    around macro security)."""
    entries = _entries(ods.read_bytes())
    content = entries["content.xml"].decode()
    listener = ('<office:scripts><office:event-listeners><script:event-listener script:language="ooo:script" '
                'script:event-name="dom:load" xlink:type="simple" xlink:href="vnd.sun.star.script:'
                f'{macro}?language=Basic&amp;location=application"/></office:event-listeners></office:scripts>')
    assert content.count("<office:scripts/>") == 1
    entries["content.xml"] = content.replace("<office:scripts/>", listener).encode()
    return _write(folder / name, _zip(entries, ods=True))


# -- macros -----------------------------------------------------------------------------------

def macro_xlsm(folder: Path, marker: Path, name: str = "macro.xlsm") -> Path:
    """xlbuild's .xlsm whose ThisWorkbook module has a Workbook_Open writing `marker`: a valid
    workbook that must never be opened with macros enabled."""
    from xlbuild.build import vba, workbook

    sheets = workbook.build()
    entries = _entries(workbook.package(sheets, macros=True))
    on_open = ("Private Sub Workbook_Open()\n"
               "    Dim f As Integer\n"
               "    f = FreeFile\n"
               f'    Open "{marker.resolve()}" For Output As #f\n'
               '    Print #f, "Workbook_Open ran"\n'
               "    Close #f\n"
               "End Sub\n")
    entries["xl/vbaProject.bin"] = vba.build_vba_project(
        {"Animation": workbook.animation_macro(sheets)},
        document_modules={"ThisWorkbook": ("workbook", on_open), "Sheet1": "worksheet",
                          "Sheet2": "worksheet"})
    return _write(folder / name, _zip(entries))


# -- broken zips and other oddities -----------------------------------------------------------

def unsafe_name(folder: Path, name: str = "slip.xlsx", entry: str = "../../evil.xml") -> Path:
    """A real workbook with one more entry named `entry` (a path out of any folder)."""
    entries = _entries(workbook_bytes())
    entries[entry] = b"<x/>"
    return _write(folder / name, _zip(entries))


def duplicate_entry(folder: Path, name: str = "duplicate.xlsx") -> Path:
    """A real workbook with a second, different xl/workbook.xml (readers disagree on which)."""
    data = io.BytesIO(workbook_bytes())
    with zipfile.ZipFile(data, "a") as z, warnings.catch_warnings():
        warnings.simplefilter("ignore")
        z.writestr("xl/workbook.xml", b"<workbook/>")
    return _write(folder / name, data.getvalue())


def zip64(folder: Path, name: str = "zip64.xlsx") -> Path:
    """A real workbook rewritten as a zip64 archive (as some zip libraries always write): every
    central record's sizes and offset 0xFFFFFFFF with a zip64 extra field, then a zip64 end
    record and its locator. A valid workbook still."""
    data = workbook_bytes()
    at = data.rindex(b"PK\x05\x06")
    _, _, _, _, count, size, offset, _ = struct.unpack_from("<4s4H2LH", data, at)
    records, pos = [], offset
    for _ in range(count):
        fields = list(struct.unpack_from("<4s6H3L5H2L", data, pos))
        nlen, xlen, clen = fields[10:13]
        head = pos + 46
        name_raw, extra, comment = (data[head:head + nlen], data[head + nlen:head + nlen + xlen],
                                    data[head + nlen + xlen:head + nlen + xlen + clen])
        z64 = struct.pack("<HHQQQ", 1, 24, fields[9], fields[8], fields[16])
        fields[8] = fields[9] = fields[16] = 0xFFFFFFFF
        fields[11] = xlen + len(z64)
        records.append(struct.pack("<4s6H3L5H2L", *fields) + name_raw + extra + z64 + comment)
        pos = head + nlen + xlen + clen
    directory = b"".join(records)
    end64 = offset + len(directory)
    tail = (struct.pack("<4sQ2H2L4Q", b"PK\x06\x06", 44, 45, 45, 0, 0, count, count, len(directory), offset)
            + struct.pack("<4sLQL", b"PK\x06\x07", 0, end64, 1)
            + struct.pack("<4s4H2LH", b"PK\x05\x06", 0, 0, 0xFFFF, 0xFFFF, 0xFFFFFFFF, 0xFFFFFFFF, 0))
    return _write(folder / name, data[:offset] + directory + tail)


# the fields a byte-level change rewrites: offset in the local header, in the central record, format
_FIELDS = {"flags": (6, 8, "<H"), "method": (8, 10, "<H"), "crc": (14, 16, "<L"), "csize": (18, 20, "<L"),
           "usize": (22, 24, "<L")}
BROKEN_ZIPS = ("case_duplicate", "names_disagree", "headers_disagree", "overlapping", "overlaps_directory",
               "long", "short", "crc", "not_deflated", "miscounted", "gap", "split", "no_zip64", "encrypted",
               "not_utf8", "method", "impossible", "ratio")


def broken_zip(folder: Path, case: str) -> Path:
    """A real workbook whose zip is broken in one way, `case` of BROKEN_ZIPS, by changing its
    bytes: an entry named again in other case; a local header naming sheet1.xml otherwise, or
    giving it another CRC; the first entry's data running into the next, the last one's into the
    directory; sheet1.xml declaring 100 bytes fewer or more than it inflates to, another CRC
    (both headers), data that is not deflate; the end record counting an entry less, standing
    4 bytes after the directory, on disk 1, or 0xFFFF entries without a zip64 record; sheet1.xml
    flagged encrypted, named in bad UTF-8, compressed by method 12 (bzip2), stored with sizes
    that differ; the smallest deflated entry declaring 1.5 MB (a ratio in the thousands)."""
    if case == "case_duplicate":
        entries = _entries(workbook_bytes())
        entries["XL/WORKBOOK.XML"] = entries["xl/workbook.xml"]
        return _write(folder / f"{case}.xlsx", _zip(entries))
    data = bytearray(workbook_bytes())
    with zipfile.ZipFile(io.BytesIO(bytes(data))) as z:
        infos = sorted(z.infolist(), key=lambda i: i.header_offset)
        central = _central_offsets(bytes(data), z.start_dir)
        sheet = z.getinfo(SHEET1)
    eocd = bytes(data).rindex(b"PK\x05\x06")

    def both(info, field, value):
        local, record, fmt = _FIELDS[field]
        struct.pack_into(fmt, data, info.header_offset + local, value)
        struct.pack_into(fmt, data, central[info.filename] + record, value)

    def data_start(info):
        nlen, xlen = struct.unpack_from("<HH", data, info.header_offset + 26)
        return info.header_offset + 30 + nlen + xlen

    if case == "names_disagree":
        data[sheet.header_offset + 30 + len(SHEET1) - 5] ^= 0x20  # sheet1.xml -> sheet1.XML
    elif case == "headers_disagree":
        struct.pack_into("<L", data, sheet.header_offset + 14, sheet.CRC ^ 1)
    elif case in ("overlapping", "overlaps_directory"):
        info = infos[0] if case == "overlapping" else infos[-1]
        end = infos[1].header_offset if case == "overlapping" else z.start_dir
        csize = end - data_start(info) + 10
        both(info, "csize", csize)
        both(info, "usize", max(info.file_size, csize))
    elif case in ("long", "short"):
        both(sheet, "usize", sheet.file_size + (100 if case == "short" else -100))
    elif case == "crc":
        both(sheet, "crc", sheet.CRC ^ 1)
    elif case == "not_deflated":
        start = data_start(sheet)
        data[start:start + 16] = b"\xff" * 16
    elif case in ("miscounted", "no_zip64"):
        count = len(infos) - 1 if case == "miscounted" else 0xFFFF
        struct.pack_into("<HH", data, eocd + 8, count, count)
    elif case == "gap":
        data[eocd:eocd] = b"JUNK"
    elif case == "split":
        struct.pack_into("<H", data, eocd + 4, 1)
    else:
        _break_entry(data, case, sheet, infos, both, (sheet.header_offset + 30, central[SHEET1] + 46))
    return _write(folder / f"{case}.xlsx", bytes(data))


def _break_entry(data: bytearray, case: str, sheet: zipfile.ZipInfo, infos: list[zipfile.ZipInfo],
                 both, names: tuple[int, int]) -> None:
    """broken_zip's cases that change what the headers say of one entry (`names`: where its
    name starts in its local header and in its central record)."""
    if case == "encrypted":
        both(sheet, "flags", sheet.flag_bits | 0x1)
    elif case == "not_utf8":
        both(sheet, "flags", sheet.flag_bits | 0x800)
        for at in names:
            data[at + len(SHEET1) - 5] = 0xFF  # sheet\xff.xml, in both headers
    elif case == "method":
        both(sheet, "method", 12)
    elif case == "impossible":
        both(sheet, "method", 0)
    elif case == "ratio":
        both(min((i for i in infos if i.compress_size), key=lambda i: i.compress_size), "usize", 1_500_000)
    else:
        raise ValueError(f"no broken zip {case!r}")


def _central_offsets(data: bytes, start: int) -> dict[str, int]:
    """Where each entry's central record starts, by name."""
    out, pos = {}, start
    while data[pos:pos + 4] == b"PK\x01\x02":
        nlen, xlen, clen = struct.unpack_from("<3H", data, pos + 28)
        out[data[pos + 46:pos + 46 + nlen].decode("cp437")] = pos
        pos += 46 + nlen + xlen + clen
    return out


def renamed_sheet(folder: Path, name: str = "renamed_sheet.xlsx") -> Path:
    """A real workbook whose MassSpring sheet is called Sheet1."""
    from xlbuild.core.layout import SHEETS

    entries = _entries(workbook_bytes())
    old = f'name="{SHEETS["mass_spring"].name}"'
    assert old.encode() in entries["xl/workbook.xml"]
    entries["xl/workbook.xml"] = entries["xl/workbook.xml"].replace(old.encode(), b'name="Sheet1"')
    return _write(folder / name, _zip(entries))


# -- helpers ----------------------------------------------------------------------------------

def _write(path: Path, data: bytes) -> Path:
    path.write_bytes(data)
    return path


def _entries(data: bytes) -> dict[str, bytes]:
    with zipfile.ZipFile(io.BytesIO(data)) as z:
        return {i.filename: z.read(i) for i in z.infolist()}


def _zip(entries: dict[str, bytes], level: int = 6, ods: bool = False) -> bytes:
    """A zip of `entries` in order, deflated (an .ods's mimetype stored, as ODF wants)."""
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", zipfile.ZIP_DEFLATED, compresslevel=level) as z:
        for name, data in entries.items():
            stored = ods and name == "mimetype" or name.endswith("/")
            z.writestr(zipfile.ZipInfo(name, (1980, 1, 1, 0, 0, 0)), data,
                       zipfile.ZIP_STORED if stored else zipfile.ZIP_DEFLATED)
    return buf.getvalue()


def _relationships(body: str) -> bytes:
    return ('<?xml version="1.0" encoding="UTF-8" standalone="yes"?>\n<Relationships xmlns="http://'
            f'schemas.openxmlformats.org/package/2006/relationships">{body}</Relationships>').encode()


def _add_row(sheet: bytes, cells: str, row: int = 600) -> bytes:
    """`sheet` with one more row (after the table's last, 513) holding `cells`."""
    text = sheet.decode()
    assert "</sheetData>" in text and f'<row r="{row}"' not in text
    return text.replace("</sheetData>", f'<row r="{row}">{cells}</row></sheetData>', 1).encode()


def _soffice(args: list[str]) -> None:
    profile = tempfile.mkdtemp(prefix="hostile-lo-")
    try:
        _run(["soffice", f"-env:UserInstallation={Path(profile).as_uri()}", "--headless", "--norestore",
              "--nolockcheck", *args])
    finally:
        shutil.rmtree(profile, ignore_errors=True)


def _run(command: list[str]) -> None:
    """Run `command` in its own process group, killed whole at LIBREOFFICE_TIMEOUT_S."""
    env = dict(os.environ, SAL_USE_VCLPLUGIN="svp", LC_ALL="C.UTF-8")
    proc = subprocess.Popen(command, stdin=subprocess.DEVNULL, stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, env=env, start_new_session=True)
    try:
        out, _ = proc.communicate(timeout=LIBREOFFICE_TIMEOUT_S)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.communicate()
        raise RuntimeError(f"{command[0]} timed out") from None
    if proc.returncode != 0:
        raise RuntimeError(f"{command[0]} failed ({proc.returncode}): {out[-2000:]!r}")
