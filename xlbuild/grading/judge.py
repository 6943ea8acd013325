"""Each task of a returned workbook judged by xlbuild's own computation, never by the file's
check cells or cached values: its formulas (empty, typed, a reference that moves on fill-down),
its values for the file's inputs and for the checker's, a failed task's cells replaced by
xlbuild's for the tasks that read them, so that one mistake costs one task."""
from __future__ import annotations

import re
from dataclasses import replace

from ..core import model
from ..core.address import cell, col_index, rc
from ..core.tasks import BY_NAME, TASKS, Task
from . import office
from .expected import (
    DRIFT_ROWS,
    MARCHES,
    MS,
    NU,
    TS,
    Expected,
    cells,
    expected,
    file_inputs,
    number,
    second_inputs,
)
from .mistakes import likely
from .results import ONLY_OWN, Said, TaskResult

RTOL, ATOL = 1e-7, 1e-12  # of a block's largest |value|: a right formula differs by ~1e-15
# a cell reference in a formula as LibreOffice gives it ('$MassSpring.$C$4', 'C13'), not a
# function name such as LOG10( or ATAN2(
REF = re.compile(r"(?<![\w.$'])(?P<sheet>(?:\$?'[^']+'|\$?[A-Za-z_]\w*)[.!])?(?P<colabs>\$?)"
                 r"(?P<col>[A-Z]{1,3})(?P<rowabs>\$?)(?P<row>\d+)(?![\w(])")


def formula_problem(task: Task, book, want: Expected) -> TaskResult | None:
    """A task cell that should hold a formula and is empty or typed, or a reference that moves
    on fill-down: read from the formulas themselves (`book`: the file open in LibreOffice)."""
    blocks = task.places()
    for sheet, span in blocks:
        for r, c in cells(span):
            if (r, c) in want.formulas[sheet] and not book.is_formula(sheet, r, c):
                empty = book.values.get(sheet, {}).get((r, c)) in ("", None)
                return TaskResult(task.name, False, f"{sheet}!{cell(r, c)}",
                                  Said("empty") if empty else Said("typed"))
    drift = _drift(book.formulas, blocks)
    return TaskResult(task.name, False, *drift) if drift else None


def judge(task: Task, got: dict[str, list[list]], want: Expected) -> TaskResult:
    """A task's values against xlbuild's own for the same inputs. A Numerics method's rows are
    judged up to the first where xlbuild's u or v reached the cap (±1E+100): from there on, a
    column with the cap and one without it differ (or overflow to #NUM!), and neither is wrong.
    Its first wrong cell is the earliest row's (a stage's mistake shows in its own row first)."""
    limit = _march_limit(task, want)
    found = []
    for sheet, span in task.places():
        spots = [p for p in cells(span) if limit is None or p[0] < limit]
        wrong = _first_wrong(got.get(sheet, {}), [want.values[sheet].get(p) for p in spots], spots)
        if wrong is not None:
            found.append((wrong, sheet, spots))
            if limit is None:
                break
    if not found:
        return TaskResult(task.name, True)
    (r, c, why), sheet, spots = min(found, key=lambda f: f[0][0]) if limit is not None else found[0]
    spots = [p for p in spots if p[1] == c]
    return TaskResult(task.name, False, f"{sheet}!{cell(r, c)}",
                      likely(task.name, got.get(sheet, {}), spots, want.inputs) or why)




def _march_limit(task: Task, want: Expected) -> int | None:
    """For a Numerics method's task, the first (zero-based) row not judged: the first where
    xlbuild's u or v is at the cap, else the row after the table; None for any other task."""
    method = MARCHES.get(task.name)
    if method is None:
        return None
    tab, grid = NU.tables["table"], want.values[NU.name]
    cols = [col_index(tab.columns[f"{method}_{x}"]) for x in ("u", "v")]
    for i in range(tab.rows):
        r = tab.first_row - 1 + i
        if any(abs(number(grid.get((r, c))) or 0.0) >= model.CAP for c in cols):
            return r
    return tab.first_row - 1 + tab.rows



def judge_inputs(book, want: Expected, values, failed: frozenset[str] = frozenset(),
                 isolate: bool = True) -> dict[str, TaskResult]:
    """Every task for one set of inputs (already written into the book; `values` its values). A
    task whose cells read a failed task's is judged on a recalculation with that task's cells
    overwritten by xlbuild's values, so each mistake costs its own task only (`failed`: tasks
    already failed by their formulas, whose values are not trusted either); without `isolate`,
    such a task is left out."""
    judged: dict[str, TaskResult] = {}
    forced: set[str] = set()
    while len(judged) < len(TASKS):
        for task in TASKS:
            ups = task.reads
            ready = all(u in judged and (judged[u].passed or u in forced) for u in ups)
            if task.name not in judged and ready:
                judged[task.name] = TaskResult(task.name, False) if task.name in failed else \
                    judge(task, values, want)
        more = {u for t in TASKS if t.name not in judged for u in t.reads
                if u in judged and not judged[u].passed and u not in forced}
        if not more or not isolate:
            break
        forced |= more
        blocks = {f"{sheet}!{span}": _block(want, sheet, span)
                  for name in sorted(more) for sheet, span in BY_NAME[name].places()}
        values = book.recalculate(blocks)  # what was written before stays
    return judged


