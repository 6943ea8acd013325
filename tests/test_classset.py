"""Class sets (issue 13): `xlbuild class ROSTER -o DIR` writes one workbook per student, a
manifest and a key; byte-identical rebuilds, no file changed by adding a student, the roster's
overrides, names that cannot escape DIR or collide, nothing half-written, and a sample of the
workbooks recalculated by LibreOffice equal to the key.

The references: the roster text written here, the document properties and cells read back
from the files by zipfile and openpyxl, and LibreOffice's own recalculation of the formulas.
"""
from __future__ import annotations

import csv
import fcntl
import hashlib
import io
import os
import pty
import signal
import struct
import subprocess
import sys
import termios
import time
import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path

import batch
import pytest
import spreadsheets as ss
from workbooks import cached

from xlbuild.classroom import classset, manifest
from xlbuild.cli import main
from xlbuild.core import tasks as catalogue
from xlbuild.core.layout import MASS_SPRING as L
from xlbuild.core.layout import SHEETS

CANVAS = '''Student,ID,SIS User ID,SIS Login ID,Section,Spring workbook (4821)
    Points Possible,,,,,10.00
"Doe, Jane",1234,S001,jdoe@school.edu,Physics 101,
"Student, Test",9999,,,Physics 101,
"Roe, Rick",1235,S002,rroe,Physics 102,
'''
MOODLE = ("First name;Surname;ID number;Institution;Department;Email address;"
          "Assignment: Spring (Real)\n"
          "Ana;Silva;A1;IST;Física;ana@tecnico.pt;-\n"
          "João;Sá;A2;IST;Física;joao@tecnico.pt;-\n"
          "Inês;Côrte-Real;A3;IST;Física;ines@tecnico.pt;-\n")
PLAIN = "id,name,email\ns1,Ada Lovelace,ada@example.org\ns2,Émilie du Châtelet,emilie@example.org\n"
INPUTS = ("m", "c", "k", "u0", "v0", "dt")


def roster(tmp_path: Path, text: str, name: str = "roster.csv", bom: bool = False) -> Path:
    path = tmp_path / name
    path.write_bytes(("\ufeff" if bom else "").encode() + text.encode())
    return path


def build(capsys, *args) -> tuple[int, str, str]:
    code = main(["class", *map(str, args)])
    out, err = capsys.readouterr()
    return code, out, err


def rows(path: Path) -> list[dict[str, str]]:
    with open(path, encoding="utf-8-sig", newline="") as f:
        return list(csv.DictReader(f))


def digests(folder: Path) -> dict[str, str]:
    return {p.name: hashlib.sha256(p.read_bytes()).hexdigest() for p in sorted(folder.iterdir())}


def properties(path: Path) -> dict[str, str]:
    """The custom document properties, read from docProps/custom.xml by hand."""
    with zipfile.ZipFile(path) as z:
        root = ET.fromstring(z.read("docProps/custom.xml"))
    return {p.get("name"): "".join(p.itertext()) for p in root}


def test_a_canvas_export_gives_one_workbook_per_student_a_manifest_and_a_key(tmp_path, capsys):
    out = tmp_path / "set"
    code, stdout, err = build(capsys, roster(tmp_path, CANVAS), "-o", out, "--seed", 5)
    assert code == 0, err
    assert err == "" and stdout.count("\n") == 1 and "2 finished workbooks" in stdout
    manifest = rows(out / "manifest.csv")
    assert [r["id"] for r in manifest] == ["1234", "1235"]  # no Points Possible, no test student
    assert sorted(p.name for p in out.iterdir()) == sorted(
        ["manifest.csv", "key.csv", *(r["file"] for r in manifest)])
    assert list(manifest[0])[:13] == ["id", "name", "email", "file", "sha256", *INPUTS, "seed", "tasks"]
    first = manifest[0]
    assert (first["name"], first["email"], first["seed"]) == ("Doe, Jane", "jdoe@school.edu", "5")
    # every roster column carried through, with the roster's own values (a grade export needs them)
    assert (first["Student"], first["SIS User ID"], first["Section"], manifest[1]["Section"]) == (
        "Doe, Jane", "S001", "Physics 101", "Physics 102")
    assert "Spring workbook (4821)" in first
    for r in manifest:
        path = out / r["file"]
        assert hashlib.sha256(path.read_bytes()).hexdigest() == r["sha256"]
        values = cached(path)[L.name]
        assert [values[L.cells[n]] for n in INPUTS] == [float(r[n]) for n in INPUTS]
    key = rows(out / "key.csv")
    assert [k["id"] for k in key] == ["1234", "1235"] and key[0]["regime"] == "under-damped"
    assert {"omega", "alpha", "zeta", "period", "t1", "u(t1)", "v(t1)", "u(t4)"} <= set(key[0])


