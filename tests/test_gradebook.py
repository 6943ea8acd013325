"""What `xlbuild check` writes (issue 14, xlbuild/gradebook.py): the terminal table, feedback
texts, the Moodle / Canvas / plain gradebooks and the JSON report, from results built here by
hand, hostile names included.

The references: the files read back with the csv and json modules (never with gradebook's own
code), Moodle's grade-import form logic restated (grade/import/csv: the identifier column
chosen as the first header equal to a user field's label, a grade column as the header equal to
'<item name> (Real)'), and the project's own Canvas roster reader (a Canvas export's shape).
"""
from __future__ import annotations

import csv
import json
import os
import unicodedata
from pathlib import Path

import pytest

from xlbuild.classroom import roster
from xlbuild.classroom.roster import Student
from xlbuild.grading import feedback, report
from xlbuild.grading import gradebook as gb
from xlbuild.grading.results import Graded, TaskResult, Unchecked

TASKS = ("OMEGA_ALPHA", "TIME", "U", "V")
HYPERLINK = '=HYPERLINK("http://x")'
LONG = "L" * 200
CONTROL = "Eve\x1b[2J\x07\r\nEvil\u202e"  # terminal escape, bell, line break, right-to-left override
CANVAS = '''Student,ID,SIS User ID,SIS Login ID,Section,Spring workbook (4821)
    Points Possible,,,,,10.00
"Doe, Jane",1234,S001,jdoe@school.edu,Physics 101,
"Roe, Rick",1235,S002,rroe,Physics 102,
'''


def ok(name: str) -> TaskResult:
    return TaskResult(name, True)


def bad(name: str, cell: str | None, why: str) -> TaskResult:
    return TaskResult(name, False, cell, why)


WHY_V = "v written as u shifted by a row"
ADA = Graded(Path("in/s1_Ada.xlsx"), Student("s1", "Ada Lovelace", "ada@example.org"),
             (ok("OMEGA_ALPHA"), ok("TIME"), ok("U"), bad("V", "MassSpring!D14", WHY_V)))
HOSTILE = Graded(Path("in/evil.xlsx"), Student("../../x", HYPERLINK, "+cmd@x"),
                 (ok("OMEGA_ALPHA"), bad("TIME", "MassSpring!B14", "=1+1\x1b[31m red"), ok("U"), ok("V")),
                 ("the file's id is s1's\x1b[2J",))
NOBODY = Graded(Path("in/anon.xlsx"), None, (ok("U"), bad("V", None, "")))
UNCHECKED = [Unchecked(Path("in/notes.xlsx"), "not a spreadsheet"),
             Unchecked(Path("in/locked\n.xlsx"), "password-protected")]


def read_csv(path: Path) -> list[list[str]]:
    raw = path.read_bytes()
    assert raw.startswith(b"\xef\xbb\xbf") and b"\r\n" in raw  # UTF-8 with a BOM, CRLF, as classset
    with open(path, encoding="utf-8-sig", newline="") as f:
        return list(csv.reader(f))


def moodle_import(header: list[str], item: str) -> tuple[int, str, int | None]:
    """Moodle's grade import mapping form, restated: the identifier column is the first header
    equal to a user field's label (its 'mapfrom'/'mapto' auto-selection); the grade column is
    the header equal to '<item name> (Real)' (gradeexportcolumntype '{name} ({extra})')."""
    labels = {"Username": "username", "ID number": "useridnumber", "Email address": "useremail"}
    mapfrom = next(i for i, h in enumerate(header) if h in labels)
    grade = next((i for i, h in enumerate(header) if h.strip() == f"{item} (Real)"), None)
    return mapfrom, labels[header[mapfrom]], grade


# -- Moodle -----------------------------------------------------------------------------------

