"""Tests of xlbuild.build.vba: a vbaProject.bin built from VBA source.

Independent readers check the result: oletools (olevba) for the project and
its modules, olefile (strict) for the compound file, and LibreOffice, which
imports the project from an .xlsm written by XlsxWriter, binds the button to
the macro and runs the macro (through UNO, tests/uno_run_macro.py under the
system Python that has python3-uno).  These LibreOffice tests fail, not skip,
when soffice or python3-uno is missing.
"""

from __future__ import annotations

import functools
import io
import json
import math
import random
import re
import shutil
import string
import struct
import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path

import olefile
import pytest
import xlsxwriter
from oletools.olevba import VBA_Parser, copytoken_help, decompress_stream
from ovba import decompress
from spreadsheets import run_in_group, uno_python
from workbooks import table_span

from xlbuild.build.macros import animation_macro
from xlbuild.build.vba import build_vba_project, compress, compression
from xlbuild.build.workbook import build
from xlbuild.core.layout import SHEETS

UNO_HELPER = Path(__file__).resolve().parent / "support" / "uno_run_macro.py"
MACRO_URL = ("vnd.sun.star.script:VBAProject.Animation.Animate"
             "?language=Basic&location=document")
MS, TS = SHEETS["mass_spring"], SHEETS["time_state"]
MS_TAB, TS_TAB = MS.tables["table"], TS.tables["table"]

DOCUMENTS = {"ThisWorkbook": "workbook", "Sheet1": "worksheet",
             "Sheet2": "worksheet"}

# A module's header is its leading attribute lines, "Attribute <name> = <value>" ([MS-VBAL] 4.2,
# Modules). A standard (procedural) module's header is VB_Name alone, a quoted identifier. A
# document module is a class module: the grammar allows VB_GlobalNameSpace and VB_Creatable only
# False, and VB_PredeclaredId, VB_Exposed and VB_Customizable True or False; a document is its
# module's default instance, reachable by the code name, so VB_PredeclaredId is True ([MS-VBAL]
# 5.2.4.1.2). Office adds VB_Base, the class the module extends (Excel's type library: Workbook
# 00020819, Worksheet 00020820, as "0{CLSID}"), and VB_TemplateDerived
# (../shared/research/vba-project.md).
DOCUMENT_ATTRIBUTES = {"VB_Name", "VB_Base", "VB_GlobalNameSpace", "VB_Creatable",
                       "VB_PredeclaredId", "VB_Exposed", "VB_TemplateDerived", "VB_Customizable"}
EXCEL_CLASSES = {"workbook": "00020819", "worksheet": "00020820"}
BOOLEAN = {"True", "False"}


def header(text: str) -> tuple[list[tuple[str, str]], str]:
    """A module's text split into its attribute lines, as (name, value), and the code after."""
    lines = text.split("\r\n")
    n = next(i for i, line in enumerate(lines) if not line.startswith("Attribute "))
    attrs = [re.fullmatch(r"Attribute (VB_\w+) = (.+)", line).groups() for line in lines[:n]]
    return attrs, "\r\n".join(lines[n:])


def check_document_module(text: str, name: str, kind: str) -> str:
    """Check a document module's header against the rules above; return its code."""
    attrs, code = header(text)
    values = dict(attrs)
    assert attrs[0] == ("VB_Name", f'"{name}"') and len(values) == len(attrs), attrs
    assert set(values) == DOCUMENT_ATTRIBUTES
    assert values["VB_GlobalNameSpace"] == values["VB_Creatable"] == "False"
    assert values["VB_PredeclaredId"] == "True"
    assert {values[a] for a in ("VB_Exposed", "VB_Customizable", "VB_TemplateDerived")} <= BOOLEAN
    assert values["VB_Base"] == f'"0{{{EXCEL_CLASSES[kind]}-0000-0000-C000-000000000046}}"'
    return code


@functools.cache
def animation_source() -> str:
    """The default workbook's Animation module: templates/vba/Animation.bas with the layout's
    ranges and the workbook's formulas filled in."""
    return animation_macro(build())


def animation_text() -> str:
    """What the Animation stream must hold: its header ([MS-VBAL] 4.2: VB_Name alone), then the
    source with CRLF line ends."""
    src = animation_source().replace("\r\n", "\n")
    assert src.endswith("\n")
    return 'Attribute VB_Name = "Animation"\r\n' + src.replace("\n", "\r\n")


