"""The paper's sheet 2, TimeState: the time-state curve (t, u(t), v(t)) rotated by the paper's
matrices and projected by MMULT (paper section 6, figures 16-19).

What a student reads, cell by cell (addresses from templates/layout.toml):

- F2:F4, the angles θv, θu, θt in degrees;
- H2:J4, L2:N4, P2:R4, the matrices Rv, Ru, Rt exactly as the paper writes them, each entry a
  formula such as ``=COS(RADIANS($F$2))``;
- T2:V4, ``{=MMULT(MMULT(H2:J4,L2:N4),P2:R4)}``: T = Rv × Ru × Rt, filled blue (figure 17);
- F6 and X2:Z4 (beyond the paper), the time-scale factor s and S = diag(s, 1, 1): t runs to
  500·Δt (20 s) while u is a few metres, so t is multiplied by s before the rotation;
- A13:C513, ``{=MMULT(MMULT(MassSpring!B13:D513,X2:Z4),T2:V4)}``: [x' y' z'] = [t u v] × S × T,
  the paper's one Ctrl-Shift-Enter formula with S put in front of T;
- E13:G513, the animated copy: the projection up to the current time while MassSpring's flag is 1,
  #N/A (a gap in the chart) elsewhere, as sheet 1's F13 = IF(AND($F$9=1,B13<=$C$9),C13,NA());
- R6:T11 and V6:X11, the t, u and v axes the chart draws: origin and end of each as (t, u, v)
  points, and their projection by the same formula as the curve.

Every formula carries the value NumPy computes for it. MMULT results are array formulas: the
sheet lists them in ``arrays`` with the value of every cell of the block (XlsxWriter
caches only the top-left one), and workbook.py writes them (see ArrayFormula).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ...core import model
from ...core.address import absolute, block, offset
from ...core.layout import MASS_SPRING as MS
from ...core.layout import SHEETS
from ...core.params import Params
from .. import sliders
from ..charts import nice_bound
from . import Cell, Sheet, col_index
from .mass_spring import MassSpringSheet

L = SHEETS["time_state"]
NAME = L.name
NA = "#N/A"  # the cached value of NA(): charts leave the point out

SCALE_TARGET = 2.5  # automatic s: s·t_end = 2.5·√(u_max·v_max), the state curve's mean size
NICE = (1, 1.2, 1.5, 2, 2.5, 3, 4, 5, 6, 8)


@dataclass(kw_only=True)
class TimeStateSheet(Sheet):
    """Sheet 2 as built: its cells, and what its chart reads (the projection and the axes)."""

    angles: tuple[float, float, float]  # θv, θu, θt in degrees, as the sheet holds them
    scale: float  # the time-scale factor s
    T: np.ndarray  # Rv × Ru × Rt
    S: np.ndarray  # diag(s, 1, 1)
    projection: np.ndarray  # [x' y' z'] at every row
    axis_points: np.ndarray  # the t, u, v axes' ends and their projection
    axis_projection: np.ndarray
    drawn: np.ndarray  # x', y', z' of the finished curve and axes: what the chart's bounds hold
    flag: int
    now: float


@dataclass(frozen=True)
class ArrayFormula:
    """A Ctrl-Shift-Enter formula over a block: its formula text and every cell's cached value.

    ``first`` is the top-left cell ('A13'); the block has ``values.shape`` rows and columns.
    """

    first: str
    formula: str  # '{=MMULT(…)}', braces included, as XlsxWriter's write_array_formula takes it
    values: np.ndarray  # 2-D: the cached value of each cell of the block
    style: str  # a key of styles.STYLES

    @property
    def span(self) -> str:
        return block(self.first, *self.values.shape)


# -- the mathematics, in NumPy, in the order the sheet computes it ---------------------------

def reduce_angle(degrees: float) -> float:
    """The angle within one turn, sign kept: 370 -> 10, -20 -> -20 (exact: math.fmod).

    The sheet stores the reduced angle, so COS and SIN get arguments every program computes
    alike: for COS(RADIANS(1e20)) LibreOffice, Gnumeric and `formulas` give three different
    numbers, and for 1e300 LibreOffice gives #VALUE!.
    """
    return math.fmod(degrees, 360.0)


def radians(degrees: float) -> float:
    """RADIANS(x) = x·π/180."""
    return degrees * math.pi / 180


# The paper's matrices, entry by entry: a function of the angle, or the constant 0 or 1.
PAPER_MATRICES = {
    "Rv": (("cos", "-sin", 0), ("sin", "cos", 0), (0, 0, 1)),
    "Ru": (("cos", 0, "-sin"), (0, 1, 0), ("sin", 0, "cos")),
    "Rt": ((1, 0, 0), (0, "cos", "-sin"), (0, "sin", "cos")),
}
FORMULAS = {"cos": "=COS({a})", "sin": "=SIN({a})", "-sin": "=-SIN({a})"}


def matrix(name: str, degrees: float) -> np.ndarray:
    """Rv, Ru or Rt (`name`) for an angle in degrees, as the paper writes it."""
    a = radians(degrees)
    f = {"cos": math.cos(a), "sin": math.sin(a), "-sin": -math.sin(a)}
    return np.array([[f[e] if isinstance(e, str) else float(e) for e in row]
                     for row in PAPER_MATRICES[name]])


def mmult(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """MMULT: each entry the sum of products in index order, as spreadsheets add them."""
    out = np.zeros((a.shape[0], b.shape[1]))
    for k in range(a.shape[1]):
        out += a[:, k:k + 1] * b[k:k + 1, :]
    return out


def bounds(p: Params) -> tuple[float, float]:
    """u_max and v_max, the energy bounds of |u(t)| and |v(t)| (model.energy_bounds)."""
    u_max, v_max = model.energy_bounds(p.m, p.k, p.u0, p.v0)
    return float(u_max), float(v_max)


def nice(x: float) -> float:
    """The round number nearest x (on a log scale): 1, 1.2, 1.5, 2, 2.5, 3, 4, 5, 6, 8 × 10ⁿ."""
    e = math.floor(math.log10(x))
    candidates = [f * 10.0**n for n in (e - 1, e, e + 1) for f in NICE]
    best = min(candidates, key=lambda c: abs(math.log(c / x)))
    return float(f"{best:.3g}")  # 0.6, not 0.6000000000000001


def time_scale(p: Params, t_end: float) -> float:
    """s: the given factor, or 0 = automatic, s·t_end ≈ 2.5·√(u_max·v_max) made a round number.

    √(u_max·v_max) is the radius of the circle with the area of the ellipse |u| ≤ u_max,
    |v| ≤ v_max that holds the state curve: the time axis is drawn 2.5 times as long as the
    helix is wide, so the turns show apart. (Scaling t by u_max alone makes the helix a stubby
    funnel, since v_max = √(k/m)·u_max is 7 times u_max in figure 2.) 1 when u0 = v0 = 0.
    """
    if p.time_scale > 0:
        return p.time_scale
    size = math.sqrt(math.prod(bounds(p)))
    if size == 0 or t_end == 0:
        return 1.0
    return nice(SCALE_TARGET * size / t_end)


def axis_lengths(p: Params, t_end: float) -> tuple[float, float, float]:
    """How long the drawn t, u and v axes are: the last time, then u_max and v_max with a 10 %
    margin, rounded up to a round number (charts.nice_bound)."""
    u_max, v_max = bounds(p)
    return t_end, nice_bound(1.1 * u_max), nice_bound(1.1 * v_max)


# -- the sheet --------------------------------------------------------------------------------

def build(p: Params, mass_spring: MassSpringSheet, empty: frozenset[str] = frozenset()) -> TimeStateSheet:
    """All cells of TimeState for parameters `p`, given the built MassSpring sheet.

    `empty` names what the exercise leaves for the student: 'rotation' (Rv, Ru, Rt and T) and
    'projection' (the MMULT block of the table). Those cells are written empty, marked to do,
    and what reads them is cached as it computes with them empty (as 0)."""
    unknown = empty - {"rotation", "projection"}
    if unknown:
        raise ValueError(f"TimeState cannot leave {sorted(unknown)} empty")
    sh = Sheet(NAME, mass_spring.texts)
    tab, ms_tab = L.tables["table"], MS.tables["table"]
    assert tab.rows == ms_tab.rows, "layout.toml: TimeState's table must span MassSpring's rows"
    _labels(sh)
    t_end = float(mass_spring.t[-1])  # the finished table's: s is a typed number, not a formula
    angles, s = _inputs(sh, p, t_end)
    T = _matrices(sh, angles, "rotation" in empty)
    S = _scale_matrix(sh, s)
    held = mass_spring.held
    tuv = np.column_stack([held.t, held.u, held.v])
    projection = mmult(mmult(tuv, S), T)
    points, axis_projection = _axes(sh, p, t_end, float(held.t[-1]), S, T)
    rv, ru, rt, tt, ss = (block(L.cells[n]) for n in ("Rv", "Ru", "Rt", "T", "S"))
    source = _source()
    pts = block(L.cells["axis_points"], 6, 3)
    arrays = {
        "rotation": ArrayFormula(L.cells["T"], f"{{=MMULT(MMULT({rv},{ru}),{rt})}}", T, "rotation"),
        "projection": ArrayFormula(tab.cell("x", 0), f"{{=MMULT(MMULT({source},{ss}),{tt})}}",
                                   projection, "projection"),
        # IFERROR: in the exercise T is the student's, and MMULT of an empty T is #VALUE!
        "axes": ArrayFormula(L.cells["axis_projection"], f"{{=IFERROR(MMULT(MMULT({pts},{ss}),{tt}),0)}}",
                             axis_projection, "axes"),
    }
    for name, array in arrays.items():
        if name in empty:
            _todo(sh, array.first, *array.values.shape)
        else:
            sh.arrays.append(array)
    if "projection" in empty:
        projection = np.zeros_like(projection)
    _animated_copy(sh, mass_spring, projection)
    # the chart's bounds from the finished workbook's curve and axes: an exercise's t, u, v, T or
    # projection are empty (0) at first, and its chart must hold the students' curve once filled
    T_done = mmult(mmult(matrix("Rv", angles[0]), matrix("Ru", angles[1])), matrix("Rt", angles[2]))
    done = np.column_stack([mass_spring.t, mass_spring.u, mass_spring.v])
    ends = points.copy()
    ends[1, 0] = t_end
    drawn = np.vstack([mmult(mmult(done, S), T_done), mmult(mmult(ends, S), T_done)])
    return sh.result(TimeStateSheet, angles=tuple(angles), scale=s, T=T, S=S,
                     projection=projection, axis_points=points,
                     axis_projection=axis_projection, flag=mass_spring.flag, now=mass_spring.now,
                     drawn=drawn)


def _todo(sh: Sheet, first: str, rows: int, cols: int) -> None:
    """A block the exercise leaves for the student: empty cells marked to do."""
    for i in range(rows):
        for j in range(cols):
            sh.put(offset(first, i, j), None, style="todo")


def _source() -> str:
    """MassSpring's t, u, v columns, the rows the projection multiplies."""
    ms_tab = MS.tables["table"]
    return f"{MS.name}!{ms_tab.cell('t', 0)}:{ms_tab.cell('v', ms_tab.rows - 1)}"


