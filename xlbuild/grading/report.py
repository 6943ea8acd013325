"""What `xlbuild check` shows and writes for a person or a script: the terminal table (aligned
for wide characters, every stranger's text printable, so no file can garble the terminal) and
the JSON of every result (sorted keys: equal results give equal bytes; written atomically)."""
from __future__ import annotations

import json
import os
import unicodedata

from ..build.output import write_atomic
from ..core.strangers import encodable, plain
from ..core.tasks import TASKS
from .results import Graded, Unchecked

NAME_WIDTH = 24  # terminal columns of a name (or an id) in the table
PASSED, FAILED, MISSING = "✓", "✗", "·"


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


def task_columns(graded: list[Graded], tasks: tuple[str, ...] = ()) -> list[str]:
    """`tasks`, then any other task the results hold, in the exercise's order, else as met."""
    order = {t.name: i for i, t in enumerate(TASKS)}
    extra = []
    for g in graded:
        extra += [t.task for t in g.tasks if t.task not in tasks and t.task not in extra]
    return [*tasks, *sorted(extra, key=lambda n: (order.get(n, len(order)), extra.index(n)))]


def table(graded: list[Graded], unchecked: list[Unchecked], tasks: tuple[str, ...]) -> str:
    """The terminal table, one row per checked file (✓ right, ✗ wrong, · not in its exercise),
    then one 'file: reason' line per file not checked, each line ending in a newline; aligned
    for wide characters, names cut, so a teacher sees the class at a glance and no file's text
    can garble the terminal."""
    columns = task_columns(graded, tasks)
    rows = [["id", "name", *columns, "score", "flags"]]
    for g in graded:
        s = g.student
        sid = _fit(plain(s.id), NAME_WIDTH) if s and plain(s.id) else "?"
        name = _fit(plain(s.name if s else g.file.name), NAME_WIDTH)  # no student: which file
        marks = {t.task: PASSED if t.passed else FAILED for t in g.tasks}
        rows.append([sid, name, *(marks.get(c, MISSING) for c in columns), f"{g.score}/{g.max_score}",
                     "; ".join(plain(f, 120) for f in g.flags)])
    widths = [max(_width(r[i]) for r in rows) for i in range(len(rows[0]))]
    lines = ["  ".join(_pad(v, w) for v, w in zip(r, widths)).rstrip() for r in rows] if graded else []
    lines += [f"{plain(os.fspath(u.file), 200)}: {plain(u.reason, 200)}" for u in unchecked]
    return "".join(line + "\n" for line in lines)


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
            "submitted_by": None if g.submitter is None else
            {"platform": g.submitter.platform, "id": g.submitter.id, "name": g.submitter.name,
             "late": g.submitter.late},
        } for g in graded],
        "unchecked": [{"file": os.fspath(u.file), "reason": u.reason} for u in unchecked],
    }
    text = json.dumps(data, ensure_ascii=False, indent=2, sort_keys=True) + "\n"
    write_atomic(path, encodable(text).encode("utf-8"))
