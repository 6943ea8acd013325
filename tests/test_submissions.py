"""A platform's all-submissions zip, taken as it comes: each entry's submitter read from its name,
the zip opened through the gate (its spreadsheets inspected one by one, the rest reported), and
who the platform says handed a file in weighed against who the file says it is.

The entry names are written here from the platforms' rules (../shared/research/lms-formats.md,
read from moodle/moodle's mod/assign and instructure/canvas-lms's content_zipper.rb), never
taken from xlbuild: Moodle's full name with '_' turned into spaces and clean_filename's
characters (' among them) removed, '_<unique id>_assignsubmission_file' then a folder (4.1 and
later), the same with a trailing '_' (3.1 to 4.0), or the file glued on (flat); Canvas's
sortable name lower-cased without non-word characters, '_LATE' when late, '_<user id>_<attachment
id>_<file>', and 'anon_<id>' under anonymous grading.
"""
from __future__ import annotations

import io
import json
import re
import unicodedata
import zipfile
from pathlib import Path

import pytest
from students import model_student, write

from xlbuild.build import workbook
from xlbuild.classroom import manifest
from xlbuild.cli import main
from xlbuild.core.params import Params
from xlbuild.grading import check, gate
from xlbuild.grading.submissions import same_person, submitter


def moodle_prefix(full_name: str, unique_id: int, plugin: str = "file") -> str:
    """Moodle's entry prefix: clean_filename of the full name with '_' made spaces."""
    name = re.sub(r"[&<>\"`|':\\/]", "", full_name.replace("_", " "))
    return f"{name}_{unique_id}_assignsubmission_{plugin}"


def canvas_prefix(last: str, first: str, user_id: int, late: bool = False) -> str:
    """Canvas's: the sortable name 'Last, First' lower-cased, non-word characters removed."""
    name = re.sub(r"[^\w]", "", unicodedata.normalize("NFC", f"{last}, {first}").lower())
    return "_".join([name, *(["LATE"] if late else []), str(user_id)])


MOODLE_41 = moodle_prefix("Inês Côrte-Real", 7) + "/spring.xlsx"
MOODLE_3X = moodle_prefix("Seán O'Brien", 12) + "_/work/spring.xlsx"
MOODLE_FLAT = moodle_prefix("Ana_Maria Silva", 3) + "_spring.xlsx"
MOODLE_TEXT = moodle_prefix("Ana_Maria Silva", 3, "onlinetext") + "/onlinetext.html"
CANVAS_LATE = canvas_prefix("Doe", "Jane", 4321, late=True) + "_98765_spring.xlsx"
CANVAS_DUP = canvas_prefix("Doe", "Jane", 4321) + "_98766_spring-1.xlsx"
CANVAS_ANON = "anon_k3Xb9_98767_spring.xlsx"


@pytest.mark.parametrize("entry,platform,uid,name,late,file", [
    (MOODLE_41, "moodle", "7", "Inês Côrte-Real", False, "spring.xlsx"),
    (MOODLE_3X, "moodle", "12", "Seán OBrien", False, "spring.xlsx"),
    (MOODLE_FLAT, "moodle", "3", "Ana Maria Silva", False, "spring.xlsx"),
    (MOODLE_TEXT, "moodle", "3", "Ana Maria Silva", False, "onlinetext.html"),
    (CANVAS_LATE, "canvas", "4321", "doejane", True, "spring.xlsx"),
    ("doejane_late_4321_98765_spring.xlsx", "canvas", "4321", "doejane", True, "spring.xlsx"),
    (CANVAS_DUP, "canvas", "4321", "doejane", False, "spring-1.xlsx"),
    (CANVAS_ANON, "canvas", "k3Xb9", "", False, "spring.xlsx"),
    ("A1_Ana-Silva.xlsx", "", "", "", False, "A1_Ana-Silva.xlsx"),
    ("back/A1_Ana-Silva.xlsx", "", "", "", False, "A1_Ana-Silva.xlsx"),
])
def test_each_platforms_entry_names_its_submitter(entry, platform, uid, name, late, file):
    got = submitter(entry)
    assert (got.platform, got.id, got.name, got.late, got.file) == (platform, uid, name, late, file)
    assert got.plugin == ("onlinetext" if "onlinetext" in entry else "file" if platform else "")