def _labels(sh: Sheet) -> None:
    """The labels, and the notes that say what the array formulas are over."""
    tab = L.tables["table"]
    sh.put_labels("time_state", L)
    source = _source()
    projection_span = f"{tab.cell('x', 0)}:{tab.cell('z', tab.rows - 1)}"
    for cell, text in sh.texts.notes("time_state", L).items():
        sh.put(cell, text.format(source=source, projection=projection_span), style="text")


def _inputs(sh: Sheet, p: Params, t_end: float) -> tuple[list[float], float]:
    """The angles (reduced to one turn, on scroll bars where a bar can hold them) and the
    time-scale factor: the inputs a student changes. Returns the angles and s as the sheet
    holds them."""
    c = L.cells
    names = ("theta_v", "theta_u", "theta_t")
    typed = {n: reduce_angle(getattr(p, n)) for n in names}
    bars = sliders.put(sh, "time_state", typed)
    angles = [bars[n].value() if n in bars else typed[n] for n in names]
    s = time_scale(p, t_end)
    for name, value in zip(names, angles):
        if name in bars:
            sh.put(c[name], bars[name].formula(), value, "input")
        else:  # no bar can hold it (sliders.put): the typed angle
            sh.put(c[name], value, style="input")
    sh.put(c["scale"], s, style="input")
    return angles, s


