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

from ...core.address import absolute, block
from ...core.layout import MASS_SPRING as MS
from ...core.layout import SHEETS
from ...core.tasks import TASKS, Task, span
from . import Sheet
from .checks import CHECKS, EMPTY, Parameters
from .march_checks import MARCHES
from .mass_spring import MassSpringSheet
from .numerics import NumericsSheet
from .time_state import ArrayFormula, TimeStateSheet

L = SHEETS["tasks"]
TS = SHEETS["time_state"]
NU = SHEETS["numerics"]
COARSE_GRID = 0.5  # rate·Δt above this: the differences are too rough to check (the note says)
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
