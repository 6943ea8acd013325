"""Sheet 3, Numerics (issue 15, item 6): Euler, Euler–Cromer and RK4 as LibreOffice, Gnumeric and
`formulas` compute them, against references written here.

The references share no code with xlbuild: for the linear equation m·u″ + c·u′ + k·u = 0 each
method's step is a fixed 2×2 matrix acting on x = (u, v) (Euler I + hM; Euler–Cromer v first, then
u with the new v; RK4 the Taylor polynomial I + hM + (hM)²/2 + (hM)³/6 + (hM)⁴/24), RK4's stage
accelerations are the rows e₂ᵀ·M·Pᵢ of the stage points Pᵢ·x applied to every row at once, and
each step is kept within ±1E+100 as issue 15 asks (item 5). The exact motion is tests/support/exact.py's
(mpmath, 50 digits).

All workbooks are built once and recalculated in one LibreOffice session and one Gnumeric batch
(tests/support/batch.py); `formulas` recalculates the session's default workbook with each case's inputs.
"""
from __future__ import annotations

import math
import re
import tomllib
import zipfile
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import exact
import numpy as np
import openpyxl
import pytest
from batch import gnumeric_batch, libreoffice_batch
from cases import FIG2, FIG3  # the paper's, tests/data/figures.toml
from recalculated import differences, error_cells
from spreadsheets import cell, require_programs, stored_values
from workbooks import formulas_rows, recalculate

from xlbuild.build.workbook import save
from xlbuild.core.layout import SHEETS
from xlbuild.core.params import Params

MS, N = SHEETS["mass_spring"], SHEETS["numerics"]
TAB = N.tables["table"]
COL = TAB.columns
FIRST, ROWS = TAB.first_row, TAB.rows
METHODS = ("euler", "euler_cromer", "rk4")
STAGES = ("rk4_k1", "rk4_k2", "rk4_k3", "rk4_k4")
TEXTS = tomllib.loads((Path(__file__).resolve().parents[1] / "templates" / "lang" / "en.toml")
                      .read_text(encoding="utf-8"))["numerics"]
UNSTABLE, NOTE = TEXTS["stopped"], TEXTS["unstable"]
CAP = 1e100  # issue 15, item 5: each step kept within ±1E+100 (the sheet's MAX(-1E+100, MIN(…)))
TOLERANCE = 1e-9  # of the scale a value's rounding is measured on (see Reference.scales)
BAR = {"min": 0.0005, "max": 0.5, "scale": 2000}  # templates/controls.toml [numerics.dt], restated

CASES = {
    "figure 2": FIG2,
    "figure 2 dt=0.02": dict(FIG2, dt=0.02),
    "figure 3": FIG3,
    "undamped c=0": dict(FIG2, c=0),
    "over-damped c=107.1": dict(FIG2, c=107.1),  # critical: 2√(mk) = 71.4
    "reaches the cap": dict(m=0.1, c=1, k=100, u0=1.9, v0=1.6, dt=0.2),  # ω₀Δt = 6.3
    "largest ωΔt c=0": dict(m=0.001, c=0, k=100000, u0=-100, v0=1000, dt=1),  # ω₀Δt = 1e4
    "largest ωΔt c=1000": dict(m=0.001, c=1000, k=100000, u0=-100, v0=1000, dt=1),
    "bar's smallest Δt": dict(FIG2, dt=BAR["min"]),
    "bar's largest Δt": dict(FIG2, dt=BAR["max"]),
}
LARGEST = ("largest ωΔt c=0", "largest ωΔt c=1000")
# LibreOffice also moves the Δt bar of figure 2's workbook to its ends (its linked cell R4)
BAR_ENDS = {f"figure 2, Δt bar at {end}": BAR[end] for end in ("min", "max")}
BAR_BUILT = ("bar's smallest Δt", "bar's largest Δt")  # the workbooks built at those Δt
# which cases `formulas` recalculates (~13 s each): the ordinary one, and the largest ω·Δt, whose
# first rows are below the cap and the rest at it (test_sweep.py's formulas cases hold c = 0)
FORMULAS_CASES = ("figure 2", "largest ωΔt c=1000")
NAMES = {"EULER_U": ("euler", "u"), "EULER_CROMER_U": ("euler_cromer", "u"), "RK4_U": ("rk4", "u"),
         "EULER_E": ("euler", "energy"), "EULER_CROMER_E": ("euler_cromer", "energy"),
         "RK4_E": ("rk4", "energy")}
