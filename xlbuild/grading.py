"""Grading returned workbooks (issue 14): each task of the exercise judged by xlbuild's own
computation, never by the file's check cells or cached values.

This module holds the typed results the checker passes on (to the terminal table, the
feedback texts and the gradebook files of xlbuild/gradebook.py).
"""
from __future__ import annotations

import math
import re
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from . import model, office, sliders, untrusted
from .address import cell, col_index, rc
from .exercise import BY_NAME, TASKS, Task
from .layout import SHEETS
from .params import ParameterError, Params, check, printable
from .sheets import numerics
from .sheets import tasks as tasks_sheet
from .texts import EN


@dataclass(frozen=True)
class TaskResult:
    """One task of one file: passed or not, and if not, the first wrong cell ('MassSpring!C14')
    and the likely mistake in plain words."""

    task: str  # an exercise task name: OMEGA_ALPHA, TIME, U, …, PROJECTION, EULER, EULER_CROMER, RK4
    passed: bool
    cell: str | None = None
    why: str = ""


@dataclass(frozen=True)
class Student:
    """Whom a returned file belongs to: from its document properties, else from its file name
    through the manifest; `columns` are the manifest row (every roster column), if any."""

    id: str
    name: str = ""
    email: str = ""
    columns: dict[str, str] = field(default_factory=dict)


@dataclass(frozen=True)
class Graded:
    """A file that was checked: its student (None when it cannot be told), each task's result,
    and what is wrong with its identity (another student's file, the same identity twice)."""

    file: Path
    student: Student | None
    tasks: tuple[TaskResult, ...]
    flags: tuple[str, ...] = ()

    @property
    def score(self) -> int:
        return sum(t.passed for t in self.tasks)

    @property
    def max_score(self) -> int:
        return len(self.tasks)


@dataclass(frozen=True)
class Unchecked:
    """A file that could not be checked, and why, in one line (not a spreadsheet, damaged,
    password-protected, too large, layout not recognised, timed out)."""

    file: Path
    reason: str


# -- judging one file -------------------------------------------------------------------------

MS, TS, NU = SHEETS["mass_spring"], SHEETS["time_state"], SHEETS["numerics"]
RTOL, ATOL = 1e-7, 1e-12  # of a block's largest |value|: a right formula differs by ~1e-15
INPUTS = ("m", "c", "k", "u0", "v0", "dt")
ANGLES = ("theta_v", "theta_u", "theta_t")
TIME_HELPER = MS.tables["helpers"].cell("position", list(sliders.SPEC["mass_spring"]).index("time"))
# a cell reference in a formula as LibreOffice gives it ('$MassSpring.$C$4', 'C13'), not a
# function name such as LOG10( or ATAN2(
REF = re.compile(r"(?<![\w.$'])(?P<sheet>(?:\$?'[^']+'|\$?[A-Za-z_]\w*)[.!])?(?P<colabs>\$?)"
                 r"(?P<col>[A-Z]{1,3})(?P<rowabs>\$?)(?P<row>\d+)(?![\w(])")


def formula_area() -> dict[str, list[str]]:
    """The spans whose formula texts the checker reads: the first rows of every task's cells
    (where a reference that moves on fill-down shows; which cells hold formulas at all is
    asked of LibreOffice for the whole area)."""
    out: dict[str, list[str]] = {}
    for sheet, span in _task_spans():
        first, _, last = span.partition(":")
        (r0, c0), (r1, c1) = rc(first), rc(last or first)
        out.setdefault(sheet, []).append(f"{cell(r0, c0)}:{cell(min(r1, r0 + DRIFT_ROWS), c1)}")
    return out


def _task_spans() -> list[tuple[str, str]]:
    return [place for task in TASKS for place in places(task)]


def area() -> dict[str, list[str]]:
    """The spans whose values the checker reads: every task's cells and every input."""
    out: dict[str, list[str]] = {}
    for sheet, span in _task_spans():
        out.setdefault(sheet, []).append(span)
    out[MS.name] = [*(MS.cells[n] for n in INPUTS), TIME_HELPER, *out[MS.name]]
    out[TS.name] = [*(TS.cells[n] for n in (*ANGLES, "scale")), *out[TS.name]]
    return out


def places(task: Task) -> list[tuple[str, str]]:
    """(sheet name, span) of each block of a task's cells, as the Tasks sheet lists them."""
    out = []
    for name in task.cells:
        key, _, rest = name.partition(".")
        lay = SHEETS[key]
        for span in tasks_sheet.span(lay, rest).split(", "):
            out.append((lay.name, span))
    return out


