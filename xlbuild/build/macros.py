"""The VBA modules of an .xlsm, from templates/vba/: the finished workbook's Animation (the
layout's sheets, ranges, rows and columns and the workbook's own formulas filled in) and the
exercise's, which only moves the t scroll bar."""
from __future__ import annotations

from ..core.address import col_index, rc
from ..core.layout import MASS_SPRING, SHEETS
from ..core.templates import TEMPLATES
from .sheets import Sheet

VBA_SOURCE = TEMPLATES / "vba" / "Animation.bas"
EXERCISE_SOURCE = TEMPLATES / "vba" / "ExerciseAnimation.bas"


def animation_macro(sheets: list[Sheet]) -> str:
    """templates/vba/Animation.bas with the layout's sheets, ranges, rows and columns and the
    workbook's own formulas filled in (ResetAnimation puts them back after Animate has
    overwritten them with values)."""
    ms, ts = sheets[0], sheets[1]
    TS = SHEETS["time_state"]
    ms_tab, ts_tab = MASS_SPRING.tables["table"], TS.tables["table"]
    formulas = {
        "time": ms.content(MASS_SPRING.cells["time"]), "flag": ms.content(MASS_SPRING.cells["flag"]),
        **{n: ms.content(ms_tab.cell(n, 0)) for n in ("anim_u", "anim_state_u", "anim_state_v")},
        **{f"anim_{a}": ts.content(ts_tab.cell(f"anim_{a}", 0)) for a in "xyz"},
    }
    missing = [k for k, v in formulas.items() if not isinstance(v, str)]
    if missing:
        raise ValueError(f"no formula for {missing} in the sheets")
    fill = {f"formula_{k}": v.replace('"', '""') for k, v in formulas.items()}
    fill.update(_vba_places(ms_tab, ("t", "u", "v", "anim_u", "anim_state_u", "anim_state_v")))
    fill.update(_vba_places(ts_tab, ("x", "y", "z", "anim_x", "anim_y", "anim_z")))
    for name in ("time", "flag"):
        row, col = rc(MASS_SPRING.cells[name])
        fill.update({f"{name}_cell": MASS_SPRING.cells[name], f"{name}_row": row + 1,
                     f"{name}_col": col + 1})
    for name, tab, first, last in (("tuv", ms_tab, "t", "v"), ("anim_state", ms_tab, "anim_state_u",
                                   "anim_state_v"), ("anim_xyz", ts_tab, "anim_x", "anim_z")):
        a, b = tab.cell(first, 0), tab.cell(last, tab.rows - 1)
        fill.update({name: f"{a}:{b}", f"{name}_first": a, f"{name}_last": b})
    fill["xyz_cols"] = f"{ts_tab.columns['x']}:{ts_tab.columns['z']}"
    fill["anim_xyz_cols"] = f"{ts_tab.columns['anim_x']}:{ts_tab.columns['anim_z']}"
    fill.update(ms=MASS_SPRING.name, ts=TS.name, first_row=ms_tab.first_row, last_row=ms_tab.last_row)
    if (ts_tab.first_row, ts_tab.last_row) != (ms_tab.first_row, ms_tab.last_row):
        raise ValueError("layout.toml: the macro copies TimeState's rows beside MassSpring's")
    return VBA_SOURCE.read_text(encoding="cp1252").format_map(fill)


def _vba_places(tab, names) -> dict:
    """Each column's span ('F13:F513'), first and last cell, and number (Cells(row, 6))."""
    out = {}
    for n in names:
        out.update({n: tab.span(n), f"{n}_first": tab.cell(n, 0), f"{n}_last": tab.cell(n, tab.rows - 1),
                    f"{n}_col": col_index(tab.columns[n]) + 1})
    return out


def exercise_macro(sheets: list[Sheet]) -> str:
    """templates/vba/ExerciseAnimation.bas for the built sheets: the t bar's cell and range."""
    ms = sheets[0]
    anchor = SHEETS["mass_spring"].scroll_bars["time"]
    bar = next(b for b in ms.scroll_bars if b.anchor == anchor)
    text = EXERCISE_SOURCE.read_text(encoding="cp1252")
    return text.format_map({"ms": ms.name, "helper": bar.link, "last": bar.max})
