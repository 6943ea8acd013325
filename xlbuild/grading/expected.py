"""What the checker reads from a returned workbook and writes into it: the cells of every task and
input (area, formula_area), the inputs the file holds (file_inputs) and the checker's own
(second_inputs), and xlbuild's own finished cells for any inputs (expected)."""
from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from ..build import sliders
from ..build.sheets import numerics
from ..core import model
from ..core.address import cell, rc
from ..core.errors import ParameterError
from ..core.layout import SHEETS
from ..core.params import Params, check
from ..core.tasks import TASKS

MS, TS, NU = SHEETS["mass_spring"], SHEETS["time_state"], SHEETS["numerics"]
MARCHES = {method.upper(): method for method in numerics.METHODS}  # a Numerics task -> its method
DRIFT_ROWS = 6  # a reference that moves on fill-down moves from the fill's first row on
INPUTS = ("m", "c", "k", "u0", "v0", "dt")
ANGLES = ("theta_v", "theta_u", "theta_t")
TIME_HELPER = MS.tables["helpers"].cell("position", list(sliders.SPEC["mass_spring"]).index("time"))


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
    return [place for task in TASKS for place in task.places()]


def area() -> dict[str, list[str]]:
    """The spans whose values the checker reads: every task's cells and every input."""
    out: dict[str, list[str]] = {}
    for sheet, span in _task_spans():
        out.setdefault(sheet, []).append(span)
    out[MS.name] = [*(MS.cells[n] for n in INPUTS), TIME_HELPER, *out[MS.name]]
    out[TS.name] = [*(TS.cells[n] for n in (*ANGLES, "scale")), *out[TS.name]]
    return out


def cells(span: str) -> list[tuple[int, int]]:
    first, _, last = span.partition(":")
    (r0, c0), (r1, c1) = rc(first), rc(last or first)
    return [(r, c) for r in range(r0, r1 + 1) for c in range(c0, c1 + 1)]


def number(x) -> float | None:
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
            x = number(rows.get(rc(lay.cells[name])))
            if x is None:
                return f"layout not recognised: {lay.name}!{lay.cells[name]} ({name}) is not a number"
            got[name] = x
    got["time_scale"] = got.pop("scale")
    try:
        params = Params(**{n: check(n, v) for n, v in got.items()})
    except ParameterError as e:
        return f"inputs outside xlbuild's ranges: {e}"
    row = number(ms.get(rc(TIME_HELPER)))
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
    from ..build import workbook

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

