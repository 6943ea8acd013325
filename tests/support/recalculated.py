"""The checks of a recalculated workbook: what LibreOffice, Gnumeric or `formulas` computed from
a file xlbuild wrote, read as rows of cells (tests/support/spreadsheets.py's shape).

- :func:`error_cells` -- every cell holding an error, but the deliberate ``#N/A`` gaps of the
  animation columns (their formulas end in NA(): MassSpring's and TimeState's);
- :func:`differences` -- one sheet, cell for cell, against the values the file caches, numbers
  compared by a rule the caller gives;
- :func:`differences_from_cache` -- every sheet so, each number within :data:`TOLERANCE` of the
  scale its rounding is measured on (see the function).

The scales are the test suite's own (tests/test_sweep.py's docstring says why each); only the
cells' places come from the layout, as every test reads them.
"""
from __future__ import annotations

import math
from collections.abc import Callable

from spreadsheets import CellError, Rows

from xlbuild.core.layout import MASS_SPRING as MS
from xlbuild.core.layout import SHEETS

TOLERANCE = 1e-9
"""A recalculated number may differ from the cached one by this much of its scale."""

TS, NUM = SHEETS["time_state"], SHEETS["numerics"]
TAB, TS_TAB, NUM_TAB = MS.tables["table"], TS.tables["table"], NUM.tables["table"]
NA_COLUMNS = {(MS.name, TAB.columns[n]) for n in ("anim_u", "anim_state_u", "anim_state_v")} | {
    (TS.name, TS_TAB.columns[n]) for n in ("anim_x", "anim_y", "anim_z")}
"""(sheet, column) of the deliberate #N/A gaps: the animation columns of both tables."""

# The spring's x column holds ±Sx/2, about 0 when the spring is drawn straight (θ = ±90°, where
# S·cos θ is 9e-17 in double and -4e-20 in extended precision): its scale is S/2 regardless.
COLUMN_FLOOR = {(MS.name, MS.tables["vertices"].columns["x"]): MS.constants["spring"]["S"] / 2}
# ω, β and the period are ill-conditioned near critical damping (tests/test_sweep.py's docstring):
# ω and β are compared on the scale ω₀, the period as the frequency 2π/T on the same scale.
FREQUENCIES = {MS.cells["omega"], MS.cells["beta"]}
PERIOD = MS.cells["period"]
# Numerics (issue 15): each method's error column, and its largest |error| (M5:O5), is the
# difference of two nearly equal u's, the method's and MassSpring's exact u (column B). A last-bit
# difference of the exact u between programs is ~1e-16 of u, and RK4's error can itself be 1e-10
# of u (over- and critically damped): measured on its own scale, the u's rounding would be
# charged to the error. So those cells are measured on the scale of the u's they subtract. The
# energy drifts (M6:O6) share columns with RK4's stages: quotients, measured relative to themselves.
METHODS = ("euler", "euler_cromer", "rk4")
ERROR_OF = {NUM_TAB.columns[f"{n}_error"]: (NUM_TAB.columns[f"{n}_u"], NUM_TAB.columns["exact"])
            for n in METHODS}
SUMMARY_ERROR = {NUM.cells[f"max_error_{n}"]: NUM_TAB.columns[f"{n}_error"] for n in METHODS}
DRIFTS = {NUM.cells[f"drift_{n}"] for n in METHODS}


def col_name(index: int) -> str:
    """0 -> 'A', 26 -> 'AA'."""
    name, index = "", index + 1
    while index:
        index, r = divmod(index - 1, 26)
        name = chr(65 + r) + name
    return name


def col_index(name: str) -> int:
    """'A' -> 0, the inverse of col_name."""
    index = 0
    for ch in name:
        index = index * 26 + ord(ch) - 64
    return index - 1


def omega0(p: dict) -> float:
    """√(k/m): the scale of ω and β, which range over [0, ω₀] near critical damping."""
    return math.sqrt(p["k"] / p["m"])