PROBE_COLUMN = "AK"  # =ROWS(name), =INDEX(name,1), =MAX(name), … written into a copy, right of all


# -- the references ------------------------------------------------------------------------------

def system(m, c, k) -> np.ndarray:
    """x′ = M·x for x = (u, v)."""
    return np.array([[0.0, 1.0], [-k / m, -c / m]])


def march(method: str, m, c, k, u0, v0, h, rows=ROWS) -> np.ndarray:
    """(rows, 2): each method's (u, v), row n + 1 the step matrix applied to row n, each new
    value kept within ±CAP."""
    M, eye = system(m, c, k), np.eye(2)
    hM = h * M
    rk4 = eye + hM + hM @ hM / 2 + hM @ hM @ hM / 6 + hM @ hM @ hM @ hM / 24
    out = np.empty((rows, 2))
    x = np.array([u0, v0], dtype=float)
    for n in range(rows):
        out[n] = x
        if method == "euler":
            x = np.clip((eye + hM) @ x, -CAP, CAP)
        elif method == "euler_cromer":  # v by Euler first, then u with the new v
            v = np.clip(hM[1] @ x + x[1], -CAP, CAP)
            x = np.array([np.clip(x[0] + h * v, -CAP, CAP), v])
        else:
            x = np.clip(rk4 @ x, -CAP, CAP)
    return out


def stage_rows(m, c, k, h) -> list[np.ndarray]:
    """RK4's stage accelerations as rows acting on x: kᵢ = e₂ᵀ·M·Pᵢ·x, with the stage points
    P₁ = I, P₂ = I + (h/2)M, P₃ = I + (h/2)M·P₂, P₄ = I + hM·P₃."""
    M, eye = system(m, c, k), np.eye(2)
    points = [eye]
    for f in (h / 2, h / 2, h):
        points.append(eye + f * M @ points[-1])
    return [(M @ P)[1] for P in points]


def envelope(x: np.ndarray) -> np.ndarray:
    return np.maximum.accumulate(x)


class Reference:
    """One case's expected columns, from the inputs the sheet holds: each method's u, v, energy,
    RK4's stages, the exact u; and the scale each column's rounding is measured on."""

    def __init__(self, p: dict, t: list[float]):
        self.p = p
        m, c, k, h = (p[n] for n in ("m", "c", "k", "dt"))
        self.exact = np.array(exact.motion(m, c, k, p["u0"], p["v0"], t)[0])
        self.columns: dict[str, np.ndarray] = {"exact": self.exact}
        self.scales: dict[str, np.ndarray] = {"exact": np.full(ROWS, np.abs(self.exact).max())}
        for name in METHODS:
            x = march(name, m, c, k, p["u0"], p["v0"], h)
            u, v = x[:, 0], x[:, 1]
            energy = 0.5 * m * v * v + 0.5 * k * u * u
            # a value's rounding over the rows scales with the state's size so far (its energy
            # norm), not with the value itself (u passes through 0); energies likewise
            su = envelope(np.sqrt(u * u + (m / k) * v * v))
            sv = envelope(np.sqrt(v * v + (k / m) * u * u))
            self.columns |= {f"{name}_u": u, f"{name}_v": v, f"{name}_energy": energy,
                             f"{name}_error": u - self.exact}
            self.scales |= {f"{name}_u": su, f"{name}_v": sv, f"{name}_energy": envelope(energy),
                            # a difference of two u's: the scale of the u's, not its own
                            f"{name}_error": su + self.scales["exact"]}
            if name == "rk4":
                for stage, row in zip(STAGES, stage_rows(m, c, k, h)):
                    self.columns[stage] = x @ row
                    self.scales[stage] = envelope(np.abs(x) @ np.abs(row))

    def capped(self, name: str) -> bool:
        return bool(np.any(np.abs(self.columns[f"{name}_u"]) >= CAP)
                    or np.any(np.abs(self.columns[f"{name}_v"]) >= CAP))