@pytest.fixture(scope="module")
def project_bin() -> bytes:
    return build_vba_project({"Animation": animation_source()},
                             document_modules=DOCUMENTS)


def macros(data: bytes) -> dict[str, tuple[str, str]]:
    parser = VBA_Parser("vbaProject.bin", data=data, relaxed=False)
    try:
        assert parser.detect_vba_macros()
        return {stream: (filename, code)
                for _, stream, filename, code in parser.extract_all_macros()}
    finally:
        parser.close()


# ---------------------------------------------------------------------------
# oletools
# ---------------------------------------------------------------------------

def test_oletools_recovers_every_module_exactly(project_bin):
    found = macros(project_bin)
    assert sorted(found) == sorted("VBA/" + name for name in [*DOCUMENTS, "Animation"])
    for name, kind in DOCUMENTS.items():
        filename, text = found["VBA/" + name]
        assert filename == name + ".cls"
        assert check_document_module(text, name, kind) == "", name  # no code
    assert found["VBA/Animation"] == ("Animation.bas", animation_text())
    # The code lines after the Attribute line are the repository file's lines.
    code_lines = found["VBA/Animation"][1].split("\r\n")
    assert code_lines[0] == 'Attribute VB_Name = "Animation"'
    assert code_lines[1:-1] == animation_source().splitlines()
    assert code_lines[-1] == ""


def test_oletools_reads_module_bytes_as_cp1252():
    source = "' Acentuação: ü, é, €\nPublic Sub A()\nEnd Sub"
    data = build_vba_project({"Accents": source})
    ole = olefile.OleFileIO(data, raise_defects=olefile.DEFECT_INCORRECT)
    raw = decompress_stream(ole.openstream("VBA/Accents").read())
    assert raw == ('Attribute VB_Name = "Accents"\r\n'
                   + source.replace("\n", "\r\n") + "\r\n").encode("cp1252")
    assert macros(data)["VBA/Accents"][1] == raw.decode("cp1252")


def test_source_normalization():
    lf = "Sub A()\n  x = 1\nEnd Sub\n"
    variants = [lf, lf.replace("\n", "\r\n"), lf.replace("\n", "\r"),
                lf.rstrip("\n"), "\ufeff" + lf]
    builds = {build_vba_project({"M": v}) for v in variants}
    assert len(builds) == 1
    with pytest.raises(ValueError):
        build_vba_project({"M": 'Attribute VB_Name = "M"\nSub A()\nEnd Sub\n'})
    with pytest.raises(ValueError):
        build_vba_project({"M": "' \u4e2d\n"})  # not in cp1252
    for bad in ("1st", "with space", "dir", "_VBA_PROJECT", "x" * 32):
        with pytest.raises(ValueError):
            build_vba_project({bad: ""})
    with pytest.raises(ValueError):
        build_vba_project({"M": ""}, document_modules={"m": "worksheet"})
    with pytest.raises(ValueError):
        build_vba_project({}, document_modules={"Sheet1": "chart"})


def test_document_module_with_code():
    code = "Private Sub Workbook_Open()\nEnd Sub\n"
    data = build_vba_project({}, document_modules={
        "ThisWorkbook": ("workbook", code), "Sheet1": "worksheet"})
    found = macros(data)
    text = found["VBA/ThisWorkbook"][1]
    assert check_document_module(text, "ThisWorkbook", "workbook") == code.replace("\n", "\r\n")
    assert check_document_module(found["VBA/Sheet1"][1], "Sheet1", "worksheet") == ""


def test_large_module_uses_regular_sectors():
    # A module whose compressed stream is >= 4096 bytes lives outside the
    # mini stream; a 20 kB one also spans several compression chunks.
    rng = random.Random(7)
    lines = ["Public Sub Big()"]
    for i in range(900):
        word = "".join(rng.choice(string.ascii_letters) for _ in range(12))
        lines.append(f"    ' {i} {word} {rng.random():.12f}")
    lines.append("End Sub")
    source = "\n".join(lines) + "\n"
    data = build_vba_project({"Big": source, "Small": "Sub S()\nEnd Sub\n"})
    ole = olefile.OleFileIO(data, raise_defects=olefile.DEFECT_INCORRECT)
    assert ole.get_size("VBA/Big") >= 4096
    assert ole.get_size("VBA/Small") < 4096
    found = macros(data)
    assert found["VBA/Big"][1] == 'Attribute VB_Name = "Big"\r\n' + source.replace("\n", "\r\n")


