"""Sheet 3 charts: u(t) of the three methods over the exact curve, and their energies.

The exact curve is sheet 1's blue, wide and half transparent, so each method shows where it
leaves it; RK4 is dashed, as it stays on the exact curve. The u axis is sheet 1's (a method that grows
leaves the plot, as it leaves the motion); the energy axis is logarithmic, fixed from the
build's values, so Euler's growth by orders of magnitude and a decay both fit.
"""
from __future__ import annotations

import math

import numpy as np

from ...core.layout import MASS_SPRING as MS
from ...core.layout import SHEETS
from . import BLUE, Axes, axis, insert, line_series, nice_bound, scatter, tick_step

L = SHEETS["numerics"]
SHEET = L.name
# Okabe–Ito colours, told apart under deuteranopia and protanopia (tests/test_access.py): RK4 black
# and dashed, since its reddish purple came within 15 of Euler–Cromer's green under deuteranopia
COLOURS = {"euler": "#D55E00", "euler_cromer": "#009E73", "rk4": "#000000"}
PLACES = {"u": (0, 0, 620, 330), "energy": (0, 340, 620, 330)}  # x, y offset, width, height (px)
PLOT = {"x": 0.12, "y": 0.12, "width": 0.84, "height": 0.62}
DECADES = 30  # the energy axis spans at most this many powers of ten below its top
ABOVE = 20  # and reaches at most this many above the exact energy's largest: a method that grew
# to the cap (1E+205 J) leaves the plot, as Euler's u leaves the u chart


def _chart(workbook, title: str):
    return scatter(workbook, title, PLOT, {"position": "bottom", "font": {"size": 8}})


def _exact(series: dict) -> dict:
    """The exact curve wide and half transparent: a method's thin line shows through it,
    whichever a program draws on top (LibreOffice draws the first series last)."""
    series["line"].update(width=4.5, transparency=50)
    return series


def energy_bounds(exact: np.ndarray, energies: list[np.ndarray]) -> tuple[float, float]:
    """Powers of ten around every positive energy: the top above the largest but at most ABOVE
    decades above the exact energy's, the bottom below the smallest but at most DECADES below
    the top (0.1 to 10 when nothing is positive)."""
    values = np.concatenate([e[e > 0] for e in (exact, *energies)])
    if not values.size:
        return 0.1, 10.0
    top = math.ceil(math.log10(float(values.max())) + 1e-12)
    if np.any(exact > 0):
        top = min(top, math.ceil(math.log10(float(exact.max())) + 1e-12) + ABOVE)
    bottom = max(math.floor(math.log10(float(values.min()))), top - DECADES)
    return 10.0 ** bottom, 10.0 ** max(top, bottom + 1)


def add(workbook, worksheet, sheet) -> None:
    """Insert the two charts of `sheet` (a NumericsSheet), axes fixed from the finished
    workbook's values (an exercise's are the same: its curves appear as they are filled in)."""
    say = sheet.texts["charts"]
    tab, ms_tab = L.tables["table"], MS.tables["table"]
    ax = (sheet.axes or Axes()).resolve(sheet.params, sheet.t_end)

    u = _chart(workbook, say["numerics_u"])
    u.add_series(_exact(line_series(sheet, tab.span("t"), tab.span("exact"), BLUE, say["exact"])))
    _methods(u, sheet, "u")
    u.set_x_axis(axis(say["t_axis"], 0, ax.t_max, nice_bound(ax.t_max / 5)))
    u.set_y_axis(axis(say["u_axis"], -ax.u_max, ax.u_max, tick_step(ax.u_max)))
    insert(worksheet, u, L.cells["chart"], PLACES["u"], say["numerics_u_alt"])

    lo, hi = energy_bounds(sheet.finished_energy, [m.energy for m in sheet.finished.values()])
    e = _chart(workbook, say["numerics_energy"])
    exact = _exact(line_series(SHEETS["mass_spring"].name, ms_tab.span("t"), ms_tab.span("energy"),
                               BLUE, say["exact"]))
    exact["categories_data"] = [float(x) for x in sheet.t]
    exact["values_data"] = [float(x) if x > 0 else None for x in sheet.exact_energy]  # log axis
    e.add_series(exact)
    _methods(e, sheet, "energy")
    e.set_x_axis(axis(say["t_axis"], 0, ax.t_max, nice_bound(ax.t_max / 5)))
    e.set_y_axis(axis(say["e_axis"], lo, hi, None, log_base=10, crossing=lo, num_format="0E+0"))
    insert(worksheet, e, L.cells["chart"], PLACES["energy"], say["numerics_energy_alt"])


def _methods(chart, sheet, column: str) -> None:
    """One series per method over its `column` ('u', 'energy'); RK4 dashed, as it stays on the
    exact curve."""
    say = sheet.texts["charts"]
    tab = L.tables["table"]
    for name in ("euler", "euler_cromer", "rk4"):
        series = line_series(sheet, tab.span("t"), tab.span(f"{name}_{column}"), COLOURS[name], say[name])
        if name == "rk4":
            series["line"]["dash_type"] = "dash"
        chart.add_series(series)
