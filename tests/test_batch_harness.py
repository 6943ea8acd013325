"""The batch readers (tests/support/batch.py, uno_batch.py) and the exact oscillator
(tests/support/exact.py) work, and each check here could fail: tiny XlsxWriter workbooks with
wrong cached values (999 for =A1*2), error cells next to text that looks like an error, inputs
set on a loaded file; the exact solution against an ODE integrator, its own residual and a
differently written closed form.
"""
from __future__ import annotations

import math
import random
from pathlib import Path

import exact
import mpmath
import numpy as np
import pytest
import xlsxwriter
from batch import LAST_BATCH, LoadFailure, gnumeric_batch, libreoffice_batch
from scipy.integrate import solve_ivp
from spreadsheets import CellError, SpreadsheetProgramError, cell

ODD_SHEET = "Ü's (3)"  # quoting in the error-code formulas
N_SMALL = 20

# What the programs compute at the edges of double range, as run here (LibreOffice 7.4.7,
# Gnumeric 1.12.55).  Gnumeric computes in long double: 1E-200^2 is 1E-400, not 0 or an error,
# COSH(800) is 1.4E+347 (read as inf: past double range), EXP(-800)*COSH(800) is 0.5.
# LibreOffice flags a power whose result underflows below the normal range (even to a
# subnormal) as #NUM!, but a product that underflows is 0 or subnormal; it refuses a subnormal
# number written in a formula (Err:502) yet keeps one computed.
EDGES = [  # formula, LibreOffice, Gnumeric
    ("=1E-200^2", CellError("#NUM!"), 0.0),
    ("=1E-200*1E-200", 0.0, 0.0),
    ("=1E-155^2", CellError("#NUM!"), 1e-310),
    ("=1E-300/1E20", 1e-320, 1e-320),
    ("=1E-320*1", CellError("Err:502"), 1e-320),
    ("=EXP(-800)", 0.0, 0.0),
    ("=EXP(-745)", 5e-324, 5e-324),
    ("=COSH(800)", CellError("#NUM!"), math.inf),
    ("=EXP(-800)*COSH(800)", CellError("#NUM!"), 0.5),
    ("=SINH(1E-10)/1E-10-1", 0.0, 0.0),
    ("=SIN(1E10)", float(mpmath.sin(1e10)), float(mpmath.sin(1e10))),
    ("=0^0", 1.0, CellError("#NUM!")),
]


def errors_book(path: Path) -> Path:
    """Stale cached values, full-precision results, errors, and text that reads like an error."""
    wb = xlsxwriter.Workbook(path)
    ws = wb.add_worksheet("Sheet1")
    ws.write("A1", 21)
    ws.write_formula("B1", "=A1*2", None, 999)  # stale on purpose: the truth is 42
    ws.write_formula("C1", "=1/3", wb.add_format({"num_format": "0.00"}), 0)
    ws.write_formula("D1", "=2^0.5", None, 0)
    for col, f in enumerate(["=1/0", "=SQRT(-1)", "=NA()", "=1E-200^2", "=FOO()", '=""']):
        ws.write_formula(1, col, f, None, 0)
    ws.write_string("A3", "#N/A")  # a text, not an error
    ws.write_string("B3", "#DIV/0!")
    ws.write_number("D3", 7)  # C3 stays empty
    odd = wb.add_worksheet(ODD_SHEET)
    for r in range(600):  # a column of errors, as a chart's gaps are made
        odd.write_formula(r, 1, f"=IF(A{r + 1}>0,A{r + 1},NA())", None, 0)
    odd.write_number("A7", 3)
    odd.write_formula("C1", "=1/0", None, 0)
    wb.close()
    return path


def inputs_book(path: Path, a1: float = 21) -> Path:
    """A1 = a1, B1 = A1*2 (cached 999), C1 = B1 + 0.1."""
    wb = xlsxwriter.Workbook(path)
    ws = wb.add_worksheet("Sheet1")
    ws.write("A1", a1)
    ws.write_formula("B1", "=A1*2", None, 999)
    ws.write_formula("C1", "=B1+0.1", None, 999)
    wb.close()
    return path


def edges_book(path: Path) -> Path:
    wb = xlsxwriter.Workbook(path)
    ws = wb.add_worksheet("Edges")
    for r, (formula, _, _) in enumerate(EDGES):
        ws.write_formula(r, 0, formula, None, 0)
    wb.close()
    return path


@pytest.fixture(scope="module")
def books(tmp_path_factory) -> dict:
    d = tmp_path_factory.mktemp("batch")
    junk = d / "junk.xlsx"
    junk.write_bytes(random.Random(3).randbytes(5000))
    return {"errors": errors_book(d / "errors.xlsx"), "inputs": inputs_book(d / "inputs.xlsx"),
            "edges": edges_book(d / "edges.xlsx"), "junk": junk,
            "small": [inputs_book(d / f"small{i}.xlsx", a1=i) for i in range(N_SMALL)]}


