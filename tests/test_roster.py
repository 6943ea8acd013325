"""Rosters as teachers export them (issue 13, item 2): each form recognised from its header,
UTF-8 with or without BOM, comma or semicolon; every error one line naming the row."""
from __future__ import annotations

import pytest

from xlbuild.classroom.roster import parse, read
from xlbuild.core.errors import RosterError

CANVAS = '''Student,ID,SIS User ID,SIS Login ID,Section,Spring workbook (4821),Current Score
    Points Possible,,,,,10.00,
"Doe, Jane",1234,S001,jdoe@school.edu,Physics 101,8.00,80.00
"Student, Test",9999,,,Physics 101,,
"Roe, Rick",1235,S002,rroe,Physics 101,,
'''
MOODLE = ("First name;Surname;ID number;Institution;Department;Email address;"
          "Assignment: Spring (Real);Last downloaded from this course\n"
          "Ana;Silva;A1;IST;Física;ana@tecnico.pt;-;1765800000\n"
          "João;Sá;A2;IST;Física;joao@tecnico.pt;-;1765800000\n")
PLAIN = "id,name,email\ns1,Ada Lovelace,ada@example.org\ns2,Émilie du Châtelet,emilie@example.org\n"
NBGRADER = "id,first_name,last_name,email\nbitdiddle,Ben,Bitdiddle,ben@example.org\n"


def test_canvas_export_skips_points_possible_and_the_test_student():
    r = parse(CANVAS)
    assert r.kind == "canvas"
    assert [(s.id, s.name, s.email, s.row) for s in r.students] == [
        ("1234", "Doe, Jane", "jdoe@school.edu", 3), ("1235", "Roe, Rick", "", 5)]
    assert r.students[0].columns["SIS User ID"] == "S001"
    assert r.students[0].columns["Section"] == "Physics 101"  # carried through for the grades


def test_moodle_semicolon_export_with_bom(tmp_path):
    path = tmp_path / "grades.csv"
    path.write_bytes("\ufeff".encode() + MOODLE.encode("utf-8"))
    r = read(path)
    assert r.kind == "moodle" and r.header[0] == "First name"  # the BOM is not part of it
    assert [(s.id, s.name, s.email) for s in r.students] == [
        ("A1", "Ana Silva", "ana@tecnico.pt"), ("A2", "João Sá", "joao@tecnico.pt")]
    assert r.students[1].columns["Department"] == "Física"


def test_moodle_last_name_and_plain_and_nbgrader():
    r = parse("First name,Last name,ID number,Email address\nKim,Lee,7,kim@example.org\n")
    assert (r.kind, r.students[0].name, r.students[0].id) == ("moodle", "Kim Lee", "7")
    r = parse(PLAIN)
    assert r.kind == "plain" and [s.name for s in r.students] == ["Ada Lovelace", "Émilie du Châtelet"]
    r = parse(NBGRADER)
    assert (r.kind, r.students[0].id, r.students[0].name) == ("nbgrader", "bitdiddle", "Ben Bitdiddle")


def test_an_id_only_roster_and_blank_lines_and_spaces():
    r = parse("ID\n s1 \n\n,\ns2\n")
    assert [s.id for s in r.students] == ["s1", "s2"] and [s.row for s in r.students] == [2, 5]


@pytest.mark.parametrize("text, words", [
    ("name,email\nAda,ada@example.org\n", "row 1: no id column"),
    ("id,name\ns1,Ada\ns1,Bob\n", "row 3: id 's1' is on row 2 too"),
    ("id,name\ns1,Ada\n,Bob\n", "row 3: empty id (id)"),
    ("First name;Surname;ID number\nAna;Silva;\n", "row 2: empty id (ID number)"),
    ("", "empty roster"),
    ("id,name\n", "no student"),
    ("id\x00,name\n", "not a text file"),
    ("id\n" + "x" * 101 + "\n", "row 2: id 'xxxxxxxxx"),
    ("id\ns1\ts2\n", "row 2: id 's1 s2' holds a control character"),
    ("id,name\nab,Ada\nAB,Bob\n", "row 3: id 'AB' is on row 2 too (ids differ only in case"),
])
def test_bad_rosters_are_one_line_naming_the_row(text, words):
    with pytest.raises(RosterError) as e:
        parse(text, "class.csv")
    message = str(e.value)
    assert message.startswith("class.csv") and words in message and "\n" not in message, message


def test_unreadable_files(tmp_path):
    for path, words in ((tmp_path / "missing.csv", "cannot read"), (tmp_path, "cannot read")):
        with pytest.raises(RosterError, match=words):
            read(path)
    latin = tmp_path / "latin1.csv"
    latin.write_bytes("id,name\ns1,Jo\xe3o\n".encode("latin-1"))
    with pytest.raises(RosterError, match=r"row 2: not UTF-8"):
        read(latin)


def test_an_id_of_100_characters_is_taken_one_of_101_is_not():
    assert parse("id\n" + "x" * 100 + "\n").students[0].id == "x" * 100
    with pytest.raises(RosterError, match="longer than 100 characters"):
        parse("id\n" + "x" * 101 + "\n")


def test_a_hostile_id_is_shown_cut_and_printable():
    text = "id\n" + "x" * 300 + "\n" + "x" * 300 + "\n"
    with pytest.raises(RosterError) as e:
        parse(text)
    assert len(str(e.value)) < 120
    with pytest.raises(RosterError) as e:
        parse("id\n\x1b[31mred\n\x1b[31mred\n")
    assert "\x1b" not in str(e.value)
