"""Sheet 1 charts (paper figures 4, 6, 12): time–displacement, the state curve, the spring with
its mass, and energy (beyond the paper).

Each static curve is blue; each animated trace (columns F, H:I, #N/A beyond the current time or
while flag F9 = 0) is orange over it. Axes are fixed so that a change of parameter shows as a
change of curve, not of axis labels.
"""
from __future__ import annotations

import math

import numpy as np

from ...core.layout import MASS_SPRING as L
from . import (
    BLUE,
    GREY,
    ORANGE,
    Axes,
    axis,
    insert,
    line_series,
    nice_bound,
    scatter,
    symmetric_bound,
    tick_step,
)

SHEET = L.name
# (x offset, y offset, width, height) in pixels from the layout's chart cell
PLACES = {
    "time": (0, 0, 520, 280),
    "state": (530, 0, 330, 280),
    "spring": (870, 0, 230, 570),
    "energy": (0, 290, 520, 280),
}
PLOT = {"x": 0.16, "y": 0.12, "width": 0.78, "height": 0.72}  # inner plot area, fractions


def _chart(workbook, title: str, plot: dict = PLOT):
    return scatter(workbook, title, plot)


def _insert(worksheet, chart, place: str, say) -> None:
    insert(worksheet, chart, L.cells["chart"], PLACES[place], say[f"{place}_alt"])


def add(workbook, worksheet, sheet) -> None:
    """Insert sheet 1's four charts, their axes fixed from the build's parameters."""
    say = sheet.texts["charts"]
    tab = L.tables["table"]
    span = tab.span
    axes: Axes = sheet.axes or Axes()
    ax = axes.resolve(sheet.params, float(sheet.t[-1]))

    time = _chart(workbook, say["time"])
    time.add_series(line_series(sheet, span("t"), span("u"), BLUE, say["u_series"]))
    time.add_series(line_series(sheet, span("t"), span("anim_u"), ORANGE, say["u_animated"], 2.25))
    time.set_x_axis(axis(say["t_axis"], 0, ax.t_max, nice_bound(ax.t_max / 5)))
    time.set_y_axis(axis(say["u_axis"], -ax.u_max, ax.u_max, tick_step(ax.u_max)))
    _insert(worksheet, time, "time", say)

    state = _chart(workbook, say["state"])
    state.add_series(line_series(sheet, span("u"), span("v"), BLUE, say["state_series"]))
    state.add_series(line_series(sheet, span("anim_state_u"), span("anim_state_v"), ORANGE,
                                 say["state_animated"], 2.25))
    state.set_x_axis(axis(say["u_axis"], -ax.u_max, ax.u_max, tick_step(ax.u_max)))
    state.set_y_axis(axis(say["v_axis"], -ax.v_max, ax.v_max, tick_step(ax.v_max)))
    _insert(worksheet, state, "state", say)

    _spring_chart(workbook, worksheet, sheet)

    energy = _chart(workbook, say["energy"], dict(PLOT, height=0.64))  # room for the legend below
    energy.set_legend({"position": "bottom", "font": {"size": 8}})
    for name, col, colour in ((say["kinetic"], "kinetic", "#2CA02C"),
                              (say["potential"], "potential", "#9467BD"),
                              (say["total"], "energy", "#000000")):
        energy.add_series(line_series(sheet, span("t"), span(col), colour, name))
    energy.set_x_axis(axis(say["t_axis"], 0, ax.t_max, nice_bound(ax.t_max / 5)))
    # the energy never exceeds its start; the finished table's, so that the exercise's axis
    # (its u and v empty, 0 at first) holds the students' curve too
    p, u, v = sheet.params, sheet.u, sheet.v
    e_max = symmetric_bound(1.1 * float(0.5 * p.m * v[0] * v[0] + 0.5 * p.k * u[0] * u[0]))
    energy.set_y_axis(axis(say["e_axis"], 0, e_max, tick_step(e_max)))
    _insert(worksheet, energy, "energy", say)


def _spring_chart(workbook, worksheet, sheet) -> None:
    """The spring through its vertices, the mass a square at vertex 0 (its centre), axes of equal
    scale so that the spring stretches and compresses while the axes stay put."""
    say = sheet.texts["charts"]
    vert = L.tables["vertices"]
    L0 = L.constants["spring"]["L0"]
    _, _, w, h = PLACES["spring"]
    # the spring and its mass at every time of the table: the mass (vertex 0, drawn about 0.1·L0
    # high) reaches the lowest u, vertex 1 sits L0/10 above the highest, the fixed end is at L0
    u = sheet.u
    low, high = min(0.0, float(np.min(u))), max(0.0, float(np.max(u)))
    y_lo = -nice_bound(-low + 0.1 * L0)
    y_hi = nice_bound(max(1.1 * L0, high + 0.2 * L0))
    step = nice_bound((y_hi - y_lo) / 6)  # ticks on whole steps from 0: bounds on the grid
    y_lo, y_hi = -math.ceil(-y_lo / step - 1e-9) * step, math.ceil(y_hi / step - 1e-9) * step
    px_per_unit = PLOT["height"] * h / (y_hi - y_lo)
    x_half = PLOT["width"] * w / px_per_unit / 2

    ch = _chart(workbook, say["spring"])
    ch.add_series(line_series(sheet, vert.span("x"), vert.span("y"), GREY, say["spring_series"], 1.75))
    mass = line_series(sheet, vert.cell("x", 0), vert.cell("y", 0), BLUE, say["mass"])
    side = max(6, min(40, round(0.1 * L0 * px_per_unit * 0.75 * 1.6)))  # ≈ the spring's width
    mass.update(line={"none": True}, marker={"type": "square", "size": side,
                "fill": {"color": BLUE}, "border": {"color": "#0B2E66"}})
    ch.add_series(mass)
    ch.set_x_axis(axis(say["x_axis"], -x_half, x_half, None, visible=False, crossing=-x_half,
                       major_gridlines={"visible": False}))
    ch.set_y_axis(axis(say["y_axis"], y_lo, y_hi, step))
    _insert(worksheet, ch, "spring", say)