def _cells(span: str) -> list[tuple[int, int]]:
    first, _, last = span.partition(":")
    (r0, c0), (r1, c1) = rc(first), rc(last or first)
    return [(r, c) for r in range(r0, r1 + 1) for c in range(c0, c1 + 1)]


def _number(x) -> float | None:
    return float(x) if isinstance(x, int | float) and not isinstance(x, bool) and math.isfinite(x) else None


@dataclass(frozen=True)
class Inputs:
    """The parameters a file holds (as LibreOffice computes its input cells) and the row of
    its t scroll bar."""

    params: Params
    time_row: int


def file_inputs(values: dict[str, list[list]]) -> Inputs | str:
    """The inputs of the file as it is, or why they cannot be used (one line)."""
    ms, ts = values.get(MS.name, {}), values.get(TS.name, {})
    got = {}
    for lay, rows, names in ((MS, ms, INPUTS), (TS, ts, (*ANGLES, "scale"))):
        for name in names:
            x = _number(rows.get(rc(lay.cells[name])))
            if x is None:
                return f"layout not recognised: {lay.name}!{lay.cells[name]} ({name}) is not a number"
            got[name] = x
    got["time_scale"] = got.pop("scale")
    try:
        params = Params(**{n: check(n, v) for n, v in got.items()})
    except ParameterError as e:
        return f"inputs outside xlbuild's ranges: {e}"
    row = _number(ms.get(rc(TIME_HELPER)))
    rows = MS.tables["table"].rows
    return Inputs(params, rows - 1 if row is None else min(max(int(round(row)), 0), rows - 1))


def second_inputs(first: Inputs) -> tuple[Inputs, dict[str, float]]:
    """The checker's own inputs, in the file's regime (the same damping ratio): other m, k,
    u₀, v₀, angles and current time; and the cells to write them into."""
    p = first.params
    m, k = p.m * 1.25, p.k * 0.9  # m·k changes, so does c
    c = p.c * math.sqrt(m * k / (p.m * p.k))  # ζ = c/(2√(mk)) kept, so the regime is
    q = replace(p, m=m, c=c, k=k, u0=0.5 - 0.6 * p.u0, v0=0.3 - 0.7 * p.v0,
                theta_v=p.theta_v + 23, theta_u=p.theta_u - 17, theta_t=p.theta_t + 11)
    tab = MS.tables["table"]
    row = (2 * tab.rows) // 3
    # a quarter step past the row's t: the same rows shown, and ROUND(t/Δt) the same row, as
    # the scroll bar gives, whatever the last bits of the student's t column
    t = float(model.times(q.dt, tab.rows)[row]) + q.dt / 4
    cells = {f"{MS.name}!{MS.cells[n]}": getattr(q, n) for n in INPUTS[:5]}
    cells[f"{MS.name}!{MS.cells['time']}"] = t
    cells.update({f"{TS.name}!{TS.cells[n]}": getattr(q, n) for n in ANGLES})
    return Inputs(q, row), cells


@dataclass(frozen=True)
class Expected:
    """The finished workbook's cells for some inputs, xlbuild's own values: per sheet, each
    cell's value and whether the finished workbook holds a formula there (the array blocks'
    cells included)."""

    values: dict[str, dict[tuple[int, int], object]]
    formulas: dict[str, set[tuple[int, int]]]
    inputs: Inputs


def expected(inputs: Inputs) -> Expected:
    from . import workbook

    values, formulas = {}, {}
    for sheet in workbook.build(inputs.params, time_row=inputs.time_row):
        grid = {(c.row, c.col): (c.value if c.is_formula else c.content) for c in sheet.cells}
        made = {(c.row, c.col) for c in sheet.cells if c.is_formula}
        for block in sheet.arrays:
            r0, c0 = rc(block.first)
            for (i, j), v in np.ndenumerate(block.values):
                grid[r0 + i, c0 + j] = v.item() if hasattr(v, "item") else v
                made.add((r0 + i, c0 + j))
        values[sheet.name], formulas[sheet.name] = grid, made
    return Expected(values, formulas, inputs)


