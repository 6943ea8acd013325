"""Charts: XY scatter charts over the sheets' cells, one module per sheet.

Charts read their data from cell ranges; XlsxWriter stores each series' cached points from the
cells' cached values, so a previewer draws the curves without recalculating. Axes are fixed
from the build's parameters (paper section 3: "special attention to the scale").
"""
from __future__ import annotations

import math

BLUE = "#1F5FBF"  # static curves (flag F9 = 0)
ORANGE = "#F28E1C"  # animated trace (flag F9 = 1)
GREY = "#7F7F7F"


def nice_bound(x: float) -> float:
    """A round number ≥ x: 1, 1.2, 1.5, 2, 2.5, 3, 4, 5, 6, 8 times a power of ten."""
    if not math.isfinite(x) or x <= 0:
        return 1.0
    p = 10 ** math.floor(math.log10(x))
    for f in (1, 1.2, 1.5, 2, 2.5, 3, 4, 5, 6, 8, 10):
        if f * p >= x * (1 - 1e-12):
            return f * p
    return 10 * p


def line_series(sheet: str, x: str, y: str, colour: str, name: str, width: float = 1.5) -> dict:
    """A scatter series drawn as a line without markers, over ranges like 'B13:B513'."""
    return {
        "name": name,
        "categories": f"='{sheet}'!{x}",
        "values": f"='{sheet}'!{y}",
        "line": {"color": colour, "width": width},
        "marker": {"type": "none"},
    }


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


def add(workbook, worksheet, sheet) -> None:
    """Insert the charts that belong to `sheet` (a sheets.Sheet) into `worksheet`."""
    from . import mass_spring, time_state

    builders = {mass_spring.SHEET: mass_spring.add, time_state.SHEET: time_state.add}
    if sheet.name in builders:
        builders[sheet.name](workbook, worksheet, sheet)