def test_a_semicolon_moodle_export_with_a_bom_and_a_plain_roster(tmp_path, capsys):
    for text, bom, ids in ((MOODLE, True, ["A1", "A2", "A3"]), (PLAIN, False, ["s1", "s2"])):
        out = tmp_path / f"set-{ids[0]}"
        code, _, err = build(capsys, roster(tmp_path, text, f"{ids[0]}.csv", bom), "-o", out)
        assert code == 0, err
        manifest = rows(out / "manifest.csv")
        assert [r["id"] for r in manifest] == ids
        assert len(list(out.glob("*.xlsx"))) == len(ids)
    moodle = rows(tmp_path / "set-A1" / "manifest.csv")
    assert moodle[2]["name"] == "Inês Côrte-Real" and moodle[2]["Department"] == "Física"
    assert moodle[2]["file"] == "A3_Ines-Corte-Real.xlsx"
    params = {tuple(r[n] for n in INPUTS) for r in moodle}
    assert len(params) == 3, "each student their own parameters"


def test_identity_is_in_the_document_properties_and_in_a_visible_cell(tmp_path, capsys):
    out = tmp_path / "set"
    assert build(capsys, roster(tmp_path, MOODLE), "-o", out, "--seed", 3)[0] == 0
    path = out / rows(out / "manifest.csv")[1]["file"]
    renamed = path.rename(tmp_path / "whatever.xlsx")  # found by its content, whatever its name
    props = properties(renamed)
    assert (props["xlbuild.student_id"], props["xlbuild.student_name"], props["xlbuild.seed"]) == (
        "A2", "João Sá", "3")
    shown = cached(renamed)[L.name][L.cells["prepared_for"]]
    assert "João Sá" in shown and "A2" in shown


def test_adding_a_student_changes_no_other_file_and_a_rebuild_is_byte_identical(tmp_path, capsys):
    first, again, more = tmp_path / "first", tmp_path / "again", tmp_path / "more"
    text = PLAIN + "s3,Lise Meitner,lise@example.org\n"
    assert build(capsys, roster(tmp_path, text), "-o", first, "--seed", 11)[0] == 0
    assert build(capsys, roster(tmp_path, text), "-o", again, "--seed", 11)[0] == 0
    assert digests(first) == digests(again)  # every workbook, the manifest and the key
    added = PLAIN.replace("s1,", "s0,Marie Curie,marie@example.org\ns1,") + \
        "s3,Lise Meitner,lise@example.org\ns4,Chien-Shiung Wu,wu@example.org\n"
    assert build(capsys, roster(tmp_path, added, "more.csv"), "-o", more, "--seed", 11)[0] == 0
    before, after = digests(first), digests(more)
    workbooks = {n for n in before if n.endswith(".xlsx")}
    assert len(workbooks) == 3 and all(after[n] == before[n] for n in workbooks)
    kept = {r["id"]: r for r in rows(first / "manifest.csv")}
    assert all(r == kept[r["id"]] for r in rows(more / "manifest.csv") if r["id"] in kept)
    assert build(capsys, roster(tmp_path, text), "-o", first, "--seed", 12)[0] == 0  # replaces it
    assert digests(first) != before and set(digests(first)) == set(before)


def test_one_worker_and_every_core_write_the_same_bytes(tmp_path):
    from xlbuild.classroom import roster as roster_module
    from xlbuild.classroom import variants

    tasks = tuple(t.name for t in catalogue.choose("OMEGA_ALPHA")[0])  # with U and V, which need it
    order = classset.Order(roster_module.parse(MOODLE), 2, variants.load_config(), tasks)
    one = classset.write(order, tmp_path / "one", workers=1)
    two = classset.write(order, tmp_path / "two", workers=2)
    assert one.sha256 == two.sha256 and digests(tmp_path / "one") == digests(tmp_path / "two")