@pytest.mark.parametrize("platform_name,roster_name,same", [
    ("doejane", "Jane Doe", True), ("doejane", "Doe, Jane", True), ("Jane Doe", "jane  DOE", True),
    ("Inês Côrte-Real", "Ines Corte Real", True), ("Seán OBrien", "Seán O'Brien", True),
    ("doejane", "John Doe", False), ("", "Jane Doe", False), ("janedoe", "Jane Doe", True),
])
def test_a_platforms_name_is_matched_to_the_rosters(platform_name, roster_name, same):
    assert same_person(platform_name, roster_name) is same


def _zip(path: Path, entries: dict[str, bytes]) -> Path:
    with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as z:
        for name, data in entries.items():
            z.writestr(name, data)
    return path


def test_the_gate_unpacks_spreadsheets_and_reports_the_rest(tmp_path):
    book = workbook.package(workbook.build(Params()))
    entries = {MOODLE_41: book, MOODLE_TEXT: b"<p>see my file</p>", "__MACOSX/._x": b"junk",
               moodle_prefix("Ana_Maria Silva", 3) + "/.DS_Store": b"junk", "empty/": b"",
               moodle_prefix("Bo Li", 9) + "/notes.pdf": b"%PDF-1.4"}
    out = tmp_path / "out"
    out.mkdir()
    kept, skipped = gate.unpack(_zip(tmp_path / "all.zip", entries), out)
    assert [k.entry for k in kept] == [MOODLE_41] and kept[0].path.read_bytes() == book
    assert kept[0].path.parent == out and kept[0].path.name.isascii()  # no name of the zip's
    reasons = {str(r.path.relative_to(tmp_path / "all.zip")): r.reason for r in skipped}
    assert reasons == {MOODLE_TEXT: "not a spreadsheet (.html): not graded",
                       moodle_prefix("Bo Li", 9) + "/notes.pdf": "not a spreadsheet (.pdf): not graded"}