def test_moodle_header_values_and_mapping(tmp_path):
    path = tmp_path / "moodle.csv"
    written, left = gb.write_grades(path, "moodle", [ADA, HOSTILE, NOBODY], "Spring workbook", max_points=10)
    rows = read_csv(path)
    assert ",".join(rows[0]) == "ID number,Email address,Assignment: Spring workbook (Real),Feedback"
    assert (written, left) == (2, [NOBODY.file]) and len(rows) == 3  # no student: cannot be imported
    # Moodle would map the rows by ID number and the third column to the assignment's grade
    assert moodle_import(rows[0], "Assignment: Spring workbook") == (0, "useridnumber", 2)
    assert rows[1][:3] == ["s1", "ada@example.org", "7.5"]  # 3 of 4 tasks, scaled to 10 points
    assert rows[1][3] == "3/4: V (MassSpring!D14: v written as u shifted by a row)"
    assert rows[2][:3] == ["../../x", "'+cmd@x", "7.5"]
    gb.write_grades(path, "moodle", [ADA], "Spring workbook")
    assert read_csv(path)[1][2] == "3"  # no max_points: the score itself


def test_moodle_feedback_is_one_printable_line_of_sane_length(tmp_path):
    why = "a long explanation\nwith a line break " * 100
    many = Graded(Path("m.xlsx"), Student("s9", "Max"), tuple(bad(t, "MassSpring!C14", why) for t in TASKS))
    path = tmp_path / "moodle.csv"
    gb.write_grades(path, "moodle", [many, HOSTILE], "A")
    rows = read_csv(path)
    assert rows[1][3].startswith("0/4: OMEGA_ALPHA (MassSpring!C14: a long explanation with a line break")
    assert len(rows[1][3]) <= 500 and rows[1][3].endswith("…")
    assert rows[2][3] == "3/4: TIME (MassSpring!B14: =1+1?[31m red); the file's id is s1's?[2J"
    assert all(c.isprintable() for row in rows for cell in row for c in cell)


# -- Canvas -----------------------------------------------------------------------------------

def manifest_student(s: roster.Student) -> Student:
    """The checker's Student for a roster student: its manifest row is our columns, then the
    roster's own (classset.manifest)."""
    row = {"id": s.id, "name": s.name, "email": s.email, "file": f"{s.id}.xlsx", **s.columns}
    return Student(s.id, s.name, s.email, columns=row)


def test_canvas_header_points_possible_and_the_rosters_own_values(tmp_path):
    jane, rick = (manifest_student(s) for s in roster.parse(CANVAS).students)
    graded = [Graded(Path("a.xlsx"), jane, (ok("U"), ok("V"))),
              Graded(Path("b.xlsx"), rick, (ok("U"), bad("V", "MassSpring!D14", "why"))),
              Graded(Path("c.xlsx"), Student("s7", "Plain Roster"), (bad("U", None, ""), bad("V", None, ""))),
              NOBODY]
    path = tmp_path / "canvas.csv"
    written, left = gb.write_grades(path, "canvas", graded, "Spring workbook (4821)")
    rows = read_csv(path)
    assert ",".join(rows[0]) == "Student,ID,SIS User ID,SIS Login ID,Section,Spring workbook (4821)"
    assert rows[1][0].strip() == "Points Possible" and rows[1][1:] == ["", "", "", "", "2"]
    assert rows[2] == ["Doe, Jane", "1234", "S001", "jdoe@school.edu", "Physics 101", "2"]
    assert rows[3] == ["Roe, Rick", "1235", "S002", "rroe", "Physics 102", "1"]
    assert rows[4] == ["Plain Roster", "s7", "", "", "", "0"]  # no Canvas columns: name and id
    assert (written, left) == (3, [NOBODY.file]) and len(rows) == 5
    # the file has a Canvas export's shape: the project's Canvas roster reader takes it as one
    back = roster.parse(path.read_text(encoding="utf-8-sig"))
    assert back.kind == "canvas" and [s.id for s in back.students] == ["1234", "1235", "s7"]
    gb.write_grades(path, "canvas", graded, "Spring workbook (4821)", max_points=10)
    assert [r[5] for r in read_csv(path)[1:4]] == ["10", "10", "5"]


# -- plain ------------------------------------------------------------------------------------

