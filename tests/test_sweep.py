"""Right in every program for every input the CLI accepts (issue 9).

Every workbook of the sweep (tests/support/sweep_cases.py: seeded random draws over the whole accepted
range, the near-critical band at relative offsets 1e-15 … 1e-3 on both sides, c = 0, the corners
of the CLI's and the scroll bars' ranges, Δt at both ends, and issue 9's reproducers) is
recalculated by LibreOffice (one session, full precision), by Gnumeric (extended precision) and,
for a subset, by `formulas`, and read as stored. In each:

- no cell holds an error but the deliberate #N/A gaps of the animation columns;
- t, u(t), v(t), the energies, ω and α are within 1e-9 of their column's scale of the exact
  solution, tests/support/exact.py (mpmath, 50 digits, shares no code with xlbuild/model.py). ω is
  measured on ω₀ = √(k/m), the scale it ranges over: near critical damping ω = √(4mk − c²)/2m is
  ill-conditioned, one unit of the last place of m·k moves it by ε·4mk/|c² − 4mk|, so no
  double-precision program can do better; the table, which is well-conditioned there, is checked
  at 1e-9 regardless. u and v are compared at the time each program's own t column holds: the t
  column is checked against n·Δt on its own, and a phase error of ω·δt would otherwise charge the
  time column's last-bit rounding to the motion;
- the regime label is the exact one (c² − 4mk's exact sign; critically damped within the band
  |c² − 4mk| ≤ 1e-12·4mk, where double and extended precision disagree on the sign);
- every cell equals the value cached in the file (tests/support/recalculated.py says how near).

The worst errors are written to build/sweep_report.txt (the closing note of issue 9 quotes it).
"""
from __future__ import annotations

import math
import tomllib
from concurrent.futures import ThreadPoolExecutor
from fractions import Fraction
from pathlib import Path

import exact
import pytest
from batch import gnumeric_batch, libreoffice_batch
from recalculated import TOLERANCE, differences_from_cache, error_cells, omega0
from spreadsheets import cell, require_programs, stored_values
from sweep_cases import REPRODUCERS, SWEEP
from workbooks import formulas_rows, recalculate

from xlbuild.build.workbook import save
from xlbuild.core.layout import MASS_SPRING as MS
from xlbuild.core.layout import SHEETS
from xlbuild.core.params import Params

BAND = Fraction("1e-12")  # the sheet's critical band, restated (README: formulas in every regime)
REPORT = Path(__file__).resolve().parents[1] / "build" / "sweep_report.txt"
WARNING = tomllib.loads((Path(__file__).resolve().parents[1] / "templates" / "lang" / "en.toml")
                        .read_text(encoding="utf-8"))["warning"]  # the texts beside Δt
TS, NUM = SHEETS["time_state"], SHEETS["numerics"]
TAB = MS.tables["table"]
# which cases `formulas` recalculates too (~9 s each): the reproducers of the precision and regime
# bugs and the hardest corners (test_formulas_engine.py covers the ordinary regimes)
FORMULAS_CASES = [*list(REPRODUCERS)[:5], "critical-1e-15 m=1000 k=0.001",
                  "critical+1e-15 m=0.001 k=100000", "critical+1e-08 m=1000 k=0.001",
                  "undamped c=0 fastest m=0.001 k=1e5 dt=1", "tiny start u0=1e-200 v0=-1e-200"]


def expected_regime(p: dict) -> str:
    """The label the sheet must show: the exact sign of c² − 4mk, 0 within the band."""
    m, c, k = (Fraction(p[n]) for n in ("m", "c", "k"))
    d, scale = c * c - 4 * m * k, 4 * m * k
    assert abs(abs(d) / scale - BAND) > BAND * Fraction(1, 1000), (
        f"{p}: on the band's edge; the test cannot say which side is right")
    if abs(d) <= BAND * scale:
        return "critically damped"
    return exact.regime(p["m"], p["c"], p["k"])


