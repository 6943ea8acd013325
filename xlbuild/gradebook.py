"""What `xlbuild check` writes from its results (issue 14): the terminal table, one feedback
text per student, the gradebook file a teacher imports into Moodle or Canvas (or a plain CSV),
and a JSON file of everything.

Names, ids, cells and reasons come from strangers' files and rosters: every text shown or
written here is made printable (no control character reaches a terminal or a feedback text),
every CSV cell that would start a formula is escaped (classset's rule), and a feedback file's
name is built from letters and digits only, so it cannot leave its folder. Every file appears
only complete (a temporary file beside it, then os.replace), and equal input gives equal bytes.
"""
from __future__ import annotations

import csv
import io
import json
import math
import numbers
import os
import unicodedata
from pathlib import Path

from . import exercise, texts
from .classset import csv_cell, file_name
from .grading import Graded, Said, Student, Unchecked
from .output import write_atomic
from .texts import EN, Texts

FORMATS = ("plain", "moodle", "canvas")
NAME_WIDTH = 24  # terminal columns of a name (or an id) in the table
FEEDBACK_CUT = 500  # characters of the one-line feedback in a Moodle gradebook
TEXT_CUT = 300  # characters of one stranger's text (a reason, a flag) in a feedback text
PASSED, FAILED, MISSING = "✓", "✗", "·"
SAY = EN["feedback"]  # the feedback's sentences, templates/lang/en.toml
CANVAS_IDENTITY = ("Student", "ID", "SIS User ID", "SIS Login ID", "Section")
POINTS_POSSIBLE = "    Points Possible"  # as Canvas's own export spells it, leading spaces included


# -- stranger's text --------------------------------------------------------------------------

def _printable(text: object) -> str:
    """A stranger's text on one line: every control, format or unpaired surrogate character
    dropped (an escape sequence cannot reach a terminal), a line break or tab made a space."""
    return "".join(c if c.isprintable() else " " for c in str(text) if c.isprintable() or c.isspace())


def _plain(text: object, limit: int | None = None) -> str:
    """_printable(`text`) with its spaces collapsed, at most `limit` characters ('…' a cut)."""
    line = " ".join(_printable(text).split())
    return line if limit is None or len(line) <= limit else line[:limit - 1] + "…"


def _encodable(text: str) -> str:
    """`text` that UTF-8 can encode: a file name's undecodable bytes (os.fsdecode's lone
    surrogates) are decoded again as UTF-8 where they can be, else U+FFFD, instead of failing
    the whole file."""
    try:
        text.encode("utf-8")
        return text
    except UnicodeEncodeError:
        pass
    out = bytearray()
    for c in text:
        o = ord(c)
        out += bytes([o - 0xDC00]) if 0xDC80 <= o <= 0xDCFF else \
            "\ufffd".encode() if 0xD800 <= o <= 0xDFFF else c.encode()
    return out.decode("utf-8", "replace")


def _width(text: str) -> int:
    """Terminal columns of `text`: East Asian wide and full-width characters (and most emoji)
    take two, combining marks none."""
    return sum(0 if unicodedata.combining(c) else 2 if unicodedata.east_asian_width(c) in "WF" else 1
               for c in text)


def _fit(text: str, width: int) -> str:
    """`text` cut to at most `width` terminal columns, '…' marking a cut."""
    if _width(text) <= width:
        return text
    out, used = [], 0
    for c in text:
        w = _width(c)
        if used + w > width - 1:
            break
        out.append(c)
        used += w
    return "".join(out) + "…"


def _pad(text: str, width: int) -> str:
    return text + " " * (width - _width(text))


def _title(task: str, words: Texts = EN) -> str:
    """'V, the velocity v(t)': a task's name with the exercise's title for it, if it has one."""
    known = exercise.BY_NAME.get(task)
    return f"{_plain(task, 60)}, {words.task(task).title}" if known else _plain(task, 60)