@pytest.fixture(scope="module")
def lo(books) -> dict:
    """One LibreOffice session for everything: results by name, and the session's figures."""
    entries = {"errors": books["errors"], "edges": books["edges"],
               "plain": books["inputs"],
               "five": {"path": books["inputs"], "inputs": {"Sheet1!A1": 5}},
               "seven": {"path": books["inputs"], "inputs": {"'Sheet1'!A1": 7.0}},
               "after": books["inputs"],  # the file again without inputs: 21 again
               "exact": {"path": books["inputs"], "inputs": {"Sheet1!A1": 0.1 + 0.2}},
               "junk": books["junk"],
               **{f"small{i}": p for i, p in enumerate(books["small"])}}
    results = libreoffice_batch(list(entries.values()), strict=False)
    figures = dict(zip(entries, LAST_BATCH["entries"]))
    print(f"LibreOffice batch: {len(entries)} entries in {LAST_BATCH['total_s']} s "
          f"(start {LAST_BATCH['start_s']} s)")
    return {"values": dict(zip(entries, results)), "figures": figures, "batch": dict(LAST_BATCH)}


@pytest.fixture(scope="module")
def gnumeric(books) -> dict:
    names = ["errors", "edges", "junk", "inputs"]
    return dict(zip(names, gnumeric_batch([books[n] for n in names], jobs=2, strict=False)))


# -- LibreOffice -----------------------------------------------------------------------------

def test_stale_cached_values_are_recalculated(lo):
    assert cell(lo["values"]["errors"]["Sheet1"], "B1") == 42
    assert cell(lo["values"]["plain"]["Sheet1"], "C1") == 42.1


def test_numbers_come_back_at_full_precision(lo):
    """The CSV path (spreadsheets.libreoffice_values) gives 0.333333333333333, 15 digits."""
    sheet = lo["values"]["errors"]["Sheet1"]
    assert cell(sheet, "C1") == 1 / 3  # formatted "0.00" in the file
    assert cell(sheet, "D1") == math.sqrt(2)
    # an input is set exactly, not through 16-digit text as XlsxWriter writes numbers
    assert cell(lo["values"]["exact"]["Sheet1"], "B1") == (0.1 + 0.2) * 2 == 0.6000000000000001


def test_errors_are_errors_with_excels_names(lo):
    sheet = lo["values"]["errors"]["Sheet1"]
    got = [cell(sheet, ref) for ref in ("A2", "B2", "C2", "D2", "E2")]
    assert got == ["#DIV/0!", "Err:502", "#N/A", "#NUM!", "#NAME?"]
    assert all(type(v) is CellError for v in got)  # SQRT(-1) is LibreOffice's own Err:502
    assert cell(sheet, "F2") == "" and type(cell(sheet, "F2")) is str  # ="" is a text
    assert [cell(sheet, r) for r in ("A3", "B3")] == ["#N/A", "#DIV/0!"]
    assert type(cell(sheet, "A3")) is str and type(cell(sheet, "B3")) is str
    assert cell(sheet, "C3") is None and cell(sheet, "D3") == 7


def test_many_error_cells_on_an_oddly_named_sheet(lo):
    odd = lo["values"]["errors"][ODD_SHEET]
    assert list(lo["values"]["errors"]) == ["Sheet1", ODD_SHEET]  # no scratch sheet left
    assert len(odd) == 600 and len(odd[0]) == 3
    assert [r[1] for r in odd] == [3.0 if r == 6 else CellError("#N/A") for r in range(600)]
    assert all(type(r[1]) is CellError for r in odd if r[1] != 3.0)
    assert cell(odd, "C1") == "#DIV/0!" and [r[2] for r in odd[1:]] == [None] * 599


def test_inputs_override_cells_before_recalculating(lo):
    values = lo["values"]
    assert [cell(values[n]["Sheet1"], "B1") for n in ("plain", "five", "seven", "after")] == \
        [42, 10, 14, 42]  # "after": the inputs of the entries before were put back
    assert cell(values["five"]["Sheet1"], "A1") == 5
    assert cell(values["seven"]["Sheet1"], "C1") == 14.1


def test_many_files_share_one_soffice(lo):
    figures = [lo["figures"][f"small{i}"] for i in range(N_SMALL)]
    pids = {tuple(f["soffice_pids"]) for f in lo["figures"].values() if "soffice_pids" in f}
    (only,) = pids  # the same processes for every file
    assert only
    for i in range(N_SMALL):
        assert cell(lo["values"][f"small{i}"]["Sheet1"], "B1") == 2 * i
    seconds = sum(f["seconds"] for f in figures)
    print(f"{N_SMALL} small files: {seconds:.2f} s in LibreOffice, "
          f"{seconds / N_SMALL * 1000:.0f} ms each")
    assert seconds < 30