# -- building, recalculating, reading ------------------------------------------------------------

def column(rows, name: str) -> list:
    """The table's column `name` (the layout's name) as a program shows it, 501 values."""
    return [cell(rows, f"{COL[name]}{FIRST + i}") for i in range(ROWS)]


def numbers(rows, name: str) -> np.ndarray:
    got = column(rows, name)
    bad = [(FIRST + i, g) for i, g in enumerate(got) if not isinstance(g, float)]
    assert not bad, f"{name}: {bad[:3]}"
    return np.array(got)


def inputs_held(rows) -> dict:
    """m, c, k, u₀, v₀, Δt as Numerics holds them (its copies of MassSpring's inputs)."""
    return {n: cell(rows, N.cells[n]) for n in ("m", "c", "k", "u0", "v0", "dt")}


def with_name_probes(src: Path, dst: Path) -> Path:
    """A copy with =ROWS(name), =INDEX(name,1), =INDEX(name,501), =MAX(name), =MIN(name) and
    =SUM(name) per workbook-level name, in row 1.. of PROBE_COLUMN and right of it on Numerics."""
    wb = openpyxl.load_workbook(src)
    ws = wb[N.name]
    first = openpyxl.utils.column_index_from_string(PROBE_COLUMN)
    for r, name in enumerate(NAMES, start=1):
        for j, f in enumerate(("ROWS({})", "INDEX({},1)", f"INDEX({{}},{ROWS})", "MAX({})",
                               "MIN({})", "SUM({})")):
            ws.cell(r, first + j, "=" + f.format(name))
    wb.save(dst)
    return dst


@pytest.fixture(scope="module")
def books(tmp_path_factory):
    """Case -> {"p", "path", "stored", "LibreOffice", "Gnumeric"} (and "probes": LibreOffice's
    values of figure 2's copy with the name probes)."""
    require_programs("soffice", "ssconvert")
    folder = tmp_path_factory.mktemp("numerics")
    paths = {name: save(Params(**p), folder / f"case{i}.xlsx") for i, (name, p) in enumerate(CASES.items())}
    probes = with_name_probes(paths["figure 2"], folder / "probes.xlsx")
    stored = {name: stored_values(path) for name, path in paths.items()}
    fig2 = paths["figure 2"]
    ts = SHEETS["time_state"]
    # TimeState's time-scale factor s (F6) is an input of its own, chosen at build from the
    # table's span (0 = automatic): set as the workbook built at that Δt has it
    entries = [*paths.values(), probes,
               *({"path": fig2, "inputs": {
                   f"{N.name}!R4": dt * BAR["scale"],
                   f"{ts.name}!{ts.cells['scale']}": cell(stored[built][ts.name], ts.cells["scale"])}}
                 for dt, built in zip(BAR_ENDS.values(), BAR_BUILT))]
    with ThreadPoolExecutor(max_workers=1) as pool:  # Gnumeric on one core, soffice on the other
        gnumeric = pool.submit(gnumeric_batch, list(paths.values()), jobs=1)
        lo = libreoffice_batch(entries)
        gn = gnumeric.result()
    out = {name: {"p": CASES[name], "path": path, "stored": stored[name], "LibreOffice": lo[i],
                  "Gnumeric": gn[i]} for i, (name, path) in enumerate(paths.items())}
    out["probes"] = lo[len(paths)]
    for j, (name, dt) in enumerate(BAR_ENDS.items()):
        out[name] = {"p": dict(FIG2, dt=dt), "LibreOffice": lo[len(paths) + 1 + j]}
    return out


