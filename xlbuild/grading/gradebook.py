"""The gradebook file a teacher imports, in the form the platform's importer reads: each form
declared once (FORMATS: its name, what it is, how its header and rows are made), so that the
command line, the page and the tests list the same ones.

Names, ids and reasons come from strangers: every cell is printable on one line and a cell
that would start a formula is escaped (strangers.csv_bytes); the file appears only complete."""
from __future__ import annotations

import math
import numbers
import os
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from ..build.output import write_atomic
from ..classroom.roster import Student
from ..core.errors import UsageError
from ..core.strangers import csv_bytes, plain
from ..core.texts import EN
from .feedback import TEXT_CUT
from .report import task_columns
from .results import Graded

FEEDBACK_CUT = 500  # characters of the one-line feedback in a Moodle gradebook
SAY = EN["feedback"]  # the feedback's sentences, templates/lang/en.toml
CANVAS_IDENTITY = ("Student", "ID", "SIS User ID", "SIS Login ID", "Section")
POINTS_POSSIBLE = "    Points Possible"  # as Canvas's own export spells it, leading spaces included

Rows = tuple[list[str], list[list[str]], list[Path]]  # header, rows, the files left out


@dataclass(frozen=True)
class Format:
    """One gradebook form: its name (--format), what it is, and its maker, which gives the
    header, the rows and the files it cannot hold for the graded files, the assignment's name
    and the points to scale to (None: the score)."""

    name: str
    describe: str
    make: Callable[[list[Graded], str, float | None], Rows]
    needs_assignment: bool = True


def write_grades(path: str | os.PathLike, fmt: str, graded: list[Graded], assignment: str,
                 max_points: float | None = None) -> tuple[int, list[Path]]:
    """Write the gradebook CSV of form `fmt` (a key of FORMATS) for `graded`. The grade is the
    score, scaled to `max_points` if given (Moodle and Canvas). Files without a student cannot
    be imported and are left out of moodle and canvas (kept in plain with an empty id).
    Returns the number of student rows written and the files left out, so the CLI can say so."""
    form = FORMATS.get(fmt)
    if form is None:
        raise UsageError(f"unknown gradebook format {plain(fmt, 40)!r}: choose {', '.join(FORMATS)}")
    if max_points is not None and (isinstance(max_points, bool) or not isinstance(max_points, numbers.Real)
                                   or not math.isfinite(max_points) or max_points <= 0):
        raise UsageError(f"the maximum points must be a number greater than 0; got {max_points!r}")
    if form.needs_assignment and (not assignment.strip() or not assignment.isprintable()):
        raise UsageError(f"the assignment must be a name on one line; got {plain(assignment, 40)!r}")
    header, rows, left = form.make(graded, assignment, max_points)
    write_atomic(path, csv_bytes(header, rows, clean=True))
    return len(rows) - (fmt == "canvas"), left


def _grade(g: Graded, max_points: float | None) -> str:
    """The score, or the score scaled to `max_points`; empty when no task was graded."""
    if not g.max_score:
        return ""
    return str(g.score) if max_points is None else _number(g.score * max_points / g.max_score)


def _number(x: float) -> str:
    """A grade as typed: at most two decimals, no trailing zeros ('6', '7.5', '6.67')."""
    return f"{round(float(x), 2) + 0.0:.2f}".rstrip("0").rstrip(".")  # + 0.0: no '-0'


def summary(g: Graded) -> str:
    """The one-line feedback of a gradebook: '6/8: V (MassSpring!D14: v written as u shifted by
    a row), …', then the identity flags; printable and cut to FEEDBACK_CUT characters."""
    wrong = []
    for t in g.tasks:
        if not t.passed:
            detail = ": ".join(x for x in (plain(t.cell or "", 60), plain(t.why, TEXT_CUT)) if x)
            wrong.append(f"{plain(t.task, 60)} ({detail})" if detail else plain(t.task, 60))
    text = f"{g.score}/{g.max_score}: " + (", ".join(wrong) if wrong else SAY["all_right"])
    if g.flags:
        text += "; " + "; ".join(plain(f, TEXT_CUT) for f in g.flags)
    return plain(text, FEEDBACK_CUT)


def _each(graded: list[Graded], row: Callable[[Graded], list[str] | None]) -> tuple[list, list, list]:
    """The rows `row` makes of the files with a student, the files it cannot hold, and the
    graded files it kept."""
    rows, left, kept = [], [], []
    for g in graded:
        made = row(g) if g.student is not None else None
        if made is None:
            left.append(g.file)
        else:
            rows.append(made)
            kept.append(g)
    return rows, left, kept


def _moodle(graded: list[Graded], assignment: str, max_points: float | None) -> Rows:
    """Moodle's CSV import: ID number, Email address, 'Assignment: NAME (Real)', Feedback; its
    importer maps a row by ID number or by email, so a row needs one of them."""
    def row(g: Graded) -> list[str] | None:
        s = g.student
        return [s.id, s.email, _grade(g, max_points), summary(g)] if s.id or s.email else None

    rows, left, _ = _each(graded, row)
    return ["ID number", "Email address", f"Assignment: {assignment} (Real)", "Feedback"], rows, left


def _canvas(graded: list[Graded], assignment: str, max_points: float | None) -> Rows:
    """Canvas's gradebook import: the export's five identity columns from the student's
    manifest row (the roster's own values; else Student <- name and ID <- id), the column headed
    `assignment` (the exact header of the assignment's column in the teacher's export, 'Spring
    workbook (4821)'), after the Points Possible row; a row needs an ID, SIS User or Login ID."""
    def row(g: Graded) -> list[str] | None:
        s = g.student
        folded = {k.casefold(): v for k, v in reversed(list(s.columns.items()))}
        own = [s.columns.get(h) or folded.get(h.casefold(), "") for h in CANVAS_IDENTITY]
        values = [v or f for v, f in zip(own, [s.name, s.id, "", "", ""])]
        return [*values, _grade(g, max_points)] if any(values[1:4]) else None

    rows, left, kept = _each(graded, row)
    possible = max_points if max_points is not None else max((g.max_score for g in kept), default=0)
    return [*CANVAS_IDENTITY, assignment], [[POINTS_POSSIBLE, "", "", "", "", _number(possible)], *rows], left


def _plain(graded: list[Graded], assignment: str, max_points: float | None) -> Rows:
    """id, name, email, score, max_score, 1/0 per task (empty: not graded), flags, and the
    file, which is how a row without a student is told apart."""
    columns = task_columns(graded)
    rows = []
    for g in graded:
        s = g.student or Student("")
        done = {t.task: "1" if t.passed else "0" for t in g.tasks}
        rows.append([s.id, s.name, s.email, str(g.score), str(g.max_score),
                     *(done.get(c, "") for c in columns), "; ".join(plain(f) for f in g.flags),
                     os.fspath(g.file)])
    return ["id", "name", "email", "score", "max_score", *columns, "flags", "file"], rows, []


FORMATS: dict[str, Format] = {f.name: f for f in (
    Format("plain", "every task's 1/0, the flags and the file, for a spreadsheet", _plain, False),
    Format("moodle", "Moodle's Grades → Import → CSV file", _moodle),
    Format("canvas", "Canvas's Grades → Import", _canvas),
)}