def test_roster_overrides_replace_a_drawn_value_and_a_bad_one_is_refused(tmp_path, capsys):
    text = "id,name,m,k,c,u0\ns1,Ada,2.5,,,\ns2,Bob,,,,\ns3,Cy,,100,1,-2\n"
    out = tmp_path / "set"
    assert build(capsys, roster(tmp_path, text), "-o", out)[0] == 0
    manifest = {r["id"]: r for r in rows(out / "manifest.csv")}
    assert manifest["s1"]["m"] == "2.5" and manifest["s2"]["m"] != "2.5"
    assert (manifest["s3"]["k"], manifest["s3"]["c"], manifest["s3"]["u0"]) == ("100", "1", "-2")
    values = cached(out / manifest["s3"]["file"])[L.name]
    assert (values[L.cells["k"]], values[L.cells["c"]], values[L.cells["u0"]]) == (100, 1, -2)
    # an override giving another regime, or out of range, is one line naming the row
    for bad, names in (("s4,Dee,5.1,250,107.1,\n", "row 5 (id 's4'): regime over-damped"),
                       ("s4,Dee,-1,,,\n", "row 5 (id 's4'): column m: --m (mass) must be")):
        target = tmp_path / "refused"
        code, stdout, err = build(capsys, roster(tmp_path, text + bad, "bad.csv"), "-o", target)
        assert (code, stdout) == (2, "") and err.count("\n") == 1 and names in err, err
        assert not target.exists()


BAD_ROSTERS = [
    ("name,email\nAda,ada@x\n", "row 1: no id column"),
    ("id,name\ns1,Ada\ns1,Bob\n", "row 3: id 's1' is on row 2 too"),
    ("id,name\ns1,Ada\nS1,Bob\n", "differ only in case"),
    ("id,name\ns1,Ada\n,Bob\n", "row 3: empty id"),
    ("id,name\n", "no student in the roster"),
]


@pytest.mark.parametrize("text,names", BAD_ROSTERS, ids=[n for _, n in BAD_ROSTERS])
def test_a_bad_roster_is_one_line_naming_the_row_and_nothing_is_written(tmp_path, capsys, text, names):
    out = tmp_path / "set"
    code, stdout, err = build(capsys, roster(tmp_path, text), "-o", out)
    assert (code, stdout) == (2, "") and err.count("\n") == 1 and names in err, err
    assert err.startswith("xlbuild: error: ") and not out.exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["roster.csv"], "no temporary folder left"


def test_unreadable_rosters_and_bad_options_are_refused(tmp_path, capsys):
    binary = tmp_path / "photo.csv"
    binary.write_bytes(b"\x89PNG\r\n\x1a\n\x00\x00\xff\xfe")
    latin = tmp_path / "latin1.csv"
    latin.write_bytes("id,name\ns1,Jos\xe9\n".encode("latin-1"))
    plain = roster(tmp_path, PLAIN)
    for args, names in (([tmp_path / "missing.csv"], "cannot read the roster"),
                        ([tmp_path], "cannot read the roster"),
                        ([binary], "not UTF-8"), ([latin], "row 2: not UTF-8"),
                        ([plain, "--seed", "-1"], "--seed must be a whole number"),
                        ([plain, "--seed", "1e3"], "--seed must be a whole number"),
                        ([plain, "--tasks", "U"], "--tasks needs --exercise"),
                        ([plain, "--exercise", "--tasks", "NOPE"], "--tasks: unknown task"),
                        ([plain, "--config", tmp_path / "none.toml"], "cannot read the config")):
        code, stdout, err = build(capsys, *args, "-o", tmp_path / "set")
        assert (code, stdout) == (2, "") and err.count("\n") == 1 and names in err, (args, err)
        assert not (tmp_path / "set").exists()
    with pytest.raises(SystemExit) as e:  # -o is required
        main(["class", str(plain)])
    assert e.value.code == 2 and "-o/--output" in capsys.readouterr().err


def test_a_folder_holding_other_files_is_refused_and_an_earlier_set_replaced(tmp_path, capsys):
    plain = roster(tmp_path, PLAIN)
    mine = tmp_path / "my documents"
    mine.mkdir()
    (mine / "thesis.docx").write_bytes(b"years of work")
    code, _, err = build(capsys, plain, "-o", mine)
    assert code == 2 and "holds 'thesis.docx'" in err and "not part of an earlier class set" in err
    assert sorted(p.name for p in mine.iterdir()) == ["thesis.docx"]
    a_file = tmp_path / "notes.txt"
    a_file.write_text("x")
    assert build(capsys, plain, "-o", a_file)[0] == 2 and a_file.read_text() == "x"
    assert build(capsys, plain, "-o", tmp_path / "no" / "such" / "parent")[0] == 2
    out = tmp_path / "set"
    assert build(capsys, plain, "-o", out)[0] == 0
    (out / "stray.xlsx").write_bytes(b"someone else's")  # not in the manifest: not ours
    code, _, err = build(capsys, plain, "-o", out)
    assert code == 2 and "stray.xlsx" in err
    (out / "stray.xlsx").unlink()
    (out / "manifest.csv").write_text("a forged manifest listing thesis.docx\n")
    assert build(capsys, plain, "-o", out)[0] == 2  # a manifest we did not write makes nothing ours