@pytest.fixture(scope="module")
def formulas_values(engine, books):
    """Case -> `formulas`' rows per sheet: the default workbook with the case's MassSpring inputs
    (Δt set in J7 itself, whose formula reads the Numerics bar's helper)."""
    out = {}
    for name in FORMULAS_CASES:
        p = CASES[name]
        got = recalculate(engine, {MS.cells[n]: p[n] for n in ("m", "c", "k", "u0", "v0", "dt")})
        out[name] = {sheet: formulas_rows(got[sheet.upper()])
                     for sheet in (MS.name, SHEETS["time_state"].name, N.name)}
    return out


def sheets_of(books, formulas_values, case: str, program: str):
    return formulas_values[case] if program == "formulas" else books[case][program]


def reference(rows, p: dict) -> Reference:
    held = inputs_held(rows)
    for n, value in held.items():
        assert value == pytest.approx(p[n], rel=1e-12, abs=0), (n, value, p[n])
    return Reference(held, [float(x) for x in numbers(rows, "t")])


def check_columns(rows, ref: Reference, label: str) -> None:
    """Every column of the table as `ref` has it: within TOLERANCE of its scale where the
    reference is below the cap, exactly ±1E+100 where the reference reached it."""
    for name, want in ref.columns.items():
        got = numbers(rows, name)
        # the cap is on u and v; energies, errors and stages computed from capped rows exceed it
        at_cap = np.abs(want) >= CAP if name.endswith(("_u", "_v")) else np.zeros(ROWS, bool)
        assert np.array_equal(got[at_cap], want[at_cap]), (label, name, np.nonzero(at_cap)[0][:3])
        diff = np.abs(got - want)[~at_cap] / ref.scales[name][~at_cap]
        assert not diff.size or diff.max() <= TOLERANCE, (
            label, name, f"row {FIRST + np.flatnonzero(~at_cap)[diff.argmax()]}", diff.max())


# -- the columns ----------------------------------------------------------------------------------

COLUMN_CASES = ("figure 2", "figure 3", "undamped c=0", "over-damped c=107.1", "reaches the cap")


def pairs(cases, programs=("LibreOffice", "Gnumeric", "formulas")) -> list:
    """(case, program) for each case and program, `formulas` for FORMULAS_CASES only."""
    return [(c, p) for c in cases for p in programs if p != "formulas" or c in FORMULAS_CASES]


@pytest.mark.parametrize("case,program", pairs(COLUMN_CASES))
def test_each_methods_columns_are_its_step_matrix_row_after_row(books, formulas_values, case, program):
    """u, v, the energy and the error of each method, RK4's k1…k4, and the exact u copied from
    MassSpring, as each program recalculates them, equal the references."""
    rows = sheets_of(books, formulas_values, case, program)[N.name]
    check_columns(rows, reference(rows, CASES[case]), f"{program} {case}")


def test_the_capped_case_has_rows_below_and_at_the_cap(books):
    """The capped case tests both kinds of row: each method's u or v reaches ±1E+100 after some
    rows that are below it."""
    rows = books["reaches the cap"]["LibreOffice"][N.name]
    ref = reference(rows, CASES["reaches the cap"])
    for name in METHODS:
        at = {x: np.abs(ref.columns[f"{name}_{x}"]) >= CAP for x in "uv"}
        first = np.argmax(at["u"] | at["v"])
        assert ref.capped(name) and 5 < first < ROWS // 2, (name, first)
        shown = {x: np.abs(numbers(rows, f"{name}_{x}")[at[x]]) for x in "uv"}
        assert set(np.concatenate(list(shown.values()))) == {CAP}, name
        assert np.all(np.abs(numbers(rows, f"{name}_u")[:first]) < CAP), name