def _task_columns(graded: list[Graded], tasks: tuple[str, ...] = ()) -> list[str]:
    """`tasks`, then any other task the results hold, in the exercise's order, else as met."""
    order = {t.name: i for i, t in enumerate(exercise.TASKS)}
    extra = []
    for g in graded:
        extra += [t.task for t in g.tasks if t.task not in tasks and t.task not in extra]
    return [*tasks, *sorted(extra, key=lambda n: (order.get(n, len(order)), extra.index(n)))]


# -- the terminal table -----------------------------------------------------------------------

def table(graded: list[Graded], unchecked: list[Unchecked], tasks: tuple[str, ...]) -> str:
    """The terminal table, one row per checked file (✓ right, ✗ wrong, · not in its exercise),
    then one 'file: reason' line per file not checked, each line ending in a newline; aligned
    for wide characters, names cut, so a teacher sees the class at a glance and no file's text
    can garble the terminal."""
    columns = _task_columns(graded, tasks)
    rows = [["id", "name", *columns, "score", "flags"]]
    for g in graded:
        s = g.student
        sid = _fit(_plain(s.id), NAME_WIDTH) if s and _plain(s.id) else "?"
        name = _fit(_plain(s.name if s else g.file.name), NAME_WIDTH)  # no student: which file
        marks = {t.task: PASSED if t.passed else FAILED for t in g.tasks}
        rows.append([sid, name, *(marks.get(c, MISSING) for c in columns), f"{g.score}/{g.max_score}",
                     "; ".join(_plain(f, 120) for f in g.flags)])
    widths = [max(_width(r[i]) for r in rows) for i in range(len(rows[0]))]
    lines = ["  ".join(_pad(v, w) for v, w in zip(r, widths)).rstrip() for r in rows] if graded else []
    lines += [f"{_plain(os.fspath(u.file), 200)}: {_plain(u.reason, 200)}" for u in unchecked]
    return "".join(line + "\n" for line in lines)


# -- feedback ---------------------------------------------------------------------------------

def language(g: Graded) -> Texts:
    """The language of `g`'s student: the manifest's `lang` for them (the class set's), else
    English. The file's own word is not asked: it is a stranger's."""
    code = (g.student.columns.get("lang") or "").strip() if g.student else ""
    try:
        return texts.load(texts.check_lang(code)) if code else EN
    except texts.LanguageError:
        return EN


def _in(words: Texts, said: str) -> str:
    """A verdict (grading.Said) in the language of `words`; any other text as it is."""
    return said.in_language(words) if isinstance(said, Said) else said


def feedback_text(g: Graded, words: Texts | None = None) -> str:
    """A short plain-text feedback for the student of `g`, in `words`' language (by default the
    student's, `language`): the score, then each wrong task with its first wrong cell and the
    likely mistake, each right task, and what is wrong with the file's identity; stranger's
    text made printable, so it can be mailed or printed as is."""
    words = words or language(g)
    say = words["feedback"]
    name = _plain(g.student.name, 100) if g.student else ""
    lines = [say["hello"].format(name=name) if name else say["hello_unnamed"], ""]
    file = _plain(g.file.name, 100)
    if g.max_score:
        lines.append(say["checked_one" if g.max_score == 1 else "checked"].format(
            file=file, score=g.score, max=g.max_score))
    else:
        lines.append(say["none_found"].format(file=file))
    wrong = [t for t in g.tasks if not t.passed]
    right = [t for t in g.tasks if t.passed]
    if wrong:
        lines += ["", say["again"]]
        for t in wrong:
            cell, why = _plain(t.cell or "", 60), _plain(_in(words, t.why), TEXT_CUT)
            where = say["first_wrong"].format(cell=cell) if cell else say["not_yet"]
            lines.append(f"- {_title(t.task, words)}: {where}" + (f": {why}" if why else "") + ".")
    if right:
        lines += ["", say["right_heading"]]
        lines += [f"- {_title(t.task, words)}: {say['right']}." for t in right]
    if g.flags:
        lines += ["", say["identity"]]
        lines += [f"- {_plain(_in(words, f), TEXT_CUT)}" for f in g.flags]
    return "\n".join(lines) + "\n"