def test_plain_gradebook_keeps_the_file_without_a_student(tmp_path):
    path = tmp_path / "plain.csv"
    emilie = Student("s2", "Émilie du Châtelet", "e@x.org")
    other = Graded(Path("in/t.xlsx"), emilie, (ok("U"), ok("ROTATION")))
    written, left = gb.write_grades(path, "plain", [ADA, other, NOBODY], "ignored")
    rows = read_csv(path)
    assert rows[0] == ["id", "name", "email", "score", "max_score", "OMEGA_ALPHA", "TIME", "U", "V",
                       "ROTATION", "flags", "file"]
    assert rows[1] == ["s1", "Ada Lovelace", "ada@example.org", "3", "4", "1", "1", "1", "0", "", "",
                       os.fspath(ADA.file)]
    assert rows[2][:10] == ["s2", "Émilie du Châtelet", "e@x.org", "2", "2", "", "", "1", "", "1"]
    assert rows[3][:5] == ["", "", "", "1", "2"] and rows[3][-1] == os.fspath(NOBODY.file)
    assert (written, left) == (3, [])


def test_csv_injection_is_escaped_and_numbers_are_not(tmp_path):
    names = [HYPERLINK, "+SUM(A1)", "-2+3", "@cmd", "\t=x", "-5", "+3.5"]
    graded = [Graded(Path(f"{i}.xlsx"), Student(f"s{i}", n, n), (ok("U"),)) for i, n in enumerate(names)]
    for fmt in gb.FORMATS:
        path = tmp_path / f"{fmt}.csv"
        gb.write_grades(path, fmt, graded, "A (1)")
        cells = [c for row in read_csv(path) for c in row]
        assert not [c for c in cells if c.startswith(tuple("=+-@\t\r")) and c not in ("-5", "+3.5")], fmt
        assert "'" + HYPERLINK in cells and "-5" in cells and "+3.5" in cells, fmt
    assert "'" + HYPERLINK in read_csv(tmp_path / "canvas.csv")[2]  # the Student column
    assert "'+cmd@x" in read_csv(_written(tmp_path, "moodle", [HOSTILE]))[1]  # the email


def _written(tmp_path: Path, fmt: str, graded) -> Path:
    path = tmp_path / f"one-{fmt}.csv"
    gb.write_grades(path, fmt, graded, "A")
    return path


def test_unknown_format_and_bad_arguments_are_refused(tmp_path):
    path = tmp_path / "g.csv"
    for fmt in ("excel", "Moodle", ""):
        with pytest.raises(ValueError, match="format"):
            gb.write_grades(path, fmt, [ADA], "A")
    for points in (0, -1, float("nan"), float("inf"), True):
        with pytest.raises(ValueError, match="points"):
            gb.write_grades(path, "moodle", [ADA], "A", max_points=points)
    for name in ("", "  ", "two\nlines"):
        with pytest.raises(ValueError, match="assignment"):
            gb.write_grades(path, "canvas", [ADA], name)
    assert not path.exists() and list(tmp_path.iterdir()) == []


# -- feedback ---------------------------------------------------------------------------------

def test_feedback_text_names_the_wrong_cell_and_the_mistake():
    text = feedback.feedback_text(ADA)
    assert text.startswith("Hello Ada Lovelace,\n")
    assert "3 of 4 tasks right" in text
    assert f"V, the velocity v(t): the first wrong cell is MassSpring!D14: {WHY_V}." in text
    assert "- U, the displacement u(t): right." in text and "OMEGA_ALPHA" in text
    assert "About the file" not in text
    hostile = feedback.feedback_text(Graded(Path("x.xlsx"), Student("e", CONTROL), HOSTILE.tasks,
                                            HOSTILE.flags))
    assert "Hello Eve?[2J? Evil?," in hostile and "the file's id is s1's?[2J" in hostile
    assert all(c.isprintable() for line in hostile.splitlines() for c in line)
    assert "\x1b" not in hostile and "\r" not in hostile and "\u202e" not in hostile
    assert feedback.feedback_text(NOBODY).startswith("Hello,\n")