def test_an_unloadable_file_is_reported_and_the_others_go_on(lo, books):
    values = lo["values"]
    assert isinstance(values["junk"], LoadFailure) and "junk.xlsx" in values["junk"]
    assert cell(values["small0"]["Sheet1"], "A1") == 0  # the entry after it
    with pytest.raises(SpreadsheetProgramError, match=r"1 of 2 files did not load:\n.*junk"):
        libreoffice_batch([books["inputs"], books["junk"]])


def test_a_bad_input_reference_fails_the_call(books):
    with pytest.raises(SpreadsheetProgramError, match="Nope"):
        libreoffice_batch([{"path": books["inputs"], "inputs": {"Nope!A1": 1}}])


def test_missing_file_is_refused_before_starting(tmp_path):
    with pytest.raises(FileNotFoundError):
        libreoffice_batch([tmp_path / "absent.xlsx"])


# -- Gnumeric --------------------------------------------------------------------------------

def test_gnumeric_batch_recalculates_and_reads_errors(gnumeric):
    sheet = gnumeric["errors"]["Sheet1"]
    assert cell(sheet, "B1") == 42 and cell(gnumeric["inputs"]["Sheet1"], "C1") == 42.1
    assert cell(sheet, "C1") == 1 / 3 and cell(sheet, "D1") == math.sqrt(2)
    got = [cell(sheet, ref) for ref in ("A2", "B2", "C2", "D2", "E2")]
    assert got == ["#DIV/0!", "#NUM!", "#N/A", 0.0, "#NAME?"]  # 1E-200^2 is 1E-400: no error
    assert [type(v) for v in got] == [CellError, CellError, CellError, float, CellError]
    assert type(cell(sheet, "A3")) is str and cell(sheet, "A3") == "#N/A"
    odd = gnumeric["errors"][ODD_SHEET]
    assert [r[1] for r in odd] == [3.0 if r == 6 else CellError("#N/A") for r in range(600)]


def test_gnumeric_batch_reports_an_unloadable_file(gnumeric, books):
    assert isinstance(gnumeric["junk"], LoadFailure) and "ssconvert failed" in gnumeric["junk"]
    with pytest.raises(SpreadsheetProgramError, match="1 of 1 files did not load"):
        gnumeric_batch([books["junk"]])


# -- the edges of double range, as the programs compute them ---------------------------------

@pytest.mark.parametrize("row", range(len(EDGES)), ids=[e[0] for e in EDGES])
def test_what_the_programs_make_of_double_range_edges(row, lo, gnumeric):
    formula, want_lo, want_gnumeric = EDGES[row]
    got_lo = lo["values"]["edges"]["Edges"][row][0]
    got_gnumeric = gnumeric["edges"]["Edges"][row][0]
    assert (type(got_lo), got_lo) == (type(want_lo), want_lo), formula
    assert (type(got_gnumeric), got_gnumeric) == (type(want_gnumeric), want_gnumeric), formula


# -- the exact oscillator --------------------------------------------------------------------

REGIMES = {  # m, c, k, u0, v0, the regime, a time span covering a few periods or decay times
    "under-damped": (5.1, 2.3, 250.0, 1.9, 1.6, 10.0),
    "critically damped": (1.0, 2.0, 1.0, 1.9, 1.6, 20.0),
    "over-damped": (0.1, 10.0, 1.0, 1.9, 1.6, 10.0),
}


@pytest.mark.parametrize("name", REGIMES)
def test_exact_motion_matches_an_ode_integrator(name):
    m, c, k, u0, v0, span = REGIMES[name]
    assert exact.regime(m, c, k) == name
    times = np.linspace(0, span, 41)
    sol = solve_ivp(lambda t, y: [y[1], -(c * y[1] + k * y[0]) / m], (0, span), [u0, v0],
                    method="DOP853", t_eval=times, rtol=1e-12, atol=1e-15)
    u, v = exact.motion(m, c, k, u0, v0, list(times))
    scale_u, scale_v = np.abs(sol.y[0]).max(), np.abs(sol.y[1]).max()
    assert np.abs(np.array(u) - sol.y[0]).max() < 1e-9 * scale_u
    assert np.abs(np.array(v) - sol.y[1]).max() < 1e-9 * scale_v