# ---------------------------------------------------------------------------
# The compound file and the project streams
# ---------------------------------------------------------------------------

def test_olefile_strict_parse(project_bin):
    assert project_bin[:8] == bytes.fromhex("D0CF11E0A1B11AE1")
    assert len(project_bin) % 512 == 0
    ole = olefile.OleFileIO(project_bin, raise_defects=olefile.DEFECT_INCORRECT)
    assert sorted(ole.listdir(streams=True, storages=False)) == sorted([
        ["PROJECT"], ["PROJECTwm"], ["VBA", "dir"], ["VBA", "_VBA_PROJECT"],
        ["VBA", "ThisWorkbook"], ["VBA", "Sheet1"], ["VBA", "Sheet2"],
        ["VBA", "Animation"]])
    assert ole.listdir(streams=False, storages=True) == [["VBA"]]
    assert ole.openstream("VBA/_VBA_PROJECT").read() == bytes.fromhex("CC61FFFF000100")
    for entry in ole.direntries:
        if entry is not None:
            assert entry.createTime == 0 and entry.modifyTime == 0
            assert entry.clsid in ("", "00000000-0000-0000-0000-000000000000")


def _cfb_key(name: str):
    return (len(name), name.upper())


def test_directory_trees_are_red_black_search_trees(project_bin):
    ole = olefile.OleFileIO(project_bin, raise_defects=olefile.DEFECT_INCORRECT)
    entries = ole.direntries
    NOSTREAM = 0xFFFFFFFF

    def walk(sid):
        """(sorted names, black height) of the subtree at sid."""
        if sid == NOSTREAM:
            return [], 1
        e = entries[sid]
        left, bh_left = walk(e.sid_left)
        right, bh_right = walk(e.sid_right)
        assert bh_left == bh_right, "black heights differ"
        if e.color == 0:  # red: children black
            for child in (e.sid_left, e.sid_right):
                assert child == NOSTREAM or entries[child].color == 1
        for name in left:
            assert _cfb_key(name) < _cfb_key(e.name)
        for name in right:
            assert _cfb_key(name) > _cfb_key(e.name)
        return left + [e.name] + right, bh_left + (e.color == 1)

    storages = [e for e in entries if e is not None and e.entry_type in (1, 5)]
    assert len(storages) == 2
    for storage in storages:
        root = entries[storage.sid_child]
        assert root.color == 1
        names, _ = walk(storage.sid_child)
        assert names == sorted(names, key=_cfb_key)


def test_project_stream(project_bin):
    ole = olefile.OleFileIO(project_bin)
    text = ole.openstream("PROJECT").read().decode("cp1252")
    assert text.endswith("\r\n") and "\n" not in text.replace("\r\n", "")
    lines = text.split("\r\n")
    assert lines[:9] == [
        'ID="{00000000-0000-0000-0000-000000000000}"',
        "Document=ThisWorkbook/&H00000000",
        "Document=Sheet1/&H00000000",
        "Document=Sheet2/&H00000000",
        "Module=Animation",
        'Name="VBAProject"',
        'HelpContextID="0"',
        'VersionCompatible32="393222000"',
        lines[8],
    ]
    fields = dict(line.split("=", 1) for line in lines[8:11])
    proj_key = sum(b"{00000000-0000-0000-0000-000000000000}") & 0xFF
    expected = {"CMG": b"\x00\x00\x00\x00", "DPB": b"\x00", "GC": b"\xff"}
    for key, data in expected.items():
        value = fields[key].strip('"')
        assert value == value.upper()
        assert _spec_decrypt(bytes.fromhex(value)) == (proj_key, data), key
    assert lines[11:] == [
        "", "[Host Extender Info]",
        "&H00000001={3832D640-CF90-11CF-8E43-00A0C911005A};VBE;&H00000000",
        "", "[Workspace]",
        "ThisWorkbook=0, 0, 0, 0, C", "Sheet1=0, 0, 0, 0, C",
        "Sheet2=0, 0, 0, 0, C", "Animation=0, 0, 0, 0, C", ""]
    wm = ole.openstream("PROJECTwm").read()
    expected_wm = b"".join(n.encode() + b"\0" + n.encode("utf-16-le") + b"\0\0"
                           for n in ("ThisWorkbook", "Sheet1", "Sheet2", "Animation"))
    assert wm == expected_wm + b"\0\0"