def error_cells(rows: dict[str, Rows]) -> list[str]:
    """Cells showing an error other than a deliberate #N/A gap, as 'Sheet!C13=#VALUE!'."""
    bad = []
    for sheet, grid in rows.items():
        for r, row in enumerate(grid):
            for c, v in enumerate(row):
                if isinstance(v, CellError):
                    col = col_name(c)
                    if not (v == "#N/A" and (sheet, col) in NA_COLUMNS):
                        bad.append(f"{sheet}!{col}{r + 1}={v}")
    return bad


Close = Callable[[int, str, float, float], bool]
"""close(row, column, got, cached): whether a recalculated number is near enough the cached one
(row 1-based, column in letters)."""


def differences(got: Rows, cached: Rows, close: Close, program: str = "program") -> list[str]:
    """The cells of one sheet whose value in `got` is not the one `cached` in the file: an error
    by its spelling, a number when `close` says so, an empty cell as None or '', anything else
    by equality; each as 'C13: program 1.5, cached 2.5'."""
    bad = []
    for r, row in enumerate(cached):
        for c, want in enumerate(row):
            have = got[r][c] if r < len(got) and c < len(got[r]) else None
            col = col_name(c)
            if isinstance(want, CellError) or isinstance(have, CellError):
                ok = str(have) == str(want)
            elif isinstance(want, float):
                ok = isinstance(have, (int, float)) and close(r + 1, col, have, want)
            elif want in (None, ""):
                ok = have in (None, "")
            else:
                ok = have == want
            if not ok:
                bad.append(f"{col}{r + 1}: {program} {have!r}, cached {want!r}")
    return bad


def numerics_scale(ref: str, scales: dict[int, float]) -> float:
    """The scale of a number on Numerics (column index -> the column's scale in `scales`): its
    column's, but an error's (and a largest |error|'s) is that of the u's it subtracts."""
    col = SUMMARY_ERROR.get(ref, ref.rstrip("0123456789"))
    if col in ERROR_OF:
        return max(scales.get(col_index(c), 0.0) for c in (col, *ERROR_OF[col]))
    return scales.get(col_index(col), 0.0)


def differences_from_cache(rows: dict[str, Rows], stored: dict[str, Rows], p: dict) -> list[str]:
    """Cells whose value differs from the one cached in the file, as 'Sheet!C13: …' (numbers:
    beyond TOLERANCE of the column's scale among the cached values; ω, β and the period on ω₀ of
    the inputs `p`; Numerics' errors on their u's, its drifts relative to themselves)."""
    bad = []
    w0 = omega0(p)
    for sheet, grid in stored.items():
        scales: dict[int, float] = {}
        for row in grid:
            for c, v in enumerate(row):
                if isinstance(v, float):
                    scales[c] = max(scales.get(c, COLUMN_FLOOR.get((sheet, col_name(c)), 0.0)), abs(v))
        bad += [f"{sheet}!{line}" for line in differences(rows[sheet], grid, _closeness(sheet, scales, w0))]
    return bad


def _closeness(sheet: str, scales: dict[int, float], w0: float) -> Close:
    """differences_from_cache's rule for the numbers of one sheet."""
    def close(row: int, col: str, got: float, want: float) -> bool:
        ref = f"{col}{row}"
        if sheet == MS.name and ref in FREQUENCIES:
            return abs(got - want) <= TOLERANCE * w0
        if sheet == MS.name and ref == PERIOD:
            return abs(2 * math.pi * (1 / got - 1 / want)) <= TOLERANCE * w0
        if sheet == NUM.name and ref in DRIFTS:
            return abs(got - want) <= TOLERANCE * abs(want)
        scale = numerics_scale(ref, scales) if sheet == NUM.name else scales[col_index(col)]
        return abs(got - want) <= TOLERANCE * scale
    return close
