"""The exercise's Tasks sheet: one row per task (its cells, what to compute, a hint) and its
self-check, a cell named CHECK_<TASK> that is 1 when the task's cells pass, 0 when they fail and
"" while they are all empty.

A check tests properties the right answer must have, computed from the student's own inputs so
it stays valid when a scroll bar moves: u(0) = u₀, u′(0) ≈ v₀ and the discrete residual of
m·u″ + c·u′ + k·u for u(t); each matrix a rotation by its own angle for the rotations; and so
on. No check holds eq. 13 or a value of u or v. Finite differences are off by about
(rate·Δt)², so the tolerance is (rate·Δt)²/2 of the quantity's scale, rate = max(ω₀, c/m)
(the fastest exponential of an over-damped motion is about c/m).

The Numerics tasks (Euler, Euler–Cromer, RK4) are checked by one step of the method: the first
row u₀, v₀, and every row the method's step from the student's own row above (RK4's stages
from the row's own u, v), to round-off (EXACT) of the step's terms; rows past ±1E+100 (the
finished sheet's cap, optional for a student) are not judged.

Each check is a one-cell array formula (Ctrl-Shift-Enter), so that MAX(ABS(range − range)) and
IF over a range mean the same in Excel, LibreOffice, Gnumeric and `formulas`; IFERROR makes any
error in the student's cells a 0, never an error. Its cached value is what it computes from
the cells' cached values, by the NumPy mirror beside each formula.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ...core.address import absolute, block, offset
from ...core.layout import MASS_SPRING as MS
from ...core.layout import SHEETS
from ...core.tasks import TASKS, Task, span
from . import Sheet
from .mass_spring import MassSpringSheet
from .numerics import CAP, METHODS, NumericsSheet
from .time_state import ArrayFormula, TimeStateSheet

L = SHEETS["tasks"]
TS = SHEETS["time_state"]
NU = SHEETS["numerics"]
EXACT = 1e-9  # round-off allowance, relative, of the checks that involve no finite difference
COARSE_GRID = 0.5  # rate·Δt above this: the differences are too rough to check (the note says)
EMPTY = ""
LINE = 15  # points a line of wrapped 11-point text takes


def _lines(text: str, width: float) -> int:
    """Lines a wrapped text takes in a column `width` characters wide (words kept whole, ~0.9
    of the width filled with Calibri's average character)."""
    lines, used = 1, 0
    for word in text.split():
        if used and used + 1 + len(word) > 0.9 * width:
            lines, used = lines + 1, len(word)
        else:
            used += len(word) + (1 if used else 0)
    return lines


@dataclass(kw_only=True)
class TasksSheet(Sheet):
    """The Tasks sheet as built: each task's check value (1, 0 or "") and how many pass."""

    checks: dict[str, float | str]
    done: float


@dataclass(frozen=True)
class Check:
    """A check's formula (braces included: an array formula) and its cached value."""

    formula: str
    value: float | str


def build(ms: MassSpringSheet, ts: TimeStateSheet, nu: NumericsSheet, chosen: tuple[Task, ...]) -> TasksSheet:
    """The Tasks sheet for the built exercise sheets; `chosen` are the tasks left empty."""
    sh = Sheet(L.name, ms.texts)
    c, tab = L.cells, L.tables["table"]
    words = sh.texts["tasks"]
    sh.put(c["title"], words["title"], style="title")
    sh.put(c["note"], words["note"], style="text")
    sh.put(c["how"], words["how"], style="text")
    sh.put_labels("tasks", L)
    params = _parameters(sh, ms)
    places = _places()
    names = [t.name for t in chosen]
    checks = {}
    for i, task in enumerate(TASKS):
        done_for_you = "" if task.name in names else words["filled"]
        said = sh.texts.task(task.name)
        sh.put(tab.cell("task", i), said.title, style="task")
        sh.put(tab.cell("cells", i), _cells_text(task), style="wrap")
        sh.put(tab.cell("what", i), said.what.format_map(places) + done_for_you, style="wrap")
        sh.put(tab.cell("hint", i), said.hint.format_map(places), style="wrap")
        sh.put(tab.cell("tests", i), said.check, style="wrap")
        texts = {"cells": sh.content(tab.cell("cells", i)), "what": sh.content(tab.cell("what", i)),
                 "hint": sh.content(tab.cell("hint", i)), "tests": said.check}
        sh.row_heights[tab.first_row + i - 1] = LINE * max(_lines(t, L.column_widths[tab.columns[n]])
                                                           for n, t in texts.items())
        check = CHECKS[task.name](ms, ts, params) if task.name in CHECKS else \
            MARCHES[task.name](nu, params)
        cell = tab.cell("check", i)
        sh.arrays.append(ArrayFormula(cell, check.formula, np.array([[check.value]], dtype=object),
                                      "check"))
        sh.defined_names[task.defined_name] = f"{L.name}!{absolute(cell)}"
        checks[task.name] = check.value
    span = f"{tab.cell('check', 0)}:{tab.cell('check', tab.rows - 1)}"
    done = float(sum(v for v in checks.values() if v != EMPTY))
    sh.put(c["done"], f"=SUM({span})", done, "flag")
    sh.put(c["of"], words["of"].format(tasks=len(TASKS)), style="text")
    assert tab.rows == len(TASKS), "layout.toml: the Tasks table needs a row per task"
    return sh.result(TasksSheet, checks=checks, done=done)


# -- what the checks use ---------------------------------------------------------------------

@dataclass(frozen=True)
class Parameters:
    """The Tasks sheet's check parameters: their cells (absolute) and values."""

    step: float
    rate: float
    grid: float
    tolerance: float
    u_scale: float
    v_scale: float
    refs: dict[str, str]


def _parameters(sh: Sheet, ms: MassSpringSheet) -> Parameters:
    """Δt, the rate, rate·Δt, the tolerance and the scales of u and v, as formulas of the
    parameter cells (so they follow the scroll bars), and the note when Δt is too coarse."""
    p, c, q = ms.params, L.cells, MS.qualified
    step = p.dt
    rate = max(math.sqrt(p.k / p.m), p.c / p.m)
    grid = rate * step
    tolerance = grid * grid / 2
    u_scale = math.sqrt(p.u0 * p.u0 + p.m * p.v0 * p.v0 / p.k)
    v_scale = math.sqrt(p.v0 * p.v0 + p.k * p.u0 * p.u0 / p.m)
    ref = {n: L.ref(n) for n in ("step", "rate", "grid", "tolerance", "u_scale", "v_scale")}
    sh.put(c["step"], f"={q('dt')}", step, "derived")
    sh.put(c["rate"], f"=MAX({q('omega0')},{q('c')}/{q('m')})", rate, "derived")
    sh.put(c["grid"], f"={ref['rate']}*{ref['step']}", grid, "derived")
    sh.put(c["tolerance"], f"={ref['grid']}*{ref['grid']}/2", tolerance, "derived")
    sh.put(c["u_scale"], f"=SQRT({q('u0')}*{q('u0')}+{q('m')}*{q('v0')}*{q('v0')}/{q('k')})",
           u_scale, "derived")
    sh.put(c["v_scale"], f"=SQRT({q('v0')}*{q('v0')}+{q('k')}*{q('u0')}*{q('u0')}/{q('m')})",
           v_scale, "derived")
    coarse = sh.texts["tasks"]["coarse"]
    sh.put(c["coarse"], f'=IF({ref["grid"]}>{COARSE_GRID},"{coarse}","")',
           coarse if grid > COARSE_GRID else "", "warning")
    return Parameters(step, rate, grid, tolerance, u_scale, v_scale, ref)


def _places() -> dict[str, str]:
    """The placeholders of the tasks' texts (templates/lang/<code>.toml [tasks]): the cells and
    ranges they name."""
    ms_tab, vert, ts_tab = MS.tables["table"], MS.tables["vertices"], TS.tables["table"]
    out = {n: MS.cells[n] for n in ("m", "c", "k", "u0", "v0", "dt", "omega", "alpha", "disc",
                                    "flag", "time", "u_now")}
    out.update({n: ms_tab.span(n) for n in ("t", "u", "v")})
    out["vertices"] = f"{vert.cell('x', 0)}:{vert.cell('y', vert.rows - 1)}"
    out["tuv"] = f"{ms_tab.cell('t', 0)}:{ms_tab.cell('v', ms_tab.rows - 1)}"
    out["angles"] = f"{TS.cells['theta_v']}:{TS.cells['theta_t']}"
    out["T"], out["S"] = block(TS.cells["T"]), block(TS.cells["S"])
    out["projection"] = f"{ts_tab.cell('x', 0)}:{ts_tab.cell('z', ts_tab.rows - 1)}"
    nu_tab = NU.tables["table"]
    out.update({f"n{n}": NU.cells[n] for n in ("m", "c", "k", "u0", "v0", "dt", "half")})
    out.update({n: nu_tab.span(n) for n in nu_tab.columns})
    out["rk4_k"] = f"{nu_tab.cell('rk4_k1', 0)}:{nu_tab.cell('rk4_k4', nu_tab.rows - 1)}"
    return out


def _cells_text(task: Task) -> str:
    """A task's cells as the Tasks sheet shows them: 'MassSpring!L16, L17, N13:N37'."""
    by_sheet: dict[str, list[str]] = {}
    for name in task.cells:
        sheet, _, rest = name.partition(".")
        by_sheet.setdefault(sheet, []).append(span(SHEETS[sheet], rest))
    return "; ".join(f"{SHEETS[s].name}!{', '.join(spans)}" for s, spans in by_sheet.items())


# -- the checks: each a formula and its NumPy mirror -----------------------------------------

def _wrap(spans: list[str], conditions: list[str]) -> str:
    """'' while every cell of `spans` is empty, else 1 when all `conditions` hold, 0 when one
    fails or anything is an error."""
    empty = "+".join(f"SUM(IFERROR(LEN({s}),1))" for s in spans)
    return f'{{=IFERROR(IF({empty}=0,"",IF(AND({",".join(conditions)}),1,0)),0)}}'


def _empty(values: list) -> bool:
    return all(v is None or v == "" for v in values)


def _numbers(values: list) -> np.ndarray | None:
    """The values as floats, or None when one is not a number (COUNT falls short)."""
    if any(isinstance(v, str) or v is None for v in values):
        return None
    return np.array(values, dtype=float)


def _formulas(name: str, first: int) -> list[str]:
    """The column's first formula row and its last hold formulas, not typed numbers (which
    would pass until a scroll bar moves). _xlfn.: ISFORMULA is an Excel 2013 function."""
    tab = MS.tables["table"]
    return [f"_xlfn.ISFORMULA({_ms(tab.cell(name, i))})" for i in (first, tab.rows - 1)]


def _has_formulas(ms: MassSpringSheet, name: str, first: int) -> bool:
    """The mirror of _formulas: what ISFORMULA says of those two cells."""
    tab = MS.tables["table"]
    return all(str(ms.content(tab.cell(name, i))).startswith("=") for i in (first, tab.rows - 1))


def _ms(span: str) -> str:
    return f"{MS.name}!{span}"


def _column(name: str, first: int = 0, last: int | None = None) -> str:
    """MassSpring's table column `name` from row index `first` to `last` (default: the end)."""
    tab = MS.tables["table"]
    return _ms(f"{tab.cell(name, first)}:{tab.cell(name, tab.rows - 1 if last is None else last)}")


def omega_alpha(ms: MassSpringSheet, ts: TimeStateSheet, pr: Parameters) -> Check:
    """λ = −α ± iω (under-damped) or −α ± β solves mλ² + cλ + k = 0: the real part
    m(α² − ω² + β²) − cα + k and (ω + β)(c − 2mα) vanish; ω > 0 exactly when c² < 4mk."""
    q = MS.qualified
    m, c, k, w, a, b, d = (q(n) for n in ("m", "c", "k", "omega", "alpha", "beta", "disc"))
    conditions = [
        f"ISNUMBER({w})", f"ISNUMBER({a})", f"IF({d}<0,{w}>0,{w}=0)",
        f"ABS({m}*({a}*{a}-{w}*{w}+{b}*{b})-{c}*{a}+{k})<={EXACT:g}*({k}+{m}*({a}*{a}+{w}*{w}+{b}*{b})"
        f"+{c}*ABS({a}))",
        f"ABS(({w}+{b})*({c}-2*{m}*{a}))<={EXACT:g}*({w}+{b})*({c}+2*{m}*ABS({a}))",
    ]
    formula = _wrap([w, a], conditions)
    held = ms.cached(MS.cells["omega"]) + ms.cached(MS.cells["alpha"])
    if _empty(held):
        return Check(formula, EMPTY)
    nums = _numbers(held)
    if nums is None:
        return Check(formula, 0.0)
    W, A = nums
    p = ms.params
    D = float(ms.cached(MS.cells["disc"])[0])
    B = float(ms.cached(MS.cells["beta"])[0])
    real = p.m * (A * A - W * W + B * B) - p.c * A + p.k
    ok = (((W > 0) if D < 0 else (W == 0))
          and abs(real) <= EXACT * (p.k + p.m * (A * A + W * W + B * B) + p.c * abs(A))
          and abs((W + B) * (p.c - 2 * p.m * A)) <= EXACT * (W + B) * (p.c + 2 * p.m * abs(A)))
    return Check(formula, 1.0 if ok else 0.0)


def time_column(ms: MassSpringSheet, ts: TimeStateSheet, pr: Parameters) -> Check:
    """t starts at 0 and each row adds Δt (to round-off)."""
    tab, h = MS.tables["table"], MS.qualified("dt")
    t0 = _ms(tab.cell("t", 0))
    conditions = [f"COUNT({_column('t')})={tab.rows}", f"{t0}=0", *_formulas("t", 1),
                  f"MAX(ABS({_column('t', 1)}-{_column('t', 0, tab.rows - 2)}-{h}))<={EXACT:g}*{h}"]
    formula = _wrap([_column("t")], conditions)
    held = ms.cached(tab.span("t"))
    if _empty(held):
        return Check(formula, EMPTY)
    t = _numbers(held)
    dt = ms.params.dt
    ok = (t is not None and t[0] == 0 and _has_formulas(ms, "t", 1)
          and np.max(np.abs(t[1:] - t[:-1] - dt)) <= EXACT * dt)
    return Check(formula, 1.0 if ok else 0.0)


def _motion(ms: MassSpringSheet, pr: Parameters, name: str, start: str, slope: str,
            scale: str, start_value: float, slope_value: float, scale_value: float) -> Check:
    """A column that must solve m·x″ + c·x′ + k·x = 0 with x(0) = `start` and x′(0) ≈ `slope`:
    the start to round-off, the slope by a one-sided difference and the equation by central
    differences, each within the tolerance of its scale."""
    tab, q = MS.tables["table"], MS.qualified
    m, c, k = q("m"), q("c"), q("k")
    h, r, tol = pr.refs["step"], pr.refs["rate"], pr.refs["tolerance"]
    x0, x1, x2 = (_ms(tab.cell(name, i)) for i in range(3))
    hi, mid, lo = _column(name, 2), _column(name, 1, tab.rows - 2), _column(name, 0, tab.rows - 3)
    conditions = [
        f"COUNT({_column(name)})={tab.rows}", *_formulas(name, 0),
        f"ABS({x0}-{start})<={EXACT:g}*{scale}",
        f"ABS((4*{x1}-3*{x0}-{x2})/(2*{h})-({slope}))<=({tol}+{EXACT:g})*{r}*{scale}",
        f"MAX(ABS({m}*({hi}-2*{mid}+{lo})/({h}*{h})+{c}*({hi}-{lo})/(2*{h})+{k}*{mid}))"
        f"<=({tol}+{EXACT:g})*({m}*{r}*{r}+{c}*{r}+{k})*{scale}",
    ]
    formula = _wrap([_column(name)], conditions)
    held = ms.cached(tab.span(name))
    if _empty(held):
        return Check(formula, EMPTY)
    x = _numbers(held)
    if x is None:
        return Check(formula, 0.0)
    p, hv = ms.params, pr.step
    slack = pr.tolerance + EXACT
    residual = (p.m * (x[2:] - 2 * x[1:-1] + x[:-2]) / (hv * hv) + p.c * (x[2:] - x[:-2]) / (2 * hv)
                + p.k * x[1:-1])
    terms = p.m * pr.rate * pr.rate + p.c * pr.rate + p.k
    ok = (_has_formulas(ms, name, 0) and abs(x[0] - start_value) <= EXACT * scale_value
          and abs((4 * x[1] - 3 * x[0] - x[2]) / (2 * hv) - slope_value) <= slack * pr.rate * scale_value
          and np.max(np.abs(residual)) <= slack * terms * scale_value)
    return Check(formula, 1.0 if ok else 0.0)


def displacement(ms: MassSpringSheet, ts: TimeStateSheet, pr: Parameters) -> Check:
    """u(0) = u₀, u′(0) ≈ v₀, m·u″ + c·u′ + k·u ≈ 0 (eq. 4)."""
    q, p = MS.qualified, ms.params
    return _motion(ms, pr, "u", q("u0"), q("v0"), pr.refs["u_scale"], p.u0, p.v0, pr.u_scale)


def velocity(ms: MassSpringSheet, ts: TimeStateSheet, pr: Parameters) -> Check:
    """v(0) = v₀, v′(0) = u″(0) ≈ −(c·v₀ + k·u₀)/m, and v solves the same equation."""
    q, p = MS.qualified, ms.params
    slope = f"-({q('c')}*{q('v0')}+{q('k')}*{q('u0')})/{q('m')}"
    return _motion(ms, pr, "v", q("v0"), slope, pr.refs["v_scale"], p.v0,
                   -(p.c * p.v0 + p.k * p.u0) / p.m, pr.v_scale)


def spring(ms: MassSpringSheet, ts: TimeStateSheet, pr: Parameters) -> Check:
    """The geometry of section 4 from the student's own Ls, Sy, θ, Sx: the mass at (0, u), the
    fixed end at (0, L0), each zig-zag vertex Sy above and ∓ its neighbour's x (so every
    segment is S long)."""
    vert, q = MS.tables["vertices"], MS.qualified
    L0, S, N, u = q("L0"), q("S"), q("N"), q("u_now")
    Ls, Sy, th, Sx = (q(n) for n in ("Ls", "Sy", "theta", "Sx"))
    n = vert.rows
    x = [_ms(vert.cell("x", j)) for j in range(n)]
    y = [_ms(vert.cell("y", j)) for j in range(n)]
    zig = (lambda col, a, b: _ms(f"{vert.cell(col, a)}:{vert.cell(col, b)}"))
    ex, ey = f"{EXACT:g}*{S}", f"{EXACT:g}*{L0}"
    conditions = [
        f"COUNT({Ls},{Sy},{th},{Sx})=4", f"COUNT({zig('x', 0, n - 1)},{zig('y', 0, n - 1)})={2 * n}",
        f"ABS({Ls}-(({L0}-{u})-3*{L0}/20))<={ey}", f"ABS({Sy}*({N}+1)-{Ls})<={ey}",
        f"ABS(SIN({th})*{S}-MAX(-{S},MIN({S},{Sy})))<={ex}", f"ABS({Sx}-{S}*COS({th}))<={ex}",
        f"ABS({x[0]})<={ex}", f"ABS({y[0]}-{u})<={ey}", f"ABS({x[1]})<={ex}",
        f"ABS({y[1]}-({L0}/10+{u}))<={ey}", f"ABS({x[2]}-{Sx}/2)<={ex}",
        f"ABS({y[2]}-({L0}/10+{u}+{Sy}/2))<={ey}",
        f"MAX(ABS({zig('x', 3, n - 3)}+{zig('x', 2, n - 4)}))<={ex}",
        f"MAX(ABS({zig('y', 3, n - 3)}-{zig('y', 2, n - 4)}-{Sy}))<={ey}",
        f"ABS({x[n - 2]})<={ex}", f"ABS({y[n - 2]}-0.95*{L0})<={ey}",
        f"ABS({x[n - 1]})<={ex}", f"ABS({y[n - 1]}-{L0})<={ey}",
    ]
    spans = [Ls, Sy, th, Sx, zig("x", 0, n - 1), zig("y", 0, n - 1)]
    formula = _wrap(spans, conditions)
    names = ("Ls", "Sy", "theta", "Sx")
    held_geo = [ms.cached(MS.cells[n_])[0] for n_ in names]
    held_x, held_y = ms.cached(vert.span("x")), ms.cached(vert.span("y"))
    if _empty(held_geo + held_x + held_y):
        return Check(formula, EMPTY)
    g, X, Y = _numbers(held_geo), _numbers(held_x), _numbers(held_y)
    if g is None or X is None or Y is None:
        return Check(formula, 0.0)
    geo = MS.constants["spring"]
    l0, s_, nn = geo["L0"], geo["S"], geo["N"]
    un = float(ms.cached(MS.cells["u_now"])[0])
    ls, sy, th_, sx = g
    e_x, e_y = EXACT * s_, EXACT * l0
    ok = all([
        abs(ls - ((l0 - un) - 3 * l0 / 20)) <= e_y, abs(sy * (nn + 1) - ls) <= e_y,
        abs(math.sin(th_) * s_ - max(-s_, min(s_, sy))) <= e_x, abs(sx - s_ * math.cos(th_)) <= e_x,
        abs(X[0]) <= e_x, abs(Y[0] - un) <= e_y, abs(X[1]) <= e_x, abs(Y[1] - (l0 / 10 + un)) <= e_y,
        abs(X[2] - sx / 2) <= e_x, abs(Y[2] - (l0 / 10 + un + sy / 2)) <= e_y,
        np.max(np.abs(X[3:n - 2] + X[2:n - 3])) <= e_x,
        np.max(np.abs(Y[3:n - 2] - Y[2:n - 3] - sy)) <= e_y,
        abs(X[n - 2]) <= e_x, abs(Y[n - 2] - 0.95 * l0) <= e_y, abs(X[n - 1]) <= e_x,
        abs(Y[n - 1] - l0) <= e_y,
    ])
    return Check(formula, 1.0 if ok else 0.0)


ANIMATED = (("anim_u", "u"), ("anim_state_u", "u"), ("anim_state_v", "v"))


def animation(ms: MassSpringSheet, ts: TimeStateSheet, pr: Parameters) -> Check:
    """Each animated column holds the table's value in the rows up to the current time while
    the flag is 1, and #N/A in every other row."""
    q = MS.qualified
    show = f"({q('flag')}=1)*({_column('t')}<={q('time')})"
    conditions = [f"SUM(IF({show},IF(IFERROR({_column(a)}-{_column(s)},1)=0,0,1),"
                  f"IF(ISNA({_column(a)}),0,1)))=0" for a, s in ANIMATED]
    formula = _wrap([_column(a) for a, _ in ANIMATED], conditions)
    tab = MS.tables["table"]
    held = {a: ms.cached(tab.span(a)) for a, _ in ANIMATED}
    if _empty([v for col in held.values() for v in col]):
        return Check(formula, EMPTY)
    t = ms.cached(tab.span("t"))
    flag, now = ms.cached(MS.cells["flag"])[0], ms.cached(MS.cells["time"])[0]
    ok = True
    for a, s in ANIMATED:
        source = ms.cached(tab.span(s))
        for i, v in enumerate(held[a]):
            ti = t[i] if isinstance(t[i], float) else 0.0
            shown = flag == 1 and ti <= now
            if shown:
                ok &= isinstance(v, float) and isinstance(source[i], float) and v - source[i] == 0
            else:
                ok &= v == "#N/A"
    return Check(formula, 1.0 if ok else 0.0)


IDENTITY = "{1,0,0;0,1,0;0,0,1}"
# each rotation: its axis entry (1 on the diagonal) and where its cos and sin stand (row, col)
ROTATIONS = {"Rv": ("theta_v", (2, 2), (0, 0), (1, 0)), "Ru": ("theta_u", (1, 1), (0, 0), (2, 0)),
             "Rt": ("theta_t", (0, 0), (1, 1), (2, 1))}


def rotation(ms: MassSpringSheet, ts: TimeStateSheet, pr: Parameters) -> Check:
    """Each of Rv, Ru, Rt orthogonal with determinant 1, about its own axis, by its own angle
    (the angle of its cos, sin pair, in degrees); T their product in the paper's order."""
    blocks = {n: f"{TS.name}!{block(TS.cells[n])}" for n in ("Rv", "Ru", "Rt", "T")}
    conditions = [f"COUNT({','.join(blocks.values())})=36"]
    for name, (angle, axis, cos_at, sin_at) in ROTATIONS.items():
        R = blocks[name]
        at = lambda ij, name=name: f"{TS.name}!{offset(TS.cells[name], *ij)}"  # noqa: E731
        conditions += [
            f"MAX(ABS(MMULT({R},TRANSPOSE({R}))-{IDENTITY}))<={EXACT:g}",
            f"ABS(MDETERM({R})-1)<={EXACT:g}", f"ABS({at(axis)}-1)<={EXACT:g}",
            f"ABS(MOD(DEGREES(ATAN2({at(cos_at)},{at(sin_at)}))-{TS.qualified(angle)}+180,360)-180)"
            f"<={EXACT:g}",
        ]
    conditions.append(f"MAX(ABS({blocks['T']}-MMULT(MMULT({blocks['Rv']},{blocks['Ru']}),"
                      f"{blocks['Rt']})))<={EXACT:g}")
    formula = _wrap(list(blocks.values()), conditions)
    held = {n: ts.cached(block(TS.cells[n])) for n in ("Rv", "Ru", "Rt")}
    if _empty([v for b in held.values() for v in b]):
        return Check(formula, EMPTY)
    mats = {n: _numbers(v) for n, v in held.items()}
    if any(v is None for v in mats.values()):
        return Check(formula, 0.0)
    ok = True
    for (name, (_, axis, cos_at, sin_at)), angle_value in zip(ROTATIONS.items(), ts.angles):
        R = mats[name].reshape(3, 3)
        turn = math.degrees(math.atan2(R[sin_at], R[cos_at])) - angle_value + 180
        ok &= bool(np.max(np.abs(R @ R.T - np.eye(3))) <= EXACT and abs(np.linalg.det(R) - 1) <= EXACT
                   and abs(R[axis] - 1) <= EXACT and abs(turn - 360 * math.floor(turn / 360) - 180) <= EXACT)
    product = mats["Rv"].reshape(3, 3) @ mats["Ru"].reshape(3, 3) @ mats["Rt"].reshape(3, 3)
    ok &= bool(np.max(np.abs(ts.T - product)) <= EXACT)
    return Check(formula, 1.0 if ok else 0.0)


def projection(ms: MassSpringSheet, ts: TimeStateSheet, pr: Parameters) -> Check:
    """[x' y' z'] × Tᵀ gives back [t u v] × S row by row (T is orthogonal)."""
    ts_tab, ms_tab = TS.tables["table"], MS.tables["table"]
    P = f"{TS.name}!{ts_tab.cell('x', 0)}:{ts_tab.cell('z', ts_tab.rows - 1)}"
    tuv = _ms(f"{ms_tab.cell('t', 0)}:{ms_tab.cell('v', ms_tab.rows - 1)}")
    T, S = (f"{TS.name}!{block(TS.cells[n])}" for n in ("T", "S"))
    conditions = [f"COUNT({P})={3 * ts_tab.rows}",
                  f"MAX(ABS(MMULT({P},TRANSPOSE({T}))-MMULT({tuv},{S})))"
                  f"<={EXACT:g}*MAX(ABS(MMULT({tuv},{S})))"]
    formula = _wrap([P], conditions)
    empty = not any(a.first == ts_tab.cell("x", 0) for a in ts.arrays)
    if empty:
        return Check(formula, EMPTY)
    held = ms.held
    scaled = np.column_stack([held.t, held.u, held.v]) @ ts.S
    ok = bool(np.max(np.abs(ts.projection @ ts.T.T - scaled)) <= EXACT * np.max(np.abs(scaled)))
    return Check(formula, 1.0 if ok else 0.0)


# -- the Numerics tasks: one step of the method, row by row, on the student's own columns --------
#
# Row r+1 must be the method's step from row r (and RK4's stages of each row its own u, v), to
# round-off relative to the terms of that step. A step whose value reaches ±1E+100 is not
# judged, nor is anything after a row whose u or v is ±1E+100 or beyond (or an error: an
# uncapped column overflows to #NUM! there): so a column with the finished sheet's cap
# MAX(-1E+100,MIN(1E+100,…)) and one without it both pass. A row's error elsewhere fails
# (IFERROR → 1 in the row's residual).

CAP_VALUE = float(CAP)


def _nu(span: str) -> str:
    return f"{NU.name}!{span}"


def _rows(name: str, first: int, last: int) -> str:
    tab = NU.tables["table"]
    return _nu(f"{tab.cell(name, first)}:{tab.cell(name, last)}")


def _below_cap(x: str) -> str:
    """1 where |x| is a number below the cap, else 0 (an error included)."""
    return f"(IFERROR(ABS({x}),{CAP})<{CAP})"


def _steps(live: str, pairs: list[tuple[str, str, str]]) -> list[str]:
    """For each (cell range, what the method gives, the terms' scale): in the rows where `live`
    and the method's value is below the cap, the cell within round-off of it."""
    return [f"MAX(IF({live}*{_below_cap(want)},IFERROR(ABS({got}-({want}))-{EXACT:g}*({scale}),1),-1))<=0"
            for got, want, scale in pairs]


@dataclass(frozen=True)
class _Refs:
    """The Numerics cells a march check reads, as formula texts: m, c, k, Δt and h = Δt/2
    (sheet-qualified absolute references)."""

    m: str
    c: str
    k: str
    dt: str
    h: str


def _par() -> _Refs:
    q = NU.qualified
    return _Refs(q("m"), q("c"), q("k"), q("dt"), q("half"))


def _acc(r: _Refs, u: str, v: str) -> str:
    return f"(-({r.c}*{v}+{r.k}*{u})/{r.m})"


def _march_conditions(names: tuple[str, ...], pr: Parameters) -> list[str]:
    """What every march check starts with: formulas in each column's first, second and last
    rows (not typed numbers, which would pass until a scroll bar moves), the first row u₀, v₀."""
    tab, q = NU.tables["table"], NU.qualified
    u, v = names[0], names[1]
    out = [f"_xlfn.ISFORMULA({_nu(tab.cell(n, i))})" for n in names
           for i in ((0, 1, tab.rows - 1) if n in (u, v) else (0, tab.rows - 1))]
    u_first, v_first = _nu(tab.cell(u, 0)), _nu(tab.cell(v, 0))
    out += [f"ISNUMBER({u_first})", f"ISNUMBER({v_first})",
            f"ABS({u_first}-{q('u0')})<={EXACT:g}*{pr.refs['u_scale']}",
            f"ABS({v_first}-{q('v0')})<={EXACT:g}*{pr.refs['v_scale']}"]
    return out


def _march_formula(method: str, pr: Parameters) -> tuple[str, tuple[str, ...]]:
    """The check's formula for `method` ('euler', 'euler_cromer', 'rk4') and its columns."""
    tab, r = NU.tables["table"], _par()
    n = tab.rows
    stages = tuple(f"rk4_k{i}" for i in range(1, 5)) if method == "rk4" else ()
    names = (f"{method}_u", f"{method}_v", *stages)
    prev = {x: _rows(x, 0, n - 2) for x in names}
    nxt = {x: _rows(x, 1, n - 1) for x in names}
    u, v, un, vn = prev[names[0]], prev[names[1]], nxt[names[0]], nxt[names[1]]
    live = f"{_below_cap(u)}*{_below_cap(v)}"
    # Euler's and Euler–Cromer's v step: v₊ = v + Δt·a(u, v), the terms' scale beside it
    v_step = (vn, f"{v}+{r.dt}*{_acc(r, u, v)}", f"ABS({v})+{r.dt}*({r.c}*ABS({v})+{r.k}*ABS({u}))/{r.m}")
    if method == "euler":
        steps = _steps(live, [(un, f"{u}+{r.dt}*{v}", f"ABS({u})+{r.dt}*ABS({v})"), v_step])
    elif method == "euler_cromer":
        steps = _steps(live, [v_step, (un, f"{u}+{r.dt}*{vn}", f"ABS({u})+{r.dt}*ABS({vn})")])
    else:
        k1, k2, k3, k4 = (prev[f"rk4_k{i}"] for i in range(1, 5))
        h, dt = r.h, r.dt
        ks = f"ABS({k1})+ABS({k2})+ABS({k3})+ABS({k4})"
        pairs = [(un, f"{u}+{dt}/6*({v}+2*({v}+{h}*{k1})+2*({v}+{h}*{k2})+({v}+{dt}*{k3}))",
                  f"ABS({u})+{dt}*ABS({v})+{dt}*{dt}*({ks})"),
                 (vn, f"{v}+{dt}/6*({k1}+2*{k2}+2*{k3}+{k4})", f"ABS({v})+{dt}*({ks})")]
        steps = _steps(live, pairs)
        # each row's stages from its own u, v (every row, the last included)
        a = {x: _rows(x, 0, n - 1) for x in names}
        u, v = a["rk4_u"], a["rk4_v"]
        k1, k2, k3, k4 = (a[f"rk4_k{i}"] for i in range(1, 5))
        ks = f"ABS({k1})+ABS({k2})+ABS({k3})+ABS({k4})"
        scale = f"({r.c}*(ABS({v})+{dt}*({ks}))+{r.k}*(ABS({u})+{dt}*ABS({v})+{dt}*{dt}*({ks})))/{r.m}"
        own = [(k1, _acc(r, u, v)), (k2, _acc(r, f"({u}+{h}*{v})", f"({v}+{h}*{k1})")),
               (k3, _acc(r, f"({u}+{h}*({v}+{h}*{k1}))", f"({v}+{h}*{k2})")),
               (k4, _acc(r, f"({u}+{dt}*({v}+{h}*{k2}))", f"({v}+{dt}*{k3})"))]
        steps += _steps(f"{_below_cap(u)}*{_below_cap(v)}", [(k, want, scale) for k, want in own])
    conditions = [*_march_conditions(names, pr), *steps]
    return _wrap([_rows(x, 0, n - 1) for x in names], conditions), names


def _held(nu: NumericsSheet, name: str) -> tuple[np.ndarray, list]:
    """A column as the formulas compute with it: an empty cell 0, an error or a text NaN."""
    raw = nu.cached(NU.tables["table"].span(name))
    return np.array([0.0 if x is None else np.nan if isinstance(x, str) else float(x) for x in raw]), raw


def _below(x: np.ndarray) -> np.ndarray:
    with np.errstate(invalid="ignore"):
        return np.isfinite(x) & (np.abs(x) < CAP_VALUE)


def _steps_hold(live: np.ndarray, pairs) -> bool:
    """The mirror of _steps."""
    ok = True
    with np.errstate(all="ignore"):
        for got, want, scale in pairs:
            judged = live & _below(want)
            residual = np.abs(got - want) - EXACT * scale
            ok &= not np.any(judged & ~(residual <= 0))  # NaN (an error) fails
    return bool(ok)


def _march_value(method: str, nu: NumericsSheet, pr: Parameters, names: tuple[str, ...]) -> float | str:
    """The NumPy mirror of _march_formula's check."""
    tab, p = NU.tables["table"], nu.params
    col = {x: _held(nu, x) for x in names}
    if _empty([v for _, raw in col.values() for v in raw]):
        return EMPTY
    formulas = all(str(nu.content(tab.cell(x, i))).startswith("=") for x in names
                   for i in ((0, 1, tab.rows - 1) if x in names[:2] else (0, tab.rows - 1)))
    u_all, u_raw = col[names[0]]
    v_all, v_raw = col[names[1]]
    first = (isinstance(u_raw[0], float) and isinstance(v_raw[0], float)
             and abs(u_raw[0] - p.u0) <= EXACT * pr.u_scale and abs(v_raw[0] - p.v0) <= EXACT * pr.v_scale)
    m, c, k, dt, h = p.m, p.c, p.k, p.dt, p.dt / 2

    def acc(u_, v_):
        return -(c * v_ + k * u_) / m

    u, v, un, vn = u_all[:-1], v_all[:-1], u_all[1:], v_all[1:]
    live = _below(u) & _below(v)
    with np.errstate(all="ignore"):
        if method == "euler":
            pairs = [(un, u + dt * v, np.abs(u) + dt * np.abs(v)),
                     (vn, v + dt * acc(u, v), np.abs(v) + dt * (c * np.abs(v) + k * np.abs(u)) / m)]
            ok = _steps_hold(live, pairs)
        elif method == "euler_cromer":
            pairs = [(vn, v + dt * acc(u, v), np.abs(v) + dt * (c * np.abs(v) + k * np.abs(u)) / m),
                     (un, u + dt * vn, np.abs(u) + dt * np.abs(vn))]
            ok = _steps_hold(live, pairs)
        else:
            K = [col[f"rk4_k{i}"][0] for i in range(1, 5)]
            k1, k2, k3, k4 = (x[:-1] for x in K)
            ks = np.abs(k1) + np.abs(k2) + np.abs(k3) + np.abs(k4)
            pairs = [(un, u + dt / 6 * (v + 2 * (v + h * k1) + 2 * (v + h * k2) + (v + dt * k3)),
                      np.abs(u) + dt * np.abs(v) + dt * dt * ks),
                     (vn, v + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4), np.abs(v) + dt * ks)]
            ok = _steps_hold(live, pairs)
            u, v = u_all, v_all
            k1, k2, k3, k4 = K
            ks = np.abs(k1) + np.abs(k2) + np.abs(k3) + np.abs(k4)
            scale = (c * (np.abs(v) + dt * ks) + k * (np.abs(u) + dt * np.abs(v) + dt * dt * ks)) / m
            stages = [(k1, acc(u, v)), (k2, acc(u + h * v, v + h * k1)),
                      (k3, acc(u + h * (v + h * k1), v + h * k2)),
                      (k4, acc(u + dt * (v + h * k2), v + dt * k3))]
            ok &= _steps_hold(_below(u) & _below(v), [(got, want, scale) for got, want in stages])
    return 1.0 if formulas and first and ok else 0.0


def _march(method: str):
    def check(nu: NumericsSheet, pr: Parameters) -> Check:
        formula, names = _march_formula(method, pr)
        return Check(formula, _march_value(method, nu, pr, names))
    check.__doc__ = f"The first row u₀, v₀ and every row the {method} step of the row above."
    return check


MARCHES = {method.upper(): _march(method) for method in METHODS}  # EULER, EULER_CROMER, RK4


CHECKS = {"OMEGA_ALPHA": omega_alpha, "TIME": time_column, "U": displacement, "V": velocity,
          "SPRING": spring, "ANIMATION": animation, "ROTATION": rotation, "PROJECTION": projection}
