"""The `formulas` engine recalculates every formula of MassSpring: its results equal the cached
values the writer stored, and the model, in every damping regime.

Loading a workbook into `formulas` costs ~20 s, so the engine loads one workbook and is then
recalculated with each case's inputs. That is sound because every case's workbook carries the
same formula text (asserted below); only the input cells and the cached values differ.
"""
from __future__ import annotations

import math

import formulas
import numpy as np
import pytest
from cases import CASES
from workbooks import TABLE_ROWS, build, cached, column_scales, formulas_of, recalculate

from xlbuild.core import model
from xlbuild.core.layout import MASS_SPRING as L

ANIMATION_COLUMNS = {L.tables["table"].columns[n] for n in ("anim_u", "anim_state_u", "anim_state_v")}


@pytest.mark.parametrize("case", list(CASES))
def test_recalculated_equals_cached_and_model(engine, tmp_path, case):
    p = CASES[case]
    path = build(tmp_path, **p)
    # Only the scroll-bar scaling of a widened range may differ (e.g. C4 = L41/1000 for
    # m = 0.001): the engine overrides those parameter cells with the case's inputs anyway.
    mine, theirs = formulas_of(path), formulas_of(engine[0])
    differ = {(sh, ref) for sh in theirs for ref in theirs[sh] if mine[sh].get(ref) != theirs[sh][ref]}
    assert differ <= {(L.name, L.cells[n]) for n in ("m", "c", "k", "u0", "v0")}, differ
    stored = cached(path)[L.name]
    inputs = {L.cells[n]: p[n] for n in ("m", "c", "k", "u0", "v0", "dt")}
    got = recalculate(engine, inputs)[L.name.upper()]
    scale = column_scales(stored)
    checked = 0
    for cell, text in formulas_of(path)[L.name].items():
        value, want = got[cell], stored.get(cell, "")  # openpyxl reads a cached "" as None
        col = cell.rstrip("0123456789")
        if isinstance(value, formulas.functions.XlError) or str(value).startswith("#"):
            assert col in ANIMATION_COLUMNS and str(value) == "#N/A", f"{cell} {text} -> {value}"
            assert want == "#N/A", f"{cell}: cached {want!r}, engine #N/A"
        elif isinstance(want, str):
            assert str(value) == want, f"{cell}: cached {want!r}, engine {value!r}"
        else:
            value = float(value)
            assert math.isfinite(value), f"{cell} = {value}"
            assert abs(value - want) <= 1e-9 * max(scale[col], 1e-300), (
                f"{case} {cell}: cached {want!r}, engine {value!r}")
        checked += 1
    assert checked > 3000

    # and the table against the model, evaluated afresh
    tab = L.tables["table"]
    t = model.times(p["dt"], TABLE_ROWS)
    u, v = model.motion(p["m"], p["c"], p["k"], p["u0"], p["v0"], t)
    for name, ref in (("t", t), ("u", u), ("v", v)):
        eng = np.array([float(got.get(tab.cell(name, i), stored.get(tab.cell(name, i))))
                        for i in range(tab.rows)])
        assert np.max(np.abs(eng - ref)) <= 1e-9 * np.max(np.abs(ref)), name


def _corners():
    """Positions of every scroll bar at the corners students can reach: all at their minimum,
    all at their maximum, and the mixed extremes of m, c and k (light and stiff, heavy and soft,
    light with the strongest damping), with the time bar at t = 0 and at the end."""
    from xlbuild.build import workbook
    from xlbuild.core.layout import SHEETS

    # each bar by the name of the cell it drives (the layout's): m, c, k, u0, v0, time, theta_v, …
    names = {(s.name, anchor): name for s in SHEETS.values() for name, anchor in s.scroll_bars.items()}
    bars = {names[b.sheet, b.anchor]: b for s in workbook.build() for b in s.scroll_bars}
    lo = {k: b.min for k, b in bars.items()}
    hi = {k: b.max for k, b in bars.items()}
    mixes = [
        dict(lo), dict(hi),
        dict(lo, c=hi["c"]),                          # lightest, softest, strongest damping
        dict(hi, c=lo["c"]),                          # heaviest, stiffest, undamped
        dict(lo, k=hi["k"], c=lo["c"], time=hi["time"]),  # fastest oscillation
        dict(hi, k=lo["k"], time=lo["time"]),         # heaviest, softest, damped, t = 0
    ]
    return bars, mixes


@pytest.mark.parametrize("corner", range(6))
def test_every_reachable_scroll_bar_corner_leaves_no_error_cell(engine, corner):
    """Moving the bars as far as they go gives no #NUM!, #DIV/0! or #VALUE! anywhere."""
    path, xl = engine
    bars, mixes = _corners()
    positions = mixes[corner]
    inputs = {}
    for label, pos in positions.items():
        bar = bars[label]
        inputs[f"'[{path.name}]{bar.sheet.upper()}'!{bar.link}"] = pos
    sol = xl.calculate(inputs=inputs)
    shown = 0
    for key, v in sol.items():
        for value in np.ravel(v.value):
            if isinstance(value, formulas.functions.XlError) or str(value).startswith("#"):
                assert str(value) == "#N/A", f"{key} -> {value} at {positions}"
            elif isinstance(value, (int, float, np.floating)) and not isinstance(value, bool):
                assert math.isfinite(float(value)), f"{key} -> {value} at {positions}"
                shown += 1
    assert shown > 5000