@pytest.mark.parametrize("case,program", pairs(("figure 2", "over-damped c=107.1", "reaches the cap")))
def test_summary_is_the_largest_error_and_the_energy_drift(books, formulas_values, case, program):
    """M5:O5 the largest |error| over the table, M6:O6 the last row's energy over the first's;
    "unstable" for a method that reached the cap; the note in A10 then, empty otherwise."""
    rows = sheets_of(books, formulas_values, case, program)[N.name]
    ref = reference(rows, CASES[case])
    for name in METHODS:
        error, drift = cell(rows, N.cells[f"max_error_{name}"]), cell(rows, N.cells[f"drift_{name}"])
        if ref.capped(name):
            assert (error, drift) == (UNSTABLE, UNSTABLE), (program, case, name, error, drift)
            continue
        e = ref.columns[f"{name}_error"]
        assert abs(error - np.abs(e).max()) <= TOLERANCE * ref.scales[f"{name}_error"][-1], (name, error)
        energy = ref.columns[f"{name}_energy"]
        scale = ref.scales[f"{name}_energy"][-1] / energy[0]
        assert abs(drift - energy[-1] / energy[0]) <= TOLERANCE * scale, (name, drift, energy[-1] / energy[0])
    note = cell(rows, N.cells["unstable"])
    assert note == (NOTE if any(ref.capped(n) for n in METHODS) else None) or \
        (note == "" and not any(ref.capped(n) for n in METHODS)), (program, case, note)


# -- what issue 15 promises --------------------------------------------------------------------

def exact_u(p: dict, t: np.ndarray) -> np.ndarray:
    return np.array(exact.motion(p["m"], p["c"], p["k"], p["u0"], p["v0"], [float(x) for x in t])[0])


def errors(books, case: str, method: str) -> tuple[np.ndarray, np.ndarray]:
    """(t, |u − exact u|) of a method as LibreOffice recalculates it."""
    rows = books[case]["LibreOffice"][N.name]
    t = numbers(rows, "t")
    return t, np.abs(numbers(rows, f"{method}_u") - exact_u(CASES[case], t))


def test_rk4_at_figure_2_is_within_2e_3_and_falls_16_fold_at_half_the_step(books):
    """Issue 15's numbers in LibreOffice's recalculation: within 2e-3 m of the exact u over
    figure 2's table (about 1e-3), and about 16 times less at Δt = 0.02 s at the same times
    (row 13 + n at Δt is row 13 + 2n at Δt/2), over the half-step table's 10 s."""
    t, coarse = errors(books, "figure 2", "rk4")
    t2, fine = errors(books, "figure 2 dt=0.02", "rk4")
    half = ROWS // 2 + 1  # rows 13..263 of the coarse table: t ≤ 10 s
    assert np.allclose(t2[::2], t[:half], rtol=1e-12)
    ratio = coarse[:half].max() / fine[::2].max()
    print(f"\nRK4 at figure 2: max |error| {coarse.max():.3g} m over 20 s at Δt = 0.04; over 10 s "
          f"{coarse[:half].max():.3g} at 0.04, {fine[::2].max():.3g} at 0.02: {ratio:.1f}-fold")
    assert 5e-4 < coarse.max() < 2e-3, coarse.max()
    assert 12 < ratio < 20, ratio


WINDOW = 0.4  # s: the orders are read over t ≤ 0.4 s (10 steps at Δt = 0.04, under half a period),
# where each error is still its truncation error; later Euler's growth (3 % a step at figure 2's
# ω·Δt = 0.28, 1.5 % at Δt/2) multiplies it by a factor that depends on Δt itself