def _block(want: Expected, sheet: str, span: str) -> list[list[float]]:
    first, _, last = span.partition(":")
    (r0, c0), (r1, c1) = rc(first), rc(last or first)
    grid = want.values[sheet]
    return [[float(grid.get((r, c)) or 0.0) for c in range(c0, c1 + 1)] for r in range(r0, r1 + 1)]


def _first_wrong(rows, want: list, places: list[tuple[int, int]]) -> tuple[int, int, str] | None:
    numbers = [abs(w) for w in want if number(w) is not None]
    tol = RTOL * max(numbers, default=0.0) + ATOL
    for (r, c), w in zip(places, want):
        g = rows.get((r, c))
        if isinstance(g, office.CellError) and g != w:
            return r, c, Said("gap" if g == "#N/A" else "error", error=str(g))
        wn, gn = number(w), number(g)
        if wn is None:
            if g != w and not (w in ("", None) and g in ("", None)):
                return r, c, Said("want_gap" if w == "#N/A" else "want_text")
            continue
        if gn is None:
            return r, c, Said("not_number")
        if abs(gn - wn) > tol:
            return r, c, Said("wrong")
    return None


PARAMETER_CELLS = {(lay.name, rc(a)) for lay in (MS, TS) for a in lay.cells.values()} | {
    (NU.name, rc(NU.cells[n])) for n in ("m", "c", "k", "u0", "v0", "dt", "omega_dt", "half")}


def _drift(formulas, blocks) -> tuple[str, str] | None:
    """The first row filled down from the row above (the same formula in R1C1 form) whose
    formula reads a parameter cell one row on: a relative reference where an absolute one (with
    $) was meant. As (cell, words). Looks at the first rows of each column of a block."""
    for sheet, span in blocks:
        spots = cells(span)
        for (r0, c0), (r1, c1) in zip(spots, spots[1:]):
            if c0 != c1 or r1 - rc(span.partition(":")[0])[0] > DRIFT_ROWS:
                continue
            a, b = (formulas.get(sheet, {}).get((r, c0)) or "" for r in (r0, r1))
            if not a.startswith("=") or _r1c1(a, r0, c0) != _r1c1(b, r1, c1):
                continue
            for x, y in zip(REF.finditer(a), REF.finditer(b)):
                above, here = rc(x["col"] + x["row"]), rc(y["col"] + y["row"])
                own = not x["sheet"] or x["sheet"].strip("$'.!") == sheet
                if own and (sheet, above) in PARAMETER_CELLS and here != above:
                    return (f"{sheet}!{cell(r1, c1)}", Said(
                        "drift", here=cell(*here), above=cell(*above), fixed=f"{x['col']}${x['row']}"))
    return None


def _r1c1(formula: str, r: int, c: int) -> str:
    """`formula` with each reference as its offset from the formula's cell (R1C1 style): rows
    filled down from one formula give one text."""
    def one(m) -> str:
        row, col = int(m["row"]) - 1, col_index(m["col"])
        rows = f"R{row}" if m["rowabs"] else f"R[{row - r}]"
        cols = f"C{col}" if m["colabs"] else f"C[{col - c}]"
        return f"{m['sheet'] or ''}{rows}{cols}"
    return REF.sub(one, formula)


# -- a batch of returned files ----------------------------------------------------------------

def grade_book(book, tasks: tuple[Task, ...]) -> tuple[TaskResult, ...] | str:
    """Each task of a file open in LibreOffice, or why the file cannot be graded: its formulas;
    its values for the file's own inputs (the tasks whose cells read only right ones); then,
    for every task, its values for the checker's inputs, a failed task's cells overwritten
    with xlbuild's for the tasks that read them. Two recalculations for a right file."""
    first = file_inputs(book.values)
    if isinstance(first, str):
        return first
    second, cells = second_inputs(first)
    again = book.send(cells)  # LibreOffice recalculates while the file's own inputs are judged
    want = expected(first)
    results = {t.name: formula_problem(t, book, want) for t in TASKS}
    failed = frozenset(name for name, r in results.items() if r is not None)
    own = judge_inputs(book, want, book.values, failed, isolate=False)
    theirs = expected(second)
    other = judge_inputs(book, theirs, again(), failed)
    for name in results:
        if results[name] is None:
            mine = own.get(name)
            if mine is not None and not mine.passed:
                results[name] = mine
            elif not other[name].passed:
                results[name] = replace(other[name], why=ONLY_OWN) if mine else other[name]
            else:
                results[name] = other[name]
    return tuple(results[t.name] for t in tasks)