def test_feedback_files_stay_in_their_folder_and_are_distinct(tmp_path):
    names = ["../../x", "CON", "😀🎉", LONG, CONTROL, "/etc/passwd", "..", ""]
    ids = ["../../x", "CON", "😀", LONG, "s1", "/etc/passwd", "..", "s1"]
    graded = [Graded(Path(f"{i}.xlsx"), Student(sid, n), (ok("U"),))
              for i, (sid, n) in enumerate(zip(ids, names))]
    graded += [ADA, ADA, NOBODY, NOBODY]  # the same student's file twice; two files without one
    outside = tmp_path / "x.txt"
    folder = tmp_path / "deep" / "feedback"
    paths = feedback.write_feedback(folder, graded)
    assert len(paths) == len(graded) == len({p.name.casefold() for p in paths})
    assert sorted(os.listdir(folder)) == sorted(p.name for p in paths)  # nothing else, no temp file
    assert not outside.exists() and sorted(os.listdir(tmp_path)) == ["deep"]
    for p in paths:
        assert p.parent == folder and p.resolve().parent == folder.resolve()
        assert p.name.isascii() and p.suffix == ".txt" and len(p.name.encode()) < 120
        assert p.name.split(".")[0].split("_")[0].upper() not in ("CON", "PRN", "AUX", "NUL")
        assert not p.name.startswith(".")
        text = p.read_bytes().decode("utf-8")
        assert all(c.isprintable() for line in text.splitlines() for c in line)
    ada = [p.name for p in paths if "Ada" in p.name]
    assert ada == ["s1_Ada-Lovelace.txt", "s1_Ada-Lovelace-2.txt"]
    assert [p.name for p in paths[-2:]] == ["unidentified_anon.txt", "unidentified_anon-2.txt"]
    assert paths[0].read_text(encoding="utf-8") == feedback.feedback_text(graded[0])


def test_feedback_does_not_follow_a_planted_symlink(tmp_path):
    folder, target = tmp_path / "fb", tmp_path / "precious.txt"
    folder.mkdir()
    target.write_text("keep")
    (folder / "s1_Ada-Lovelace.txt").symlink_to(target)
    [path] = feedback.write_feedback(folder, [ADA])
    assert target.read_text() == "keep"
    assert not path.is_symlink() and path.read_text(encoding="utf-8").startswith("Hello Ada")


def test_a_failed_write_leaves_the_old_feedback_and_no_temporary_file(tmp_path, monkeypatch):
    [path] = feedback.write_feedback(tmp_path, [ADA])
    before = path.read_bytes()

    def fail(src, dst):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(os, "replace", fail)
    with pytest.raises(OSError):
        feedback.write_feedback(tmp_path, [HOSTILE, ADA])
    assert path.read_bytes() == before and os.listdir(tmp_path) == [path.name]


# -- the table --------------------------------------------------------------------------------

def test_table_shows_marks_scores_flags_and_unchecked_reasons():
    wide = Graded(Path("w.xlsx"), Student("s5", "王小明😀" + CONTROL + LONG), (ok("U"), ok("V")))
    lines = report.table([ADA, HOSTILE, NOBODY, wide], UNCHECKED, TASKS).splitlines()
    assert lines[0].split() == ["id", "name", *TASKS, "score", "flags"]
    assert lines[1].split() == ["s1", "Ada", "Lovelace", "✓", "✓", "✓", "✗", "3/4"]
    assert lines[2].split()[:2] == ["../../x", HYPERLINK] and "the file's id is s1's?[2J" in lines[2]
    assert lines[3].split() == ["?", "anon.xlsx", "·", "·", "✓", "✗", "1/2"]  # no student: the file
    assert lines[4].split()[:3] == ["s5", "王小明😀Eve?[2J?", "Evil?L…"]  # 24 columns: 王小明😀 are 8
    assert lines[5:] == ["in/notes.xlsx: not a spreadsheet", "in/locked .xlsx: password-protected"]
    assert all(c.isprintable() for line in lines for c in line)

    def column(line: str, text: str) -> int:  # terminal columns before `text`
        before = line[:line.index(text)]
        return sum(2 if unicodedata.east_asian_width(c) in "WF" else 1 for c in before)

    assert len({column(line, score) for line, score in zip(lines[1:5], ("3/4", "3/4", "1/2", "2/2"))}) == 1
    assert column(lines[4], "✓") == column(lines[0], "U")  # wide characters counted twice
    name = lines[4][column(lines[4], "王"):].split("  ")[0]
    assert sum(2 if unicodedata.east_asian_width(c) in "WF" else 1 for c in name) <= 24