def write_feedback(folder: str | os.PathLike, graded: list[Graded]) -> list[Path]:
    """One UTF-8 .txt of feedback_text per checked file into `folder` (made if missing), named
    like the student's workbook ('<id>_<Name>.txt', a file without a student 'unidentified_
    <file>.txt'; a second file of one name gets -2, -3, even if names differ only in case), so
    the names are safe on every file system and nothing is written outside `folder`."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    taken, out = set(), []
    for g in graded:
        name = _free(_feedback_name(g), taken)
        taken.add(name.casefold())
        out.append(_write_in(folder, name, _encodable(feedback_text(g)).encode("utf-8")))
    return out


def _feedback_name(g: Graded) -> str:
    if g.student is not None:
        return file_name(g.student, ".txt")
    return file_name(Student("unidentified", g.file.stem), ".txt")


def _free(name: str, taken: set[str]) -> str:
    """`name`, or 'stem-2.txt', 'stem-3.txt' … the first whose casefold is not `taken`."""
    stem, suffix = name[:-len(".txt")], ".txt"
    n, candidate = 1, name
    while candidate.casefold() in taken:
        n += 1
        candidate = f"{stem}-{n}{suffix}"
    return candidate


def _write_in(folder: Path, name: str, data: bytes) -> Path:
    """Write `data` as `folder`/`name` atomically without following a symlink of that name:
    a planted link cannot send the text elsewhere."""
    if Path(name).name != name or name in (".", ".."):  # file_name's rule makes this impossible
        raise ValueError(f"not a file name: {name!r}")
    return write_atomic(folder / name, data, follow=False)


# -- the gradebook ----------------------------------------------------------------------------

def write_grades(path: str | os.PathLike, fmt: str, graded: list[Graded], assignment: str,
                 max_points: float | None = None) -> tuple[int, list[Path]]:
    """Write the gradebook CSV a teacher imports: `fmt` 'moodle' (ID number, Email address,
    'Assignment: NAME (Real)', Feedback), 'canvas' (the export's five identity columns and the
    column headed `assignment`, which must be the exact header of the assignment's column in
    the teacher's Canvas export, 'Spring workbook (4821)'; then the Points Possible row) or
    'plain'. The grade is the score, scaled to `max_points` if given (Moodle and Canvas).
    Files without a student cannot be imported and are left out of moodle and canvas (kept
    in plain with an empty id). Returns the number of student rows written and the files left
    out, so the CLI can say so."""
    if fmt not in FORMATS:
        raise ValueError(f"unknown gradebook format {_plain(fmt, 40)!r}: choose plain, moodle or canvas")
    if max_points is not None and (isinstance(max_points, bool) or not isinstance(max_points, numbers.Real)
                                   or not math.isfinite(max_points) or max_points <= 0):
        raise ValueError(f"the maximum points must be a number greater than 0; got {max_points!r}")
    if fmt != "plain" and (not assignment.strip() or not assignment.isprintable()):
        raise ValueError(f"the assignment must be a name on one line; got {_plain(assignment, 40)!r}")
    if fmt == "plain":
        header, rows, left = _plain_grades(graded)
    else:
        make = _moodle_row if fmt == "moodle" else _canvas_row
        header = (["ID number", "Email address", f"Assignment: {assignment} (Real)", "Feedback"]
                  if fmt == "moodle" else [*CANVAS_IDENTITY, assignment])
        rows, left, kept = [], [], []
        for g in graded:
            row = make(g, max_points) if g.student is not None else None
            if row is None:
                left.append(g.file)
            else:
                rows.append(row)
                kept.append(g)
        if fmt == "canvas":
            possible = max_points if max_points is not None else max((g.max_score for g in kept), default=0)
            rows.insert(0, [POINTS_POSSIBLE, "", "", "", "", _number(possible)])
    _write_csv(path, header, rows)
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
            detail = ": ".join(x for x in (_plain(t.cell or "", 60), _plain(t.why, TEXT_CUT)) if x)
            wrong.append(f"{_plain(t.task, 60)} ({detail})" if detail else _plain(t.task, 60))
    text = f"{g.score}/{g.max_score}: " + (", ".join(wrong) if wrong else SAY["all_right"])
    if g.flags:
        text += "; " + "; ".join(_plain(f, TEXT_CUT) for f in g.flags)
    return _plain(text, FEEDBACK_CUT)


def _moodle_row(g: Graded, max_points: float | None) -> list[str] | None:
    """Moodle's importer maps a row by ID number or by email: None if it has neither."""
    s = g.student
    if not s.id and not s.email:
        return None
    return [s.id, s.email, _grade(g, max_points), summary(g)]


def _canvas_row(g: Graded, max_points: float | None) -> list[str] | None:
    """The export's identity columns from the student's manifest row (the roster's own values),
    else Student <- name and ID <- id; None if nothing would let Canvas find the student."""
    s = g.student
    folded = {k.casefold(): v for k, v in reversed(list(s.columns.items()))}
    own = [s.columns.get(h) or folded.get(h.casefold(), "") for h in CANVAS_IDENTITY]
    fallback = [s.name, s.id, "", "", ""]
    values = [v or f for v, f in zip(own, fallback)]
    if not any(values[1:4]):
        return None
    return [*values, _grade(g, max_points)]


def _plain_grades(graded: list[Graded]) -> tuple[list[str], list[list[str]], list[Path]]:
    """id, name, email, score, max_score, 1/0 per task (empty: not graded), flags, and the
    file, which is how a row without a student is told apart."""
    columns = _task_columns(graded)
    rows = []
    for g in graded:
        s = g.student or Student("")
        done = {t.task: "1" if t.passed else "0" for t in g.tasks}
        rows.append([s.id, s.name, s.email, str(g.score), str(g.max_score),
                     *(done.get(c, "") for c in columns), "; ".join(_plain(f) for f in g.flags),
                     os.fspath(g.file)])
    return ["id", "name", "email", "score", "max_score", *columns, "flags", "file"], rows, []


def _write_csv(path: str | os.PathLike, header: list[str], rows: list[list[str]]) -> None:
    """As classset's CSVs: UTF-8 with a BOM (Excel then reads the accents), comma-separated,
    CRLF rows, a cell that would start a formula escaped; each cell printable on one line
    (a name with an escape sequence or a line break is a stranger's); written atomically."""
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\r\n")
    w.writerow([csv_cell(_printable(h)) for h in header])
    w.writerows([[csv_cell(_printable(v)) for v in row] for row in rows])
    write_atomic(path, buf.getvalue().encode("utf-8-sig"))


# -- JSON -------------------------------------------------------------------------------------

def write_json(path: str | os.PathLike, graded: list[Graded], unchecked: list[Unchecked]) -> None:
    """Everything machine-readable, for scripts: per checked file its path, student, score,
    each task's {passed, cell, why} and flags; per file not checked its reason. Sorted keys and
    a fixed layout, so equal results give equal bytes; written atomically."""
    data = {
        "graded": [{
            "file": os.fspath(g.file),
            "student": None if g.student is None else
            {"id": g.student.id, "name": g.student.name, "email": g.student.email},
            "score": g.score,
            "max_score": g.max_score,
            "tasks": {t.task: {"passed": t.passed, "cell": t.cell, "why": t.why} for t in g.tasks},
            "flags": list(g.flags),
        } for g in graded],
        "unchecked": [{"file": os.fspath(u.file), "reason": u.reason} for u in unchecked],
    }
    text = json.dumps(data, ensure_ascii=False, indent=2, sort_keys=True) + "\n"
    write_atomic(path, _encodable(text).encode("utf-8"))
