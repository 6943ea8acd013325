"""Rosters as teachers have them, recognised from the header: a plain CSV
(`id,name,email`; nbgrader's `id,first_name,last_name,email`), Moodle's grade export
(`First name`, `Surname` or `Last name`, `ID number`, `Email address`) and Canvas's gradebook
export (`Student`, `ID`, `SIS User ID`, `SIS Login ID`, `Section`; its `Points Possible` row
and its test student skipped). UTF-8 with or without a BOM, comma or semicolon separated
(European Excel saves semicolons). Every column is kept, in order, for the manifest.

A roster is a stranger's file: anything wrong is one RosterError naming the row.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from ..core.errors import RosterError
from ..core.strangers import SHOWN, csv_rows, printable

MAX_BYTES = 10_000_000  # a roster of 300 students is ~30 kB; refuse anything absurd
MAX_ID = 100  # characters: an id goes into file names and document properties whole


@dataclass(frozen=True)
class Student:
    """One student: the id files and grades are keyed by, a name and an email to show, the
    roster row (1 = the header; 0 when the student comes from a manifest) and every column of
    that row, by the roster's (or the manifest's) own header."""

    id: str
    name: str = ""
    email: str = ""
    row: int = 0
    columns: dict[str, str] = field(default_factory=dict)


@dataclass(frozen=True)
class Roster:
    kind: str  # "plain", "nbgrader", "moodle" or "canvas"
    header: tuple[str, ...]
    students: tuple[Student, ...]


# (kind, the columns that identify it, by their casefolded header text)
KINDS = (
    ("canvas", ("student", "id", "sis user id")),
    ("moodle", ("first name", "id number")),
    ("nbgrader", ("id", "first_name", "last_name")),
    ("plain", ("id",)),
)
CANVAS_SKIP = ("points possible", "student, test")  # the export's non-student rows


def read(path: str | Path) -> Roster:
    """The roster in the file at `path`."""
    path = Path(path)
    try:
        with open(path, "rb") as f:
            data = f.read(MAX_BYTES + 1)
    except OSError as e:
        raise RosterError(f"{path}: cannot read the roster: {e.strerror or e}") from None
    if len(data) > MAX_BYTES:
        raise RosterError(f"{path}: not a roster: larger than {MAX_BYTES // 1_000_000} MB")
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError as e:
        line = data[:e.start].count(b"\n") + 1
        raise RosterError(f"{path} row {line}: not UTF-8 text (save the roster as CSV UTF-8)") from None
    return parse(text, str(path))


def parse(text: str, source: str = "roster") -> Roster:
    """The roster in CSV `text` (`source` names it in messages)."""
    if "\x00" in text:
        raise RosterError(f"{source}: not a text file")
    lines = text.splitlines()
    if not lines or not lines[0].strip():
        raise RosterError(f"{source}: empty roster: the first row must be the header")
    rows = csv_rows(text)
    header = tuple(h.strip() for h in rows[0])
    folded = [h.casefold() for h in header]
    kind = next((k for k, need in KINDS if all(n in folded for n in need)), None)
    if kind is None:
        raise RosterError(f"{source} row 1: no id column: a roster needs 'id' (or Moodle's 'ID number', "
                          f"Canvas's 'ID'); the header is {printable(','.join(header), SHOWN)!r}")
    col = {h: i for i, h in reversed(list(enumerate(folded)))}  # the first of a repeated name
    students, seen = [], {}
    for n, row in enumerate(rows[1:], start=2):
        values = [v.strip() for v in row] + [""] * (len(header) - len(row))
        if not any(values):
            continue
        get = (lambda name, values=values: values[col[name]] if name in col else "")  # noqa: E731
        if kind == "canvas" and get("student").casefold().startswith(CANVAS_SKIP):
            continue
        student = _student(kind, get, n, dict(zip(header, values)))
        _check_id(student, kind, f"{source} row {n}", seen)
        students.append(student)
    if not students:
        raise RosterError(f"{source}: no student in the roster (only its header)")
    return Roster(kind, header, tuple(students))


def _check_id(student: Student, kind: str, where: str, seen: dict[str, Student]) -> None:
    """Refuse an id that is empty, too long, holds a control character or is another row's,
    even in another case (on Windows and macOS their files would be one); `seen` by casefold."""
    sid, shown = student.id, printable(student.id, SHOWN)
    if not sid:
        raise RosterError(f"{where}: empty id ({_id_column(kind)})")
    if len(sid) > MAX_ID:
        raise RosterError(f"{where}: id {shown!r} is longer than {MAX_ID} characters")
    if not sid.isprintable():
        raise RosterError(f"{where}: id {shown!r} holds a control character")
    other = seen.get(sid.casefold())
    if other is not None:
        case = "" if other.id == sid else \
            " (ids differ only in case: on Windows and macOS their files would be one)"
        raise RosterError(f"{where}: id {shown!r} is on row {other.row} too{case}")
    seen[sid.casefold()] = student


def _student(kind: str, get, row: int, columns: dict[str, str]) -> Student:
    if kind == "canvas":  # Canvas has no email column; SIS Login ID is often the address
        login = get("sis login id")
        return Student(get("id"), get("student"), login if "@" in login else "", row, columns)
    if kind == "moodle":
        last = get("surname") or get("last name")
        return Student(get("id number"), f"{get('first name')} {last}".strip(), get("email address"),
                       row, columns)
    if kind == "nbgrader":
        return Student(get("id"), f"{get('first_name')} {get('last_name')}".strip(), get("email"),
                       row, columns)
    return Student(get("id"), get("name"), get("email"), row, columns)


def _id_column(kind: str) -> str:
    return {"canvas": "ID", "moodle": "ID number"}.get(kind, "id")