def test_table_of_only_unchecked_files():
    assert report.table([], UNCHECKED[:1], TASKS) == "in/notes.xlsx: not a spreadsheet\n"
    assert report.table([], [], TASKS) == ""
    assert report.table([ADA], [], TASKS).endswith("3/4\n")  # every line ends: the CLI prints it as is


# -- JSON and determinism ---------------------------------------------------------------------

def test_json_round_trips_everything(tmp_path):
    path = tmp_path / "results.json"
    report.write_json(path, [ADA, NOBODY], UNCHECKED)
    data = json.loads(path.read_text(encoding="utf-8"))
    assert data == {
        "graded": [
            {"file": os.fspath(ADA.file), "score": 3, "max_score": 4, "flags": [], "submitted_by": None,
             "student": {"id": "s1", "name": "Ada Lovelace", "email": "ada@example.org"},
             "tasks": {"OMEGA_ALPHA": {"passed": True, "cell": None, "why": ""},
                       "TIME": {"passed": True, "cell": None, "why": ""},
                       "U": {"passed": True, "cell": None, "why": ""},
                       "V": {"passed": False, "cell": "MassSpring!D14", "why": WHY_V}}},
            {"file": os.fspath(NOBODY.file), "student": None, "score": 1, "max_score": 2, "flags": [],
             "submitted_by": None,
             "tasks": {"U": {"passed": True, "cell": None, "why": ""},
                       "V": {"passed": False, "cell": None, "why": ""}}},
        ],
        "unchecked": [{"file": "in/notes.xlsx", "reason": "not a spreadsheet"},
                      {"file": "in/locked\n.xlsx", "reason": "password-protected"}],
    }
    report.write_json(path, [HOSTILE], [])  # a stranger's text kept exactly, as JSON escapes it
    back = json.loads(path.read_text(encoding="utf-8"))["graded"][0]
    assert back["student"]["name"] == HYPERLINK and back["tasks"]["TIME"]["why"] == "=1+1\x1b[31m red"
    assert "\x1b" not in path.read_text(encoding="utf-8")
    text = path.read_text(encoding="utf-8")
    assert text.index('"file"') < text.index('"flags"') < text.index('"max_score"')  # sorted keys


def test_undecodable_file_names_do_not_break_the_files(tmp_path):
    odd = Graded(Path(os.fsdecode(b"caf\xe9.xlsx")), Student("s3", "Zoë"), (ok("U"),))
    report.write_json(tmp_path / "r.json", [odd], [Unchecked(Path("\udcff.xlsx"), "damaged")])
    data = json.loads((tmp_path / "r.json").read_bytes().decode("utf-8"))
    assert data["graded"][0]["file"] == "caf\ufffd.xlsx"
    gb.write_grades(tmp_path / "p.csv", "plain", [odd], "A")
    assert read_csv(tmp_path / "p.csv")[1][-1] == "caf?.xlsx"  # a byte that is no character
    assert "s3_Zoe.txt" in [p.name for p in feedback.write_feedback(tmp_path / "fb", [odd])]


def test_identical_input_gives_identical_bytes(tmp_path):
    graded = [ADA, HOSTILE, NOBODY, ADA]
    for run in ("a", "b"):
        out = tmp_path / run
        out.mkdir()
        for fmt in gb.FORMATS:
            gb.write_grades(out / f"{fmt}.csv", fmt, graded, "Spring (4821)", max_points=7)
        report.write_json(out / "r.json", graded, UNCHECKED)
        feedback.write_feedback(out / "fb", graded)

    def files(folder: Path) -> dict[str, bytes]:
        return {os.fspath(p.relative_to(folder)): p.read_bytes()
                for p in sorted(folder.rglob("*")) if p.is_file()}

    a, b = files(tmp_path / "a"), files(tmp_path / "b")
    assert a == b and len(a) == 3 + 1 + 4
    assert report.table(graded, UNCHECKED, TASKS) == report.table(list(graded), list(UNCHECKED), TASKS)
