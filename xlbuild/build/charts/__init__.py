"""Charts: XY scatter charts over the sheets' cells, one module per sheet.

Charts read their data from cell ranges; XlsxWriter stores each series' cached points from the
cells' cached values, so a previewer draws the curves without recalculating. Axes are fixed
from the build's parameters (paper section 3: "special attention to the scale").
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from ...core import model

BLUE = "#1F5FBF"  # static curves (flag F9 = 0)
ORANGE = "#F28E1C"  # animated trace (flag F9 = 1)
GREY = "#7F7F7F"


@dataclass(frozen=True)
class Axes:
    """Fixed axis bounds of sheet 1's charts: t from 0 to t_max, u and v symmetric about 0.

    None means automatic: t_max the last time, and the energy bounds
    |u| ≤ √(u0² + m·v0²/k), |v| ≤ √(v0² + k·u0²/m) (the energy ½mv² + ½ku² never grows),
    with 10 % margin, rounded up to a round number.
    """

    t_max: float | None = None
    u_max: float | None = None
    v_max: float | None = None

    def resolve(self, p, t_end: float) -> Axes:
        """Fill the automatic bounds from parameters `p` and the last time `t_end`."""
        u_bound, v_bound = model.energy_bounds(p.m, p.k, p.u0, p.v0)
        return Axes(
            self.t_max or nice_bound(t_end),
            self.u_max or symmetric_bound(1.1 * u_bound),
            self.v_max or symmetric_bound(1.1 * v_bound),
        )


def nice_bound(x: float) -> float:
    """A round number ≥ x: 1, 1.2, 1.5, 2, 2.5, 3, 4, 5, 6, 8 times a power of ten."""
    if not math.isfinite(x) or x <= 0:
        return 1.0
    p = 10 ** math.floor(math.log10(x))
    for f in (1, 1.2, 1.5, 2, 2.5, 3, 4, 5, 6, 8, 10):
        if f * p >= x * (1 - 1e-12):
            return f * p
    return 10 * p


def _step_125(x: float) -> float:
    """The smallest of 1, 2, 2.5, 5 times a power of ten that is ≥ x (1 for x ≤ 0)."""
    if not x > 0:
        return 1.0
    p = 10 ** math.floor(math.log10(x))
    return next(f * p for f in (1, 2, 2.5, 5, 10) if f * p >= x * (1 - 1e-12))


def tick_step(bound: float) -> float:
    """Grid step for an axis from −bound to bound: a round step dividing bound 2 to 5 times."""
    p = 10 ** math.floor(math.log10(bound))
    for step in sorted((f * p * e for f in (1, 2, 2.5, 5) for e in (0.1, 1)), reverse=True):
        n = bound / step
        if 2 <= n <= 5 and abs(n - round(n)) < 1e-9:
            return step
    return _step_125(bound / 2.5)


def symmetric_bound(x: float) -> float:
    """A round bound ≥ x that is a whole number of round grid steps (ticks on round numbers);
    1 when x is 0 (a mass at rest)."""
    if not x > 0:
        return 1.0
    step = _step_125(x / 2.5)
    return math.ceil(x / step * (1 - 1e-12)) * step


def line_series(sheet, x: str, y: str, colour: str, name: str, width: float = 1.5) -> dict:
    """A scatter series drawn as a line without markers, over ranges like 'B13:B513' of `sheet`
    (a sheets.Sheet, or its name).

    Given the Sheet, the series' cached points are the cells' cached values with #N/A left out,
    so a previewer draws the gaps that Excel draws; XlsxWriter alone would cache #N/A as 0.
    """
    name_of = getattr(sheet, "name", sheet)
    spec = {
        "name": name,
        "categories": f"='{name_of}'!{x}",
        "values": f"='{name_of}'!{y}",
        "line": {"color": colour, "width": width},
        "marker": {"type": "none"},
    }
    if hasattr(sheet, "values"):
        spec["categories_data"] = sheet.values(x)
        spec["values_data"] = sheet.values(y)
    return spec


def axis(title: str, lo: float, hi: float, major: float | None = None, **extra) -> dict:
    """A fixed-scale value axis with a title; labels at the bottom/left edge of the plot."""
    spec = {
        "name": title,
        "min": lo,
        "max": hi,
        "major_gridlines": {"visible": True, "line": {"color": "#E0E0E0"}},
        "label_position": "low",
        "num_font": {"size": 8},
        "name_font": {"size": 9, "bold": False},
    }
    if major:
        spec["major_unit"] = major
    spec.update(extra)
    return spec


def scatter(workbook, title: str, plot: dict, legend: dict | None = None):
    """A straight-line XY scatter chart with its title, inner plot area (fractions) and legend
    (none by default)."""
    ch = workbook.add_chart({"type": "scatter", "subtype": "straight"})
    ch.set_title({"name": title, "name_font": {"size": 10, "bold": True}})
    ch.set_legend(legend or {"none": True})
    ch.set_plotarea({"layout": plot})
    return ch


def insert(worksheet, chart, anchor: str, place: tuple[int, int, int, int], description: str) -> None:
    """Put `chart` at (x offset, y offset, width, height) pixels from cell `anchor`, moving
    with the cells but not resized by them; `description` is its alternative text (what a
    screen reader says of it)."""
    x, y, w, h = place
    chart.set_size({"width": w, "height": h})
    worksheet.insert_chart(anchor, chart, {"x_offset": x, "y_offset": y, "object_position": 3,
                                           "description": description})


def add(workbook, worksheet, sheet) -> None:
    """Insert the charts that belong to `sheet` (a sheets.Sheet) into `worksheet`."""
    from . import mass_spring, numerics, time_state

    builders = {mass_spring.SHEET: mass_spring.add, time_state.SHEET: time_state.add,
                numerics.SHEET: numerics.add}
    if sheet.name in builders:
        builders[sheet.name](workbook, worksheet, sheet)