def _spec_decrypt(enc: bytes):
    """[MS-OVBA] 2.4.3.3 Decryption, written out again for the test."""
    seed = enc[0]
    assert enc[1] ^ seed == 2
    proj_key = enc[2] ^ seed
    u1, e1, e2 = proj_key, enc[2], enc[1]
    out = []
    for b in enc[3:]:
        d = b ^ ((e2 + u1) & 0xFF)
        out.append(d)
        e2, e1, u1 = e1, b, d
    out = bytes(out[(seed & 6) // 2:])
    length = struct.unpack("<I", out[:4])[0]
    assert length == len(out) - 4
    return proj_key, out[4:]


def test_dir_stream_records(project_bin):
    ole = olefile.OleFileIO(project_bin)
    raw = ole.openstream("VBA/dir").read()
    d = decompress(raw)
    assert d == decompress_stream(raw)
    assert d[:10] == struct.pack("<HII", 0x0001, 4, 1)  # SYSKIND Win32
    assert STDOLE.encode() in d
    assert d.endswith(struct.pack("<HI", 0x0010, 0))
    assert d.count(struct.pack("<HI", 0x002B, 0)) == 4  # four module records
    project = VBA_Parser("vbaProject.bin", data=project_bin, relaxed=False)
    try:
        list(project.extract_all_macros())
    finally:
        project.close()


STDOLE = ("*\\G{00020430-0000-0000-C000-000000000046}#2.0#0#"
          "C:\\Windows\\System32\\stdole2.tlb#OLE Automation")


def test_deterministic():
    a = build_vba_project({"Animation": animation_source()}, document_modules=DOCUMENTS)
    b = build_vba_project({"Animation": animation_source()},
                          document_modules=dict(DOCUMENTS))
    assert a == b
    c = build_vba_project({"Animation": animation_source() + "' x\n"},
                          document_modules=DOCUMENTS)
    assert c != a


# ---------------------------------------------------------------------------
# Compression ([MS-OVBA] 2.4.1)
# ---------------------------------------------------------------------------

def _round_trip_inputs():
    rng = random.Random(20240229)
    src = animation_source().encode("cp1252")
    words = [b"Cells", b"(Line, ", b"3)", b" = ", b"Range", b"DoEvents",
             b"\r\n", b"    ", b"'", b"Next", b"For ", b"13 To 513"]
    return {
        "empty": b"",
        "one": b"a",
        "three": b"abc",
        "aaaa 20k": b"a" * 20000,
        "abc 20k": b"abc" * 7000,
        "period 37": (bytes(range(37)) * 600)[:20000],
        "source x12": src * 12,
        "4095": (b"x" * 4095),
        "4096": (b"xy" * 2048),
        "4097": (b"xyz" * 2000)[:4097],
        "words 20k": b"".join(rng.choice(words) for _ in range(4000))[:20000],
        "printable 20k": "".join(rng.choice(string.printable)
                                 for _ in range(20000)).encode(),
        "bytes 5 chunks": rng.randbytes(5 * 4096),
        "long then random": b"=" * 5000 + rng.randbytes(8000) + b"=" * 7000,
    }


@pytest.mark.parametrize("name", list(_round_trip_inputs()))
def test_compression_round_trip(name):
    data = _round_trip_inputs()[name]
    packed = compress(data)
    assert packed[0] == 1
    assert decompress(packed) == data
    assert decompress_stream(packed) == data  # oletools' decompressor
    # Long copies are used.  (A copy's maximum length shrinks from 4098 to
    # 18 bytes as the position in the chunk grows, so the ratio varies.)
    bound = {"aaaa 20k": 100, "abc 20k": 100, "period 37": 4, "source x12": 2}
    if name in bound:
        assert len(packed) < len(data) // bound[name]


# [MS-OVBA] 3.2.1 and 3.2.2: the spec's examples, compressed by "an
# interoperable implementation of the algorithm".
SPEC_EXAMPLES = [
    (b"abcdefghijklmnopqrstuv.",
     "01 19 B0 00 61 62 63 64 65 66 67 68 00 69 6A 6B 6C 6D 6E 6F 70 00 71 72"
     " 73 74 75 76 2E"),
    (b"#aaabcdefaaaaghijaaaaaklaaamnopqaaaaaaaaaaaarstuvwxyzaaa",
     "01 2F B0 00 23 61 61 61 62 63 64 65 82 66 00 70 61 67 68 69 6A 01 38 08"
     " 61 6B 6C 00 20 6D 6E 6F 70 06 71 02 70 04 00 72 73 74 75 76 10 77 78 79"
     " 7A 00 2C"),
    # one literal, then one copy token: offset 1, length 72 (0x0045)
    (b"a" * 73, "01 03 B0 02 61 45 00"),
]


@pytest.mark.parametrize("plain, packed", SPEC_EXAMPLES)
def test_compression_matches_spec_examples(plain, packed):
    assert compress(plain) == bytes.fromhex(packed)
    assert decompress(bytes.fromhex(packed)) == plain


def test_compression_chunks():
    # 20000 random printable bytes: 4 chunks that cannot be compressed are
    # stored raw, the last (3616 bytes) compressed.
    rng = random.Random(1234)
    data = "".join(rng.choice(string.printable) for _ in range(20000)).encode()
    packed = compress(data)
    pos, flags = 1, []
    while pos < len(packed):
        header = struct.unpack_from("<H", packed, pos)[0]
        assert (header >> 12) & 7 == 0b011
        flags.append(header >> 15)
        pos += (header & 0xFFF) + 3
    assert pos == len(packed)
    assert flags == [0, 0, 0, 0, 1]


def test_raw_last_chunk_is_padded_as_the_spec_says():
    data = random.Random(5).randbytes(4000)  # incompressible, < 4096
    packed = compress(data)
    assert struct.unpack_from("<H", packed, 1)[0] == 0x3FFF
    assert decompress(packed) == data + bytes(96)
    assert decompress_stream(packed) == data + bytes(96)


def test_copy_token_help_agrees_with_oletools():
    for difference in range(1, 4097):
        _, _, bit_count, max_len = copytoken_help(difference, 0)
        assert compression.copy_token_help(difference) == (bit_count, max_len)
    assert compression.copy_token_help(1) == (4, 4098)
    assert compression.copy_token_help(4095) == (12, 18)


def test_decompressor_rejects_garbage():
    with pytest.raises(ValueError):
        decompress(b"\x02\x00\x00")
    with pytest.raises(ValueError):
        decompress(b"\x01\x00\x00")  # bad chunk signature


# ---------------------------------------------------------------------------
# LibreOffice end to end
# ---------------------------------------------------------------------------

def _uv(i):
    t = i * 0.04
    return t, 5 * math.exp(-0.1 * t) * math.cos(5.18 * t), \
        -5 * math.exp(-0.1 * t) * 5.18 * math.sin(5.18 * t)


@pytest.fixture(scope="module")
def xlsm(tmp_path_factory, project_bin):
    """A small workbook for the macro, its cells where the layout (and so the macro) puts them:
    t, u, v on MassSpring, a different x', y', z' on TimeState, stale animation data."""
    path = tmp_path_factory.mktemp("xlsm") / "animation.xlsm"
    wb = xlsxwriter.Workbook(str(path))
    wb.add_vba_project(io.BytesIO(project_bin), is_stream=True)
    wb.set_vba_name("ThisWorkbook")
    spring = wb.add_worksheet(MS.name)
    spring.set_vba_name("Sheet1")
    state = wb.add_worksheet(TS.name)
    state.set_vba_name("Sheet2")
    for i in range(MS_TAB.rows):
        t, u, v = _uv(i)
        for name, value in zip(("t", "u", "v"), (t, u, v)):
            spring.write_number(MS_TAB.cell(name, i), value)
        for name, value in zip(("x", "y", "z"), (t + 1000, -u, v * 2)):  # differs from sheet 1
            state.write_number(TS_TAB.cell(name, i), value)
        spring.write_number(MS_TAB.cell("anim_u", i), 99)  # stale animation data to clear
        state.write_number(TS_TAB.cell("anim_x", i), 99)
    spring.write_formula(MS.cells["time"], f"={MS_TAB.cell('t', 0)}")  # overwritten by the macro
    spring.insert_button(MS.cells["button"], {"macro": "Animate", "caption": "Animation"})
    wb.close()
    with zipfile.ZipFile(path) as z:
        assert z.read("xl/vbaProject.bin") == project_bin
        vml = z.read("xl/drawings/vmlDrawing1.vml").decode()
        assert "<x:FmlaMacro>[0]!Animate</x:FmlaMacro>" in vml
    return path


def _need_soffice():
    soffice = shutil.which("soffice")
    assert soffice, "LibreOffice (soffice) is required for this test"
    return soffice


def test_libreoffice_imports_project_and_binds_button(xlsm, tmp_path):
    soffice = _need_soffice()
    profile = tmp_path / "profile"
    rc, out, err = run_in_group(
        [soffice, "--headless", "--norestore", "--nolockcheck",
         f"-env:UserInstallation={profile.as_uri()}",
         "--convert-to", "ods", "--outdir", str(tmp_path), str(xlsm)],
        timeout=180)
    ods = tmp_path / "animation.ods"
    assert rc == 0 and ods.exists(), (out, err)
    ns = "{http://openoffice.org/2000/script}"
    with zipfile.ZipFile(ods) as z:
        names = set(z.namelist())
        modules = {}
        for name in ("Animation", "ThisWorkbook", "Sheet1", "Sheet2"):
            part = f"Basic/VBAProject/{name}.xml"
            assert part in names
            root = ET.fromstring(z.read(part))
            modules[name] = (root.get(ns + "moduleType"), root.text or "")
        content = z.read("content.xml").decode()
    kind, text = modules["Animation"]
    assert kind == "normal"
    assert "Option VBASupport 1" in text
    assert animation_source().replace("\r\n", "\n") in text
    for name in ("ThisWorkbook", "Sheet1", "Sheet2"):
        assert modules[name][0] == "document"
    assert ('xlink:href="vnd.sun.star.script:VBAProject.Animation.Animate'
            '?language=Basic&amp;location=document"') in content
    assert 'script:event-name="form:performaction"' in content


def test_libreoffice_runs_macro(xlsm, tmp_path):
    _need_soffice()
    tuv, anim_u, anim_state, xyz, anim_xyz, time, flag = (
        f"{MS.name}!{table_span(MS_TAB, 't', 'v')}",
        f"{MS.name}!{MS_TAB.span('anim_u')}",
        f"{MS.name}!{table_span(MS_TAB, 'anim_state_u', 'anim_state_v')}",
        f"{TS.name}!{table_span(TS_TAB, 'x', 'z')}",
        f"{TS.name}!{table_span(TS_TAB, 'anim_x', 'anim_z')}",
        f"{MS.name}!{MS.cells['time']}", f"{MS.name}!{MS.cells['flag']}")
    refs = [tuv, anim_u, anim_state, time, flag, xyz, anim_xyz]
    rc, out, err = run_in_group([uno_python(), str(UNO_HELPER), str(xlsm), MACRO_URL,
                                 str(tmp_path / "profile"), json.dumps(refs)], timeout=300)
    assert rc == 0, err[-3000:]
    result = json.loads(out.strip().splitlines()[-1])

    assert result["sheets"] == [MS.name, TS.name]
    assert "VBAProject" in result["basic_libraries"]
    assert "Animate" in result["basic_modules"]["Animation"]
    # The XlsxWriter button calls the macro.
    buttons = [b for b in result["buttons"] if b[2] == "Animation"]
    assert len(buttons) == 1 and buttons[0][0] == MS.name
    assert ["XActionListener", "actionPerformed", "Script", MACRO_URL] in buttons[0][3]

    btd = result[tuv]
    assert len(btd) == MS_TAB.rows
    assert result[anim_u] == [[row[1]] for row in btd]
    assert result[anim_state] == [[row[1], row[2]] for row in btd]
    assert result[anim_xyz] == result[xyz]
    assert result[xyz][0][0] == 1000.0
    assert result[time] == btd[-1][0] == pytest.approx(20.0)
    assert result[flag] == 1.0
    print(f"LibreOffice ran Animate in {result['macro_s']} s")