@pytest.mark.parametrize("method,order", [("euler", 1), ("euler_cromer", 1), ("rk4", 4)])
def test_the_observed_order_from_dt_and_half_dt(books, method, order):
    t, coarse = errors(books, "figure 2", method)
    _, fine = errors(books, "figure 2 dt=0.02", method)
    n = int(round(WINDOW / CASES["figure 2"]["dt"])) + 1
    observed = math.log2(coarse[:n].max() / fine[:2 * n - 1:2].max())
    print(f"\nobserved order of {method} at figure 2 (Δt 0.04 → 0.02, t ≤ {WINDOW} s): {observed:.3f}")
    assert abs(observed - order) < 0.2, observed


def test_without_damping_euler_energy_explodes_and_euler_cromer_stays_within_20_percent(books):
    rows = books["undamped c=0"]["LibreOffice"][N.name]
    euler, cromer = numbers(rows, "euler_energy"), numbers(rows, "euler_cromer_energy")
    print(f"\nc = 0: Euler's energy grows {euler[-1] / euler[0]:.3g}-fold over the table; "
          f"Euler–Cromer's stays within {cromer.min() / cromer[0]:.3f}…{cromer.max() / cromer[0]:.3f} "
          "of its start")
    assert euler[-1] / euler[0] > 1e6 and np.all(np.diff(euler) > 0)  # orders of magnitude
    assert np.all(np.abs(cromer / cromer[0] - 1) < 0.2), (cromer.min(), cromer.max())


# -- no error cell, ever ---------------------------------------------------------------------------

@pytest.mark.parametrize("case,program", pairs([*LARGEST, "bar's smallest Δt", "bar's largest Δt"])
                         + [(c, "LibreOffice") for c in BAR_ENDS])
def test_no_error_cell_at_the_largest_omega_dt_and_at_the_bar_ends(books, formulas_values, case, program):
    """At the largest ω·Δt the CLI accepts (m = 0.001, k = 1e5, Δt = 1: ω₀Δt = 1e4) every method
    reaches the cap: no cell anywhere holds an error, every summary cell says "unstable" and A10
    shows the note; likewise at the Δt bar's ends (built, and the bar moved in LibreOffice)."""
    sheets = sheets_of(books, formulas_values, case, program)
    assert set(sheets) >= {MS.name, SHEETS["time_state"].name, N.name}
    bad = error_cells(sheets)
    assert not bad, (program, case, bad[:5])
    rows = sheets[N.name]
    ref = reference(rows, books[case]["p"])
    check_columns(rows, ref, f"{program} {case}")
    summary = [cell(rows, N.cells[f"{what}_{name}"]) for what in ("max_error", "drift") for name in METHODS]
    if case in LARGEST:
        assert all(ref.capped(n) for n in METHODS)
        assert summary == [UNSTABLE] * 6 and cell(rows, N.cells["unstable"]) == NOTE, summary
    else:  # the bar's ends: the smallest Δt is stable for all three, the largest for none
        capped = [ref.capped(n) for n in METHODS]
        assert capped == ([False] * 3 if ref.p["dt"] == BAR["min"] else [True] * 3), capped
        assert [s == UNSTABLE for s in summary] == capped * 2, summary
        assert bool(cell(rows, N.cells["unstable"])) == any(capped)


def test_moving_the_dt_bar_in_libreoffice_sets_every_sheets_dt(books):
    """The bar's helper R4 moved to its ends in figure 2's workbook gives what the workbook built
    at that Δt gives, in every sheet, cell for cell (MassSpring's J7 = Numerics!R4/2000; TimeState's
    own input s set alike)."""
    for moved, built in zip(BAR_ENDS, BAR_BUILT):
        got, want = books[moved]["LibreOffice"], books[built]["LibreOffice"]
        assert cell(got[MS.name], MS.cells["dt"]) == books[moved]["p"]["dt"]
        for sheet in want:
            assert got[sheet] == want[sheet], (moved, sheet)


# -- the names ------------------------------------------------------------------------------------