# the tasks whose cells read another task's (for its own cells, every task reads the inputs)
READS = {"U": ("OMEGA_ALPHA", "TIME"), "V": ("OMEGA_ALPHA", "TIME"), "SPRING": ("TIME", "U"),
         "ANIMATION": ("TIME", "U", "V"), "PROJECTION": ("TIME", "U", "V", "ROTATION")}
WHY = EN["grading"]  # the words of each verdict, templates/lang/en.toml


class Said(str):
    """A verdict in English words (the gradebook's, the JSON's, the console's) that keeps its
    key of [grading] and its fields, so that a student's feedback can say it again in the
    student's language (`in_language`)."""

    def __new__(cls, key: str, **fields: str):
        text = super().__new__(cls, WHY[key].format(**fields))
        text.key, text.fields = key, fields
        return text

    def __reduce__(self):
        return _said, (self.key, self.fields)

    def in_language(self, words) -> str:
        """The same verdict in the language of `words` (a texts.Texts)."""
        return words["grading"][self.key].format(**self.fields)


def _said(key: str, fields: dict) -> Said:
    return Said(key, **fields)


ONLY_OWN = Said("own_only")


def formula_problem(task: Task, book, want: Expected) -> TaskResult | None:
    """A task cell that should hold a formula and is empty or typed, or a reference that moves
    on fill-down: read from the formulas themselves (`book`: the file open in LibreOffice)."""
    blocks = places(task)
    for sheet, span in blocks:
        for r, c in _cells(span):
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
    for sheet, span in places(task):
        spots = [p for p in _cells(span) if limit is None or p[0] < limit]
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


MARCHES = {method.upper(): method for method in numerics.METHODS}  # task -> its method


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
        if any(abs(_number(grid.get((r, c))) or 0.0) >= model.CAP for c in cols):
            return r
    return tab.first_row - 1 + tab.rows


def likely(task: str, got: dict, spots: list[tuple[int, int]], inputs: Inputs) -> str | None:
    """The mistake of the catalogue the wrong values match, in plain words, if one does: each
    mistake's own values computed from the same inputs (under-damped motion only)."""
    p = inputs.params
    if task in MARCHES:
        return _likely_march(task, got, spots, p)
    if model.regime(p.m, p.c, p.k) != model.UNDER:
        return None
    values = [_number(got.get(spot)) for spot in spots]
    if values and values[-1] is None and len(values) > 2:  # a last row reading past the table
        values = values[:-1]
    if any(v is None for v in values):
        return None
    mine = np.array(values)
    for name, theirs in _mistakes(task, p, spots, len(mine)):
        theirs = np.asarray(theirs, dtype=float)[:len(mine)]
        if theirs.shape != mine.shape:
            continue
        upto = len(mine) - 1 if len(mine) > 2 else len(mine)  # a shift's last row reads past the table
        scale = max(float(np.max(np.abs(theirs[:upto]))), 1e-300)
        if np.max(np.abs(mine[:upto] - theirs[:upto])) <= 1e-6 * scale:
            return Said(name)
    return None


def _mistakes(task: str, p: Params, spots: list[tuple[int, int]], n: int):
    """(text key, the values a mistake gives) for the task's catalogue mistakes, on `spots`."""
    w, a = model.omega(p.m, p.c, p.k), model.alpha(p.m, p.c)
    if task == "OMEGA_ALPHA":
        if spots == [rc(MS.cells["omega"])]:
            yield "likely_omega0", [math.sqrt(p.k / p.m)]
        if spots == [rc(MS.cells["alpha"])]:
            yield "likely_alpha", [p.c / p.m]
        return
    if task not in ("U", "V"):
        return
    t = model.times(p.dt, MS.tables["table"].rows)[:n]
    cos, sin = np.cos(w * t), np.sin(w * t)
    if task == "U":
        coefficient = (p.u0 * a + p.v0) / w
        yield "likely_sign", (p.u0 * cos + coefficient * sin) * np.exp(a * t)
        yield "likely_coefficient", (p.u0 * cos + sin) * np.exp(-a * t)
        yield "likely_not_divided", (p.u0 * cos + coefficient * w * sin) * np.exp(-a * t)
    else:
        u, _ = model.motion(p.m, p.c, p.k, p.u0, p.v0, model.times(p.dt, n + 1))
        yield "likely_shifted", u[1:]
        yield "likely_u", u[:-1]