def column(rows, col: str, first: int, count: int) -> list:
    """`count` values of a column from row `first` (1-based) of a sheet's rows."""
    return [cell(rows, f"{col}{first + i}") for i in range(count)]


class Reference:
    """The exact solution of one case, at the times a program's t column holds."""

    def __init__(self, p: dict):
        self.p = p
        self._cache: dict[tuple, tuple[list, list]] = {}

    def motion(self, t: list[float]) -> tuple[list[float], list[float]]:
        key = tuple(t)
        if key not in self._cache:
            p = self.p
            self._cache[key] = exact.motion(p["m"], p["c"], p["k"], p["u0"], p["v0"], t)
        return self._cache[key]

    def columns(self, t: list[float]) -> dict[str, list[float]]:
        """Column letter -> exact values: t (as n·Δt), u, v and the three energies."""
        p = self.p
        u, v = self.motion(t)
        m, k = Fraction(p["m"]), Fraction(p["k"])
        kin = [float(m * Fraction(x) ** 2 / 2) for x in v]
        pot = [float(k * Fraction(x) ** 2 / 2) for x in u]
        cols = TAB.columns
        return {cols["t"]: [float(i * Fraction(p["dt"])) for i in range(TAB.rows)],
                cols["u"]: u, cols["v"]: v, cols["kinetic"]: kin, cols["potential"]: pot,
                cols["energy"]: [float(Fraction(a) + Fraction(b)) for a, b in zip(kin, pot)]}

    def scalars(self, regime: str) -> dict[str, float]:
        """ω (eq. 8; 0 unless under-damped) and α, exactly."""
        m, c, k = (Fraction(self.p[n]) for n in ("m", "c", "k"))
        w = math.sqrt(float((4 * m * k - c * c) / (4 * m * m))) if regime == "under-damped" else 0.0
        return {MS.cells["omega"]: w, MS.cells["alpha"]: float(c / (2 * m))}


def errors_against_exact(rows, ref: Reference, regime: str) -> dict[str, float]:
    """Column -> the largest |program − exact| over the table, relative to the column's scale."""
    sheet = rows[MS.name]
    t = column(sheet, TAB.columns["t"], TAB.first_row, TAB.rows)
    assert all(isinstance(x, float) for x in t), t[:3]
    out = {}
    for col, want in ref.columns(t).items():
        got = column(sheet, col, TAB.first_row, TAB.rows)
        bad = [g for g in got if not isinstance(g, float)]
        assert not bad, f"column {col}: {bad[:3]}"
        scale = max(abs(x) for x in want)
        diff = max(abs(g - w) for g, w in zip(got, want))
        out[col] = diff / scale if scale else (0.0 if diff == 0 else math.inf)
    for ref_cell, want in ref.scalars(regime).items():
        got = cell(sheet, ref_cell)
        out[ref_cell] = abs(got - want) / (want if ref_cell == MS.cells["alpha"] and want
                                            else omega0(ref.p))
    return out


@pytest.fixture(scope="module")
def sweep(tmp_path_factory):
    """Case -> (params, path, stored values, LibreOffice's values, Gnumeric's values)."""
    require_programs("soffice", "ssconvert")
    folder = tmp_path_factory.mktemp("sweep")
    paths = {name: save(Params(**p), folder / f"case{i:03d}.xlsx")
             for i, (name, p) in enumerate(SWEEP.items())}
    with ThreadPoolExecutor(max_workers=1) as pool:  # Gnumeric on one core, soffice the other
        gnumeric = pool.submit(gnumeric_batch, list(paths.values()), jobs=1)
        lo = libreoffice_batch(list(paths.values()))
        gn = gnumeric.result()
    return {name: (SWEEP[name], path, stored_values(path), lo[i], gn[i])
            for i, (name, path) in enumerate(paths.items())}


PROGRAMS = {"cached": 2, "LibreOffice": 3, "Gnumeric": 4}
_WORST: dict[tuple[str, str], tuple[float, str, str]] = {}


