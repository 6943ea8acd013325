"""The time-state chart of sheet 2 (paper figures 18, 19), and the sheet's array formulas.

The chart is an XY scatter of the projection on the x'y' plane: the curve in blue, its animated
copy in orange over it, and the t, u and v axes as three grey segments from the origin, labelled
at their ends, so that the student sees what the rotation did. Its axes are fixed from the
build's projection with equal scale on x' and y' (a grid of squares), so a rotation looks like
one: the plot area is sized to the data's aspect ratio, not the other way round.
"""
from __future__ import annotations

import math

from xlsxwriter.utility import xl_cell_to_rowcol, xl_rowcol_to_cell

from ...core.layout import SHEETS
from . import BLUE, GREY, ORANGE, axis, line_series, nice_bound

L = SHEETS["time_state"]
SHEET = L.name

SIZE = (640, 440)  # the chart, in pixels
# room around the plot area for the title (top), tick labels and axis titles (left, bottom)
MARGIN = {"left": 58, "right": 16, "top": 34, "bottom": 46}
GRID_PX = 60  # gridlines at least this many pixels apart


def add(workbook, worksheet, sheet) -> None:
    """Insert the x'y' chart of `sheet`, a sheets.time_state.TimeStateSheet."""
    worksheet.insert_chart(L.cells["chart"], chart(workbook, sheet),
                           {"object_position": 3, "description": sheet.texts["charts"]["time_state_alt"]})


def cached(series: dict, xs, ys) -> dict:
    """`series` with its points cached from the array block's values: a chart's cache is what a
    previewer draws, and the Sheet's cells (which line_series reads) hold no array block."""
    series["categories_data"] = [float(x) for x in xs]
    series["values_data"] = [float(y) for y in ys]
    return series


def chart(workbook, sheet):
    """The x'y' scatter: curve, animated copy, the three axes; equal scale on both axes."""
    say = sheet.texts["charts"]
    tab = L.tables["table"]
    span = tab.span
    ch = workbook.add_chart({"type": "scatter", "subtype": "straight"})
    ch.set_title({"name": say["time_state"],
                  "name_font": {"size": 10, "bold": True}})
    ch.set_legend({"none": True})

    P, A = sheet.projection, sheet.axis_projection
    ch.add_series(cached(line_series(SHEET, span("x"), span("y"), BLUE, say["curve"], 1.25),
                         P[:, 0], P[:, 1]))
    # the animated copy is ordinary cells: line_series reads their cached values from the Sheet
    ch.add_series(line_series(sheet, span("anim_x"), span("anim_y"), ORANGE,
                              say["curve_animated"], 2.25))
    r0, c0 = xl_cell_to_rowcol(L.cells["axis_projection"])  # x' then y', origin/end rows
    for k, name in enumerate(("t", "u", "v")):
        x, y = (f"{xl_rowcol_to_cell(r0 + 2 * k, col)}:{xl_rowcol_to_cell(r0 + 2 * k + 1, col)}"
                for col in (c0, c0 + 1))
        series = cached(line_series(SHEET, x, y, GREY, say["axis"].format(name=name), 1.0),
                        A[2 * k:2 * k + 2, 0], A[2 * k:2 * k + 2, 1])
        series["line"]["dash_type"] = "dash"
        # the name at the end point only: a blank custom label at the origin, the name as the
        # end's custom text. (Labels showing the series name, or a deleted label, are lost on
        # Gnumeric, which warns about them; LibreOffice shows a custom text only when the
        # labels also show something, here the value, which the custom texts replace.)
        font = {"size": 9, "bold": True, "color": "#404040"}
        series["data_labels"] = {"value": True, "position": "right", "font": font,
                                 "custom": [{"value": " "},
                                            {"value": say["axis"].format(name=name), "font": font}]}
        ch.add_series(series)

    (x_lo, x_hi), (y_lo, y_hi), step, layout = equal_scale_bounds(sheet)
    hidden_line = {"line": {"none": True}}
    ch.set_x_axis(axis(say["x_prime"], x_lo, x_hi, step, **hidden_line))
    ch.set_y_axis(axis(say["y_prime"], y_lo, y_hi, step, **hidden_line))
    ch.set_plotarea({"layout": layout})
    ch.set_size({"width": SIZE[0], "height": SIZE[1]})
    return ch


def equal_scale_bounds(sheet):
    """Axis bounds, the common gridline step and the plot-area layout for equal scale.

    The bounds are whole multiples of one round step around the curve and the axes drawn; the
    plot area gets the aspect ratio of the two ranges, so a unit is as long on x' as on y'.
    """
    xs, ys = list(sheet.drawn[:, 0]), list(sheet.drawn[:, 1])  # the finished curve's and axes
    lo_x, hi_x, lo_y, hi_y = min(xs), max(xs), min(ys), max(ys)
    pad = 0.03 * max(hi_x - lo_x, hi_y - lo_y, 1e-300)
    lo_x, hi_x, lo_y, hi_y = lo_x - pad, hi_x + pad, lo_y - pad, hi_y + pad
    w_max = SIZE[0] - MARGIN["left"] - MARGIN["right"]
    h_max = SIZE[1] - MARGIN["top"] - MARGIN["bottom"]
    per_px = max((hi_x - lo_x) / w_max, (hi_y - lo_y) / h_max)
    step = nice_bound(per_px * GRID_PX)
    a, b = math.floor(lo_x / step), math.ceil(hi_x / step)
    c, d = math.floor(lo_y / step), math.ceil(hi_y / step)
    px = min(w_max / (b - a), h_max / (d - c))  # pixels per grid square
    # widen the range with room to spare by whole squares, both sides alike
    extra_x = max(0, math.floor(w_max / px + 1e-9) - (b - a))
    extra_y = max(0, math.floor(h_max / px + 1e-9) - (d - c))
    a, b = a - extra_x // 2, b + (extra_x - extra_x // 2)
    c, d = c - extra_y // 2, d + (extra_y - extra_y // 2)
    w, h = (b - a) * px, (d - c) * px
    left = MARGIN["left"] + (w_max - w) / 2
    top = MARGIN["top"] + (h_max - h) / 2
    layout = {"x": left / SIZE[0], "y": top / SIZE[1], "width": w / SIZE[0], "height": h / SIZE[1]}
    return (_round(a * step), _round(b * step)), (_round(c * step), _round(d * step)), step, layout


def _round(x: float) -> float:
    return float(f"{x:.12g}")