def _likely_march(task: str, got: dict, spots: list[tuple[int, int]], p: Params) -> str | None:
    """The catalogue mistake a Numerics column's values match (its rows below the cap)."""
    tab = NU.tables["table"]
    names = {col_index(c): n for n, c in tab.columns.items()}
    column = names.get(spots[0][1]) if spots else None
    mine = np.array([_number(got.get(spot)) if _number(got.get(spot)) is not None else np.nan
                     for spot in spots])
    rows = [r - (tab.first_row - 1) for r, _ in spots]
    for name, theirs in _march_mistakes(task, p, tab.rows):
        if column not in theirs:
            continue
        x = theirs[column][rows]
        keep = np.isfinite(mine) & (np.abs(x) < model.CAP)
        if keep.sum() < 2:
            continue
        scale = max(float(np.max(np.abs(x[keep]))), 1e-300)
        if np.max(np.abs(mine[keep] - x[keep])) <= 1e-6 * scale:
            return Said(name)
    return None


def _march_mistakes(task: str, p: Params, rows: int):
    """(text key, {column name: values}) for a Numerics task's catalogue mistakes, each
    marched as a student's wrong formula marches it (capped)."""
    m, c, k, u0, v0, dt = p.m, p.c, p.k, p.u0, p.v0, p.dt
    if task == "EULER":
        march = model.euler(-m, c, k, u0, v0, dt, rows)  # a = +(c·v + k·u)/m: the sign lost
        yield "likely_acceleration_sign", {"euler_u": march.u, "euler_v": march.v}
    elif task == "EULER_CROMER":
        march = model.euler(m, c, k, u0, v0, dt, rows)  # u from the v of the row above
        yield "likely_explicit", {"euler_cromer_u": march.u, "euler_cromer_v": march.v}
    elif MARCHES.get(task) == "rk4":
        for steps in ((dt, dt / 2), (dt / 2, dt), (dt, dt)):  # Δt where k2's, k3's half step belongs
            yield "likely_full_step", _rk4_with(m, c, k, u0, v0, dt, rows, *steps)


def _rk4_with(m, c, k, u0, v0, dt, rows, h2, h3) -> dict[str, np.ndarray]:
    """RK4's columns (capped) with steps h2 in the second stage, h3 in the third (Δt/2 both is
    RK4): k2 = a(u + h2·v, v + h2·k1), k3 = a(u + h3·(v + h·k1), v + h3·k2)."""
    h = dt / 2

    def a(u, v):
        return -(c * v + k * u) / m

    out = {n: np.zeros(rows) for n in ("rk4_u", "rk4_v", "rk4_k1", "rk4_k2", "rk4_k3", "rk4_k4")}
    u, v = u0, v0
    with np.errstate(all="ignore"):
        for i in range(rows):
            k1 = a(u, v)
            k2 = a(u + h2 * v, v + h2 * k1)
            k3 = a(u + h3 * (v + h * k1), v + h3 * k2)
            k4 = a(u + dt * (v + h * k2), v + dt * k3)
            for n, x in zip(out, (u, v, k1, k2, k3, k4)):
                out[n][i] = x
            u, v = (model.capped(u + dt * (v + dt / 6 * (k1 + k2 + k3))),
                    model.capped(v + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)))
    return out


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
            ups = READS.get(task.name, ())
            ready = all(u in judged and (judged[u].passed or u in forced) for u in ups)
            if task.name not in judged and ready:
                judged[task.name] = TaskResult(task.name, False) if task.name in failed else \
                    judge(task, values, want)
        more = {u for t in TASKS if t.name not in judged for u in READS.get(t.name, ())
                if u in judged and not judged[u].passed and u not in forced}
        if not more or not isolate:
            break
        forced |= more
        blocks = {f"{sheet}!{span}": _block(want, sheet, span)
                  for name in sorted(more) for sheet, span in places(BY_NAME[name])}
        values = book.recalculate(blocks)  # what was written before stays
    return judged


def _block(want: Expected, sheet: str, span: str) -> list[list[float]]:
    first, _, last = span.partition(":")
    (r0, c0), (r1, c1) = rc(first), rc(last or first)
    grid = want.values[sheet]
    return [[float(grid.get((r, c)) or 0.0) for c in range(c0, c1 + 1)] for r in range(r0, r1 + 1)]