def _record(program: str, case: str, errors: dict[str, float]) -> None:
    """Keep the worst error per program, for the table's columns and for ω, α apart."""
    for part, keys in (("table", [c for c in errors if c.isalpha()]),
                       ("ω, α", [c for c in errors if not c.isalpha()])):
        col = max(keys, key=errors.get)
        if errors[col] > _WORST.get((program, part), (-1.0,))[0]:
            _WORST[program, part] = (errors[col], case, col)
    REPORT.parent.mkdir(exist_ok=True)
    REPORT.write_text(f"sweep of {len(SWEEP)} workbooks ({len(FORMULAS_CASES)} of them through "
                      "formulas); worst error against the exact solution, per program: t, u, v "
                      "and the energies relative to their column's scale, ω relative to ω0, α "
                      "to itself:\n"
                      + "".join(f"  {prog:12} {part:6} {e:.3g} in {c} of {name!r}\n"
                                for (prog, part), (e, name, c) in sorted(_WORST.items())))


def test_the_sweep_covers_the_range():
    """The sweep reaches every regime, both ends of every range, and the band's both sides."""
    regimes = {expected_regime(p) for p in SWEEP.values()}
    assert regimes == {"under-damped", "critically damped", "over-damped"}
    for name, (lo, hi) in {"m": (0.001, 1000), "c": (0, 1000), "k": (0.001, 100000),
                           "u0": (-100, 100), "v0": (-1000, 1000), "dt": (1e-4, 1)}.items():
        values = [p[name] for p in SWEEP.values()]
        assert min(values) == lo and max(values) == hi, name
    offsets = [p["c"] / (2 * math.sqrt(p["m"] * p["k"])) - 1 for n, p in SWEEP.items()
               if n.startswith("critical") and "exact" not in n]
    assert min(offsets) < -5e-4 and max(offsets) > 5e-4 and len(offsets) == 26
    assert len(SWEEP) >= 100 and set(FORMULAS_CASES) <= set(SWEEP)


@pytest.mark.parametrize("program", PROGRAMS)
def test_no_error_cell_anywhere(sweep, program):
    bad = {name: error_cells(entry[PROGRAMS[program]])[:5] for name, entry in sweep.items()}
    bad = {k: v for k, v in bad.items() if v}
    assert not bad, f"{program}: {len(bad)} workbooks with error cells: {bad}"


@pytest.mark.parametrize("program", PROGRAMS)
def test_table_within_1e_9_of_the_exact_solution(sweep, program):
    failures = {}
    for name, entry in sweep.items():
        p = entry[0]
        errors = errors_against_exact(entry[PROGRAMS[program]], Reference(p), expected_regime(p))
        _record(program, name, errors)
        worst = {col: e for col, e in errors.items() if e > TOLERANCE}
        if worst:
            failures[name] = worst
    assert not failures, f"{program}: {failures}"


@pytest.mark.parametrize("program", PROGRAMS)
def test_regime_label_is_the_exact_one(sweep, program):
    got = {name: cell(entry[PROGRAMS[program]][MS.name], MS.cells["regime"])
           for name, entry in sweep.items()}
    wrong = {name: (g, expected_regime(SWEEP[name])) for name, g in got.items()
             if g != expected_regime(SWEEP[name])}
    assert not wrong, f"{program}: {wrong}"


@pytest.mark.parametrize("program", ["LibreOffice", "Gnumeric"])
def test_every_cell_equals_the_cached_value(sweep, program):
    bad = {name: d[:3] for name, entry in sweep.items()
           if (d := differences_from_cache(entry[PROGRAMS[program]], entry[2], entry[0]))}
    assert not bad, f"{program}: {len(bad)} workbooks differ from their cache: {bad}"