def test_workbook_level_names_are_the_501_row_columns(books):
    """xl/workbook.xml defines the six names at workbook level (no localSheetId), each a 501-row
    single column of Numerics; that column holds its method's u or energy, as LibreOffice
    recalculates it, and the column's header says which."""
    with zipfile.ZipFile(books["figure 2"]["path"]) as z:
        xml = z.read("xl/workbook.xml").decode()
    defined = dict(re.findall(r'<definedName name="([A-Za-z0-9_.]+)">([^<]*)</definedName>', xml))
    assert set(NAMES) <= set(defined), defined
    rows = books["figure 2"]["LibreOffice"][N.name]
    ref = reference(rows, FIG2)
    for name, (method, what) in NAMES.items():
        m = re.fullmatch(rf"{N.name}!\$([A-Z]+)\$(\d+):\$([A-Z]+)\$(\d+)", defined[name])
        assert m, (name, defined[name])
        col, top, col2, bottom = m.group(1), int(m.group(2)), m.group(3), int(m.group(4))
        assert col == col2 and (top, bottom) == (FIRST, FIRST + ROWS - 1), (name, defined[name])
        got = np.array([cell(rows, f"{col}{FIRST + i}") for i in range(ROWS)])
        key = f"{method}_{what}"
        assert np.all(np.abs(got - ref.columns[key]) <= TOLERANCE * ref.scales[key]), name
        assert cell(rows, f"{col}{TAB.header_row}") == what, (name, col)


def test_a_formula_using_each_name_recalculates_in_libreoffice(books):
    """=ROWS(RK4_E) is 501, =INDEX(RK4_E,1) the first row's energy, =MAX(RK4_E) the largest, …:
    LibreOffice resolves each name in a formula a student writes."""
    rows = books["probes"][N.name]
    ref = reference(rows, FIG2)
    first = openpyxl.utils.column_index_from_string(PROBE_COLUMN) - 1
    for r, (name, (method, what)) in enumerate(NAMES.items()):
        want = ref.columns[f"{method}_{what}"]
        scale = ref.scales[f"{method}_{what}"][-1]
        got = rows[r][first:first + 6]
        assert got[0] == ROWS, (name, got)
        expected = [want[0], want[-1], want.max(), want.min(), want.sum()]
        for g, w, f in zip(got[1:], expected, ("INDEX 1", "INDEX 501", "MAX", "MIN", "SUM")):
            assert isinstance(g, float) and abs(g - w) <= TOLERANCE * scale * (ROWS if f == "SUM" else 1), (
                name, f, g, w)


# -- the cache --------------------------------------------------------------------------------------

def _near(scales: dict[str, np.ndarray], summary_scale: dict[str, float]):
    """The rule for a number of Numerics: within TOLERANCE of its row's scale in the table's
    columns, of the u's for the largest |error| cells, of itself elsewhere."""
    def close(row: int, col: str, have: float, want: float) -> bool:
        if FIRST <= row < FIRST + ROWS and col in scales:
            scale = scales[col][row - FIRST]
        else:
            scale = summary_scale.get(f"{col}{row}", abs(want))
        return abs(have - want) <= TOLERANCE * scale or have == want
    return close


@pytest.mark.parametrize("program", ["LibreOffice", "Gnumeric"])
def test_every_cached_value_of_numerics_is_what_the_programs_compute(books, program):
    """Each cell of Numerics as stored in the file equals the program's: text exactly, numbers
    within TOLERANCE of the scale the reference gives their column (rows of the table), or of
    the u's for the max |error| cells, relative for the rest (inputs, ω₀Δt, Δt/2, drifts)."""
    for case in COLUMN_CASES + LARGEST:
        stored, got = books[case]["stored"][N.name], books[case][program][N.name]
        ref = reference(got, CASES[case])
        scales = {COL[n]: s for n, s in ref.scales.items()}
        summary_scale = {N.cells[f"max_error_{n}"]: ref.scales[f"{n}_error"][-1] for n in METHODS}
        bad = differences(got, stored, _near(scales, summary_scale), program)
        assert not bad, (case, bad[:5])