def test_a_failure_half_way_leaves_no_half_set_and_the_earlier_set_intact(tmp_path, capsys,
                                                                          monkeypatch):
    text = PLAIN + "s3,Lise Meitner,lise@example.org\n"
    out = tmp_path / "set"
    assert build(capsys, roster(tmp_path, text), "-o", out)[0] == 0
    earlier = digests(out)
    built = []
    real = classset.build_one

    def failing(job):
        if len(built) == 2:
            raise OSError(28, "No space left on device")
        built.append(job)
        return real(job)

    monkeypatch.setattr(classset, "build_one", failing)
    monkeypatch.setattr(os, "cpu_count", lambda: 1)  # in this process, so the patch applies
    code, stdout, err = build(capsys, roster(tmp_path, text), "-o", out, "--seed", 9)
    assert (code, stdout) == (2, "") and "No space left on device" in err and len(built) == 2
    assert digests(out) == earlier
    assert sorted(p.name for p in tmp_path.iterdir()) == ["roster.csv", "set"], "temp folder removed"


def test_ctrl_c_half_way_leaves_the_earlier_set_and_no_temporary_folder(tmp_path):
    """SIGINT to the whole process group, as a terminal sends it, once some workbooks of the
    new set exist: one line, exit 130, the earlier set as it was."""
    text = "id,name\n" + "".join(f"s{i:03d},Student {i}\n" for i in range(40))
    path = roster(tmp_path, text)
    cmd = [sys.executable, "-m", "xlbuild", "class", str(path), "-o", "set"]
    first = subprocess.run([*cmd, "--seed", "1"], cwd=tmp_path, capture_output=True, timeout=300)
    assert first.returncode == 0, first.stderr
    earlier = digests(tmp_path / "set")
    child = subprocess.Popen([*cmd, "--seed", "2"], cwd=tmp_path, start_new_session=True,
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 120
    while not any(len(list(d.glob("*.xlsx"))) >= 3 for d in tmp_path.glob(".set.xlbuild-*")):
        assert child.poll() is None and time.monotonic() < deadline, "the set finished first"
        time.sleep(0.02)
    os.killpg(child.pid, signal.SIGINT)
    stdout, stderr = child.communicate(timeout=60)
    assert child.returncode == 130 and stdout == "", stderr
    assert stderr.splitlines() == ["xlbuild: interrupted: 'set' is as it was"], stderr
    assert digests(tmp_path / "set") == earlier
    assert sorted(p.name for p in tmp_path.iterdir()) == ["roster.csv", "set"]


HOSTILE = [
    ("../../x", "../../x"), ("CON", "CON"), ("nul.txt", "😀🎉"), ("a b", "Ünïcödé " * 30),
    ("a/b", "../../etc/passwd"), ("a\\b", "CON"), ("x" * 100, "y" * 200), (".hidden", "."),
    ("lpt1", "lpt1"), ("ends.", "=HYPERLINK(\"http://evil\")"), ("-rf", "-rf"), ("A_1", "Ada"),
    ("A", "1_Ada"),
]


def test_hostile_ids_and_names_never_leave_dir_or_collide(tmp_path, capsys):
    buf = io.StringIO()
    csv.writer(buf).writerows([("id", "name"), *HOSTILE])
    text = buf.getvalue()
    out = tmp_path / "set"
    code, _, err = build(capsys, roster(tmp_path, text), "-o", out)
    assert code == 0, err
    files = [r["file"] for r in rows(out / "manifest.csv")]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["roster.csv", "set"]  # nothing outside
    assert len({f.casefold() for f in files}) == len(HOSTILE), "no two one file, even by case"
    reserved = {"con", "prn", "aux", "nul", *(f"{d}{i}" for d in ("com", "lpt") for i in range(10))}
    for f in files:
        assert (out / f).is_file() and f.isascii() and "/" not in f and "\\" not in f
        assert not f.startswith((".", "-")) and len(f.encode()) <= 100
        assert f.split(".")[0].casefold() not in reserved and set(f) <= set(
            "abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789.-_+"), f
    listed = [e.columns for e in manifest.read(out / "manifest.csv")]
    assert [(r["id"], r["name"]) for r in listed] == [(i, n.strip()) for i, n in HOSTILE]
    with open(out / "manifest.csv", encoding="utf-8-sig", newline="") as f:  # no cell starts a formula
        starts = [c for row in csv.reader(f) for c in row if c.startswith(("=", "+", "-", "@"))]
    assert starts and all(_is_number(c) for c in starts), starts  # v0 = -2.3 stays a number
    evil = next(r for r in listed if r["id"] == "ends.")
    assert properties(out / evil["file"])["xlbuild.student_name"] == '=HYPERLINK("http://evil")'
    shown = cached(out / evil["file"])[L.name][L.cells["prepared_for"]]
    assert shown.startswith("Prepared for =HYPERLINK") and isinstance(shown, str)  # a text, not a formula


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def test_the_exercise_set_records_its_tasks_and_holds_the_tasks_sheet(tmp_path, capsys):
    out = tmp_path / "set"
    code, _, err = build(capsys, roster(tmp_path, PLAIN), "-o", out, "--exercise", "--tasks", "U",
                         "--macros")
    assert code == 0 and "takes PROJECTION along" in err  # the sheet-2 projection reads u
    manifest = rows(out / "manifest.csv")
    assert manifest[0]["tasks"] == "U,PROJECTION" and manifest[0]["file"].endswith(".xlsm")
    values = cached(out / manifest[0]["file"])
    u = L.tables["table"].cell("u", 0)
    assert SHEETS["tasks"].name in values and values[L.name].get(u) is None  # left to the student
    assert values[L.name][L.cells["omega"]] > 0  # not a task: its formula is there


def test_a_progress_bar_only_on_a_terminal(tmp_path):
    plain = roster(tmp_path, PLAIN)
    leader, follower = pty.openpty()
    fcntl.ioctl(follower, termios.TIOCSWINSZ, struct.pack("HHHH", 24, 100, 0, 0))  # 100 columns
    r = subprocess.run([sys.executable, "-m", "xlbuild", "class", str(plain), "-o", "tty"],
                       cwd=tmp_path, stdout=subprocess.PIPE, stderr=follower, timeout=120)
    os.close(follower)
    seen = b""
    try:
        while chunk := os.read(leader, 65536):
            seen += chunk
    except OSError:  # the pty is closed once the child has gone
        pass
    os.close(leader)
    assert r.returncode == 0 and b"workbook" in seen and b"/2 " in seen, seen
    piped = subprocess.run([sys.executable, "-m", "xlbuild", "class", str(plain), "-o", "log"],
                           cwd=tmp_path, capture_output=True, text=True, timeout=120)
    assert piped.returncode == 0 and piped.stderr == "" and piped.stdout.count("\n") == 1


def test_a_sample_recalculated_in_libreoffice_equals_the_key(tmp_path, capsys):
    """Three students' workbooks, one with an override, recalculated by LibreOffice: ω, α, ζ,
    the period, the regime and u, v at the key's times are what key.csv says."""
    text = ("First name;Surname;ID number;Email address;k\n" "Ana;Silva;A1;ana@x.pt;\n"
            "João;Sá;A2;joao@x.pt;\n" "Inês;Côrte-Real;A3;ines@x.pt;75\n")
    out = tmp_path / "set"
    assert build(capsys, roster(tmp_path, text), "-o", out, "--seed", 4)[0] == 0
    key = rows(out / "key.csv")
    assert key[2]["k"] == "75"
    books = batch.libreoffice_batch([out / k["file"] for k in key])
    tab = L.tables["table"]
    for k, sheets in zip(key, books):
        got = sheets[L.name]
        for name, cell in (("omega", "omega"), ("alpha", "alpha"), ("zeta", "zeta"), ("period", "period")):
            assert ss.cell(got, L.cells[cell]) == pytest.approx(float(k[name]), rel=1e-6), (k["id"], name)
        assert ss.cell(got, L.cells["regime"]) == k["regime"]
        for i in range(1, 5):
            row = tab.first_row + round(float(k[f"t{i}"]) / float(k["dt"]))
            assert ss.cell(got, f"{tab.columns['t']}{row}") == pytest.approx(float(k[f"t{i}"]), abs=1e-9)
            for var in "uv":
                want = float(k[f"{var}(t{i})"])
                assert ss.cell(got, f"{tab.columns[var]}{row}") == pytest.approx(want, rel=1e-6, abs=1e-9), \
                    (k["id"], var, i)