def _first_wrong(rows, want: list, places: list[tuple[int, int]]) -> tuple[int, int, str] | None:
    numbers = [abs(w) for w in want if _number(w) is not None]
    tol = RTOL * max(numbers, default=0.0) + ATOL
    for (r, c), w in zip(places, want):
        g = rows.get((r, c))
        if isinstance(g, office.CellError) and g != w:
            return r, c, Said("gap" if g == "#N/A" else "error", error=str(g))
        wn, gn = _number(w), _number(g)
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
DRIFT_ROWS = 6  # a reference that moves on fill-down moves from the fill's first row on


def _drift(formulas, blocks) -> tuple[str, str] | None:
    """The first row filled down from the row above (the same formula in R1C1 form) whose
    formula reads a parameter cell one row on: a relative reference where an absolute one (with
    $) was meant. As (cell, words). Looks at the first rows of each column of a block."""
    for sheet, span in blocks:
        spots = _cells(span)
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


Identified = dict[Path, tuple["Student | None", tuple[str, ...]]]


def identify(packages, manifest: list[dict[str, str]] | None) -> Identified:
    """Each file's student, from its document properties, else from its file name through the
    manifest; flags for a file whose name is another student's, and for one identity twice."""
    by_id = {row["id"]: row for row in manifest or []}
    by_file = {row["file"].casefold(): row for row in manifest or []}
    out: dict[Path, tuple[Student | None, list[str]]] = {}
    for pkg in packages:
        flags = []
        sid = pkg.properties.get("xlbuild.student_id", "").strip()
        named = by_file.get(pkg.path.name.casefold())
        if sid and named and named["id"] != sid:
            flags.append(Said("other_file", named=printable(named["id"]), student=printable(sid)))
        if not sid and named:
            sid = named["id"]
        if sid and manifest is not None and sid not in by_id:
            flags.append(Said("not_in_manifest", student=printable(sid)))
        row = by_id.get(sid, {})
        name = row.get("name") or pkg.properties.get("xlbuild.student_name", "")
        student = Student(sid, name, row.get("email", ""), dict(row)) if sid else None
        out[pkg.path] = (student, flags)
    seen: dict[str, list[Path]] = {}
    for path, (student, _) in out.items():
        if student:
            seen.setdefault(student.id, []).append(path)
    for paths in seen.values():
        for path in paths if len(paths) > 1 else ():
            others = ", ".join(p.name for p in paths if p != path)
            out[path][1].append(Said("twice", others=printable(others)))
    return {path: (student, tuple(flags)) for path, (student, flags) in out.items()}


def assigned(student: Student | None, manifest) -> tuple[Task, ...]:
    """The tasks a student's workbook asked for: the manifest's `tasks` (empty: the finished
    workbook, every task as if it were one), else every task."""
    names = (student.columns.get("tasks", "") if student else "").strip()
    if not names or manifest is None:
        return TASKS
    chosen = [t for t in TASKS if t.name in {n.strip() for n in names.split(",")}]
    return tuple(chosen) or TASKS


def grade_files(paths, manifest: list[dict[str, str]] | None = None,
                timeout: float = office.TIMEOUT_S, progress=None) -> tuple[list[Graded], list[Unchecked]]:
    """Grade every spreadsheet of `paths` (files or folders) in one LibreOffice session: each
    inspected by the gate first (xlbuild/untrusted.py), only the bytes it passed opened.
    `progress`, if given, is called once with the number of files found and returns what to
    call after each file (or None)."""
    files, refused = untrusted.find(paths)
    tick = progress(len(files)) if progress else None
    unchecked = [Unchecked(r.path, r.reason) for r in refused]
    packages = []
    graded = []
    spans, texts = area(), formula_area()  # the same for every file
    with office.Calculator(timeout) as calc:
        if files:
            calc.start()  # soffice starts (~1 s) while the gate reads the files
        for path in files:
            verdict = untrusted.inspect(path)
            if isinstance(verdict, untrusted.Refused):
                unchecked.append(Unchecked(verdict.path, verdict.reason))
            else:
                packages.append(verdict)
        who = identify(packages, manifest)
        for pkg in packages:
            student, flags = who[pkg.path]
            try:
                with calc.open(pkg.path, spans, texts, pkg.sha256) as book:
                    results = grade_book(book, assigned(student, manifest))
            except office.Failed as e:
                results = str(e)
            if isinstance(results, str):
                unchecked.append(Unchecked(pkg.path, results))
            else:
                graded.append(Graded(pkg.path, student, results, flags))
            if tick:
                tick()
    return graded, sorted(unchecked, key=lambda u: str(u.file))