@pytest.mark.parametrize("name", list(REPRODUCERS))
def test_issue_9_reproducer(sweep, name):
    """Each reproducer of issue 9, by name: no error cell and within 1e-9 in every program."""
    p, _, *programs = sweep[name]
    for label, rows in zip(PROGRAMS, programs):
        assert not error_cells(rows), (label, error_cells(rows)[:5])
        errors = errors_against_exact(rows, Reference(p), expected_regime(p))
        assert max(errors.values()) <= TOLERANCE, (label, errors)
        assert cell(rows[MS.name], MS.cells["regime"]) == expected_regime(p), label


def test_the_sheet_holds_the_values_typed(sweep):
    """No input is moved onto the scroll bars' grid: each cell holds the typed value, to its
    last bit where the bar's scaling can hit it (else to 12 digits: xlbuild/sliders.py)."""
    for name, (p, _, stored, lo, _) in sweep.items():
        for key in ("m", "c", "k", "u0", "v0", "dt"):
            for label, rows in (("cached", stored), ("LibreOffice", lo)):
                got = cell(rows[MS.name], MS.cells[key])
                assert got == p[key] or abs(got - p[key]) <= 1e-12 * abs(p[key]), (
                    name, label, key, got, p[key])


@pytest.fixture(scope="module")
def formulas_results(engine, sweep):
    """Case -> `formulas`' values for the FORMULAS_CASES, the default workbook recalculated with
    each case's inputs (the formula text is the same; only the inputs differ)."""
    out = {}
    for name in FORMULAS_CASES:
        p = SWEEP[name]
        out[name] = recalculate(engine, {MS.cells[n]: p[n] for n in ("m", "c", "k", "u0", "v0", "dt")})
    return out


def test_formulas_engine_on_the_hardest_cases(sweep, formulas_results):
    failures = {}
    for name, got in formulas_results.items():
        p = SWEEP[name]
        rows = {sheet: formulas_rows(got[sheet.upper()]) for sheet in (MS.name, TS.name, NUM.name)}
        bad = error_cells(rows)
        errors = errors_against_exact(rows, Reference(p), expected_regime(p))
        _record("formulas", name, errors)
        if bad or max(errors.values()) > TOLERANCE:
            failures[name] = (bad[:5], {c: e for c, e in errors.items() if e > TOLERANCE})
        regime = cell(rows[MS.name], MS.cells["regime"])
        if regime != expected_regime(p):
            failures[name] = ("regime", regime)
    assert not failures, failures


def test_the_time_step_warning_follows_the_scroll_bars(tmp_path):
    """The warning beside Δt is live: moving the m, k and c bars in LibreOffice to a motion too
    fast for Δt = 0.04 s, or too slow for the table's 20 s, shows it; back, it goes."""
    from xlbuild.build import sliders

    path = save(Params(), tmp_path / "default.xlsx")
    bars = {s.key: s for s in sliders.plan("mass_spring", dict(vars(Params()), time=TAB.rows - 1))}

    def at(**values):  # the helper positions that put m, k, c at these values
        return {f"{MS.name}!{bars[k].helper}": round(v * bars[k].divisor - bars[k].shift)
                for k, v in values.items()}

    entries = [path, {"path": path, "inputs": at(m=0.1)},  # ω₀ = 50 rad/s: 3 rows a period
               {"path": path, "inputs": at(m=20, k=0.1)},  # period 89 s, table 20 s
               {"path": path, "inputs": at(m=20, k=0.1, c=150)}]  # over-damped, decays slowly
    shown = [cell(rows[MS.name], MS.cells["dt_warning"]) for rows in libreoffice_batch(entries)]
    assert shown[0] in (None, "")
    assert shown[1] == WARNING["coarse"] and shown[2] == WARNING["short"]
    m, c, k = 20, 150, 0.1  # the slower root of mλ² + cλ + k = 0: −0.00067/s, a decay of 1500 s
    lam1 = (-c + math.sqrt(c * c - 4 * m * k)) / (2 * m)
    assert 20 < -1 / lam1 / 4 and shown[3] == WARNING["short"]