def _matrices(sh: Sheet, angles: list[float], empty: bool = False) -> np.ndarray:
    """Rv, Ru, Rt: the paper's entries, cos/sin of RADIANS(angle), 0 and 1 as plain numbers.
    Returns T = Rv × Ru × Rt (with `empty`, the exercise's to-do blocks and T = 0)."""
    if empty:
        for name in ("Rv", "Ru", "Rt"):
            _todo(sh, L.cells[name], 3, 3)
        return np.zeros((3, 3))
    mats = {}
    for name, angle, degrees in zip(("Rv", "Ru", "Rt"), ("theta_v", "theta_u", "theta_t"), angles):
        mats[name] = matrix(name, degrees)
        a = f"RADIANS({L.ref(angle)})"
        for i, row in enumerate(PAPER_MATRICES[name]):
            for j, entry in enumerate(row):
                cell, value = offset(L.cells[name], i, j), float(mats[name][i, j])
                if isinstance(entry, str):
                    sh.put(cell, FORMULAS[entry].format(a=a), value, "derived")
                else:
                    sh.put(cell, value, style="derived")
    return mmult(mmult(mats["Rv"], mats["Ru"]), mats["Rt"])


def _scale_matrix(sh: Sheet, s: float) -> np.ndarray:
    """S = diag(s, 1, 1), its corner the scale cell."""
    S = np.diag([s, 1.0, 1.0])
    for i in range(3):
        for j in range(3):
            cell = offset(L.cells["S"], i, j)
            if i == j == 0:
                sh.put(cell, f"={L.ref('scale')}", s, "derived")
            else:
                sh.put(cell, float(S[i, j]), style="derived")
    return S