def test_a_bad_submissions_zip_is_refused_in_one_line(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    bomb = io.BytesIO()
    with zipfile.ZipFile(bomb, "w", zipfile.ZIP_DEFLATED) as z:
        z.writestr(MOODLE_41, b"\0" * 150_000_000)  # deflates 1000 times
    (tmp_path / "bomb.zip").write_bytes(bomb.getvalue())
    (tmp_path / "text.zip").write_text("not a zip")
    for name, words in (("bomb.zip", "a zip bomb?"), ("text.zip", "not a zip of submissions (a text file)")):
        got = gate.unpack(tmp_path / name, out)
        assert isinstance(got, gate.Refused) and words in got.reason and "\n" not in got.reason, got
    assert list(out.iterdir()) == []


# -- the class: who handed in which file ----------------------------------------------------------

ROSTER = ("Student,ID,SIS User ID,SIS Login ID,Section\n"
          "\"Silva, Ana\",101,S1,ana,P1\n\"Costa, Bruno\",102,S2,bruno,P1\n\"Doe, Jane\",103,S3,jane,P1\n")


@pytest.fixture(scope="module")
def handed_in(tmp_path_factory):
    """A Canvas class of three: the exercise built for each, each student's own right answer
    (the model student), then the submissions as Canvas zips them: Ana's own file, late; Bruno
    hands in Ana's file as his; Jane's under anonymous grading."""
    root = tmp_path_factory.mktemp("platform")
    (root / "roster.csv").write_text(ROSTER, encoding="utf-8")
    assert main(["class", str(root / "roster.csv"), "-o", str(root / "set"), "--exercise"]) == 0
    rows = {e.columns["ID"]: e for e in manifest.read(root / "set" / "manifest.csv")}
    done = {}
    for uid, e in rows.items():
        p = Params(**{n: float(e.columns[n]) for n in ("m", "c", "k", "u0", "v0", "dt")})
        fin = write(root / f"fin-{uid}.xlsx", workbook.build(p))
        done[uid] = model_student(fin, root / "set" / e.file, root / f"done-{uid}.xlsx").read_bytes()
    entries = {canvas_prefix("Silva", "Ana", 101, late=True) + "_9001_" + rows["101"].file: done["101"],
               canvas_prefix("Costa", "Bruno", 102) + "_9002_" + rows["102"].file: done["101"],
               "anon_Zq81x_9003_mine.xlsx": done["103"],
               canvas_prefix("Doe", "Jane", 103) + "_9004_text.html": b"<p>hi</p>"}
    archive = _zip(root / "course-spring submissions.zip", entries)
    graded, unchecked = check.grade_files([archive], manifest.read(root / "set" / "manifest.csv"))
    return root, archive, {g.file.name: g for g in graded}, unchecked, rows


def test_the_zip_is_graded_file_by_file_under_the_platforms_names(handed_in):
    root, archive, graded, unchecked, rows = handed_in
    assert set(graded) == {canvas_prefix("Silva", "Ana", 101, late=True) + "_9001_" + rows["101"].file,
                           canvas_prefix("Costa", "Bruno", 102) + "_9002_" + rows["102"].file,
                           "anon_Zq81x_9003_mine.xlsx"}
    assert all(g.file.parent == archive for g in graded.values())
    assert [(u.file.name, u.reason) for u in unchecked] == [
        (canvas_prefix("Doe", "Jane", 103) + "_9004_text.html", "not a spreadsheet (.html): not graded")]


def test_a_late_submission_is_flagged(handed_in):
    _, _, graded, _, rows = handed_in
    ana = next(g for g in graded.values() if g.submitter and g.submitter.id == "101")
    assert ana.student.id == rows["101"].id and ana.score == ana.max_score == 11
    assert ana.submitter.late and "handed in late (Canvas)" in ana.flags


def test_a_file_handed_in_by_one_student_but_prepared_for_another_is_flagged_and_graded_for_the_one(
        handed_in):
    """Bruno hands in Ana's file: the grade is Bruno's (never Ana's, whose work it is), flagged;
    Ana's own row is her own file's."""
    _, _, graded, _, rows = handed_in
    bruno = next(g for g in graded.values() if g.submitter and g.submitter.id == "102")
    assert bruno.student.id == rows["102"].id
    assert any(f.startswith(f"handed in by {rows['102'].id} (Canvas), but prepared for {rows['101'].id}")
               for f in bruno.flags), bruno.flags
    assert [g.student.id for g in graded.values()].count(rows["101"].id) == 1


def test_an_anonymous_submission_keeps_the_files_own_student(handed_in):
    """Anonymous grading names nobody: the file's own properties say whose it is."""
    _, _, graded, _, rows = handed_in
    anon = graded["anon_Zq81x_9003_mine.xlsx"]
    assert anon.submitter.anonymous and anon.submitter.id == "Zq81x"
    assert anon.student.id == rows["103"].id and anon.flags == ()


def test_the_cli_checks_the_zip_and_the_json_says_who_handed_in(handed_in, tmp_path):
    root, archive, _, _, rows = handed_in
    out = tmp_path / "r.json"
    code = main(["check", str(archive), "--manifest", str(root / "set" / "manifest.csv"),
                 "--json", str(out), "--grades", str(tmp_path / "g.csv"), "--format", "canvas",
                 "--assignment", "Spring (77)"])
    assert code == 1  # the text entry could not be checked
    data = json.loads(out.read_text(encoding="utf-8"))
    by = {g["submitted_by"]["id"]: g for g in data["graded"]}
    assert by["101"]["submitted_by"] == {"platform": "canvas", "id": "101", "name": "silvaana", "late": True}
    assert by["102"]["student"]["id"] == rows["102"].id
    grades = (tmp_path / "g.csv").read_text(encoding="utf-8-sig").splitlines()
    assert len(grades) == 5  # header, Points Possible, then Ana, Bruno and Jane, a row each