@pytest.mark.parametrize("name", REGIMES)
def test_exact_motion_solves_the_equation_and_starts_right(name):
    m, c, k, u0, v0, span = REGIMES[name]
    assert exact.motion(m, c, k, u0, v0, [0.0]) == ([u0], [v0])
    mpmath.mp.dps = 40
    try:
        def u(t):  # at the raised precision mpmath.diff works at
            return exact.motion_mp(m, c, k, u0, v0, [t], dps=mpmath.mp.dps + 10)[0][0]

        for t in (0.0, 0.37, span / 3, span):  # over-damped: both forms of the solution
            t = mpmath.mpf(t)
            u1, u2 = mpmath.diff(u, t, 1), mpmath.diff(u, t, 2)
            residual = exact.exact(m) * u2 + exact.exact(c) * u1 + exact.exact(k) * u(t)
            assert abs(residual) < mpmath.mpf("1e-30") * k * abs(u0)
            v = exact.motion_mp(m, c, k, u0, v0, [t], dps=90)[1][0]
            assert abs(v - u1) < mpmath.mpf("1e-30") * (abs(v0) + abs(u1))
    finally:
        mpmath.mp.dps = 15


def _roots_form(m, c, k, u0, v0, t, dps):
    """u(t) = A e^(r1 t) + B e^(r2 t), the textbook form, at high precision (complex roots
    for under-damping); it cancels near critical damping, so it needs many digits."""
    with mpmath.workdps(dps):
        m, c, k, u0, v0, t = (mpmath.mpf(exact.exact(x).numerator) / exact.exact(x).denominator
                              for x in (m, c, k, u0, v0, t))
        disc = mpmath.sqrt(mpmath.mpc(c * c - 4 * m * k))
        r1, r2 = (-c + disc) / (2 * m), (-c - disc) / (2 * m)
        a = (v0 - r2 * u0) / (r1 - r2)
        return mpmath.re(a * mpmath.exp(r1 * t) + (u0 - a) * mpmath.exp(r2 * t))


@pytest.mark.parametrize("m,k", [(5.1, 250.0), (1.0, 1.0), (0.1, 1000.0)])
@pytest.mark.parametrize("factor", [1 - 1e-15, 1 + 1e-15, 1 - 1e-9, 1 + 1e-9])
def test_thirty_digits_near_critical_damping(m, k, factor):
    c = 2 * math.sqrt(m * k) * factor
    assert exact.regime(m, c, k) == ("over-damped" if factor > 1 else "under-damped")
    times = [0.25, 1.0, 7.5]
    got = exact.motion_mp(m, c, k, 1.9, 1.6, times, dps=50)[0]
    for t, u in zip(times, got):
        want = _roots_form(m, c, k, 1.9, 1.6, t, dps=200)  # ~30 digits lost to cancellation
        assert abs(u - want) <= mpmath.mpf("1e-30") * abs(want), (t, u, want)


@pytest.mark.parametrize("name", REGIMES)
def test_thirty_digits_at_any_precision(name):
    """dps=50 agrees with dps=120 to 30 digits, also late in the over-damped decay."""
    m, c, k, u0, v0, span = REGIMES[name]
    times = [0.1, span, 5 * span]
    low, high = exact.motion_mp(m, c, k, u0, v0, times, 50), exact.motion_mp(m, c, k, u0, v0,
                                                                             times, 120)
    for a, b in zip(low[0] + low[1], high[0] + high[1]):
        assert abs(a - b) <= mpmath.mpf("1e-30") * abs(b)


def test_continuous_across_critical_damping():
    times = [0.0, 0.5, 1.0, 3.0, 10.0, 30.0]
    u, v = exact.motion(1.0, 2.0, 1.0, 1.9, 1.6, times)
    scale = max(map(abs, u + v))
    for c in (2 * (1 - 1e-14), 2 * (1 + 1e-14)):
        un, vn = exact.motion(1.0, c, 1.0, 1.9, 1.6, times)
        assert max(abs(a - b) for a, b in zip(u + v, un + vn)) < 1e-12 * scale
        assert un != u  # not simply the critical formula


def test_regime_uses_the_exact_sign():
    assert exact.regime(1, 2, 1) == exact.regime(0.1, 0.2, 0.1) == "critically damped"
    assert exact.regime("0.1", "0.2", "0.1") == "critically damped"
    assert exact.regime(5.1, 2.3, 250) == "under-damped"
    # c = 2·sqrt(m·k) in floats: the float formula says 0, the exact values say otherwise
    m, k = 7.661368727868479, 255.81395671368227
    c = 2 * math.sqrt(m * k)
    assert c * c - 4 * m * k == 0.0
    with mpmath.workdps(100):
        sign = mpmath.sign(mpmath.mpf(c) ** 2 - 4 * mpmath.mpf(m) * mpmath.mpf(k))
    assert sign != 0
    assert exact.regime(m, c, k) == ("over-damped" if sign > 0 else "under-damped")