def _axes(sh: Sheet, p: Params, t_end: float, held_end: float, S: np.ndarray, T: np.ndarray):
    """The t, u, v axes the chart draws: origin and end of each as (t, u, v) points (the t axis
    runs to MassSpring's last time, `held_end` as its cell holds it). Returns the points and
    their projection."""
    ms_tab = MS.tables["table"]
    lengths = axis_lengths(p, t_end)
    points = np.zeros((6, 3))
    for axis in range(3):
        points[2 * axis + 1, axis] = lengths[axis]
    points[1, 0] = held_end
    last_t = f"{MS.name}!{absolute(ms_tab.cell('t', ms_tab.rows - 1))}"
    for i in range(6):
        for j in range(3):
            cell = offset(L.cells["axis_points"], i, j)
            if i == 1 and j == 0:
                sh.put(cell, f"={last_t}", float(points[i, j]), "derived")
            else:
                sh.put(cell, float(points[i, j]), style="input" if points[i, j] else "derived")
    return points, mmult(mmult(points, S), T)


def _animated_copy(sh: Sheet, mass_spring: MassSpringSheet, projection: np.ndarray) -> None:
    """The projection up to the current time while MassSpring's flag is 1, #N/A elsewhere."""
    tab, ms_tab = L.tables["table"], MS.tables["table"]
    t, flag, now = mass_spring.t, mass_spring.flag, mass_spring.now
    show = t <= now if flag == 1 else np.zeros(tab.rows, dtype=bool)
    t_row = f"{MS.name}!{ms_tab.columns['t']}{{m}}"  # MassSpring!B13, B14, …: its own rows
    cond = f"AND({MS.qualified('flag')}=1,{t_row}<={MS.qualified('time')})"
    cells = sh.cells
    for name, src, k in (("anim_x", "x", 0), ("anim_y", "y", 1), ("anim_z", "z", 2)):
        col = col_index(tab.columns[name])
        text = f"=IF({cond},{tab.columns[src]}{{r}},NA())"
        for i in range(tab.rows):
            r = tab.first_row + i
            value = float(projection[i, k]) if show[i] else NA
            cells.append(Cell(r - 1, col, text.format(r=r, m=ms_tab.first_row + i), value, "table"))
    sh.na_ranges.append(f"{tab.cell('anim_x', 0)}:{tab.cell('anim_z', tab.rows - 1)}")
