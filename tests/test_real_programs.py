"""Every workbook in LibreOffice and Gnumeric, the programs students and teachers use: each
formula recalculated by the program equals the value cached in the file, and the table the exact
motion; no cell holds an error beyond the deliberate #N/A chart gaps; the package is well
formed; it renders."""
from __future__ import annotations

import tomllib
from pathlib import Path

import exact
import numpy as np
import pytest
from cases import CASES
from opc_check import check_package
from spreadsheets import (
    RENDER_DIR,
    CellError,
    count_colour_pixels,
    gnumeric_values,
    is_blank,
    libreoffice_values,
    render_png,
    require_programs,
)
from workbooks import TABLE_ROWS, build, cached, column_scales, formulas_of

from xlbuild.build.charts import BLUE, ORANGE
from xlbuild.build.sheets import col_name
from xlbuild.core.layout import MASS_SPRING as L
from xlbuild.core.layout import SHEETS

REGIME_CASES = ["figure2", "undamped c=0", "critical exact m=1 c=2 k=1", "over c=3*sqrt(mk)",
                "strongly over m=0.1 c=10 k=1", "just over critical"]


def as_cells(rows) -> dict[str, object]:
    """Rows from the harness -> {'C13': value} for the non-empty cells."""
    return {f"{col_name(c)}{r + 1}": v for r, row in enumerate(rows) for c, v in enumerate(row)
            if v is not None}


def _may_be_na(formula: str) -> bool:
    """Only the animation columns, whose formulas end in NA() by design, may show #N/A."""
    return "NA()" in formula


@pytest.fixture(scope="module", params=REGIME_CASES)
def workbook(request, tmp_path_factory):
    require_programs("soffice", "ssconvert")
    path = build(tmp_path_factory.mktemp("real"), **CASES[request.param])
    return request.param, path, cached(path), formulas_of(path)


NUMERICS = SHEETS["numerics"]
METHODS = ("euler", "euler_cromer", "rk4")


def cell_scales(sheet: str, values: dict[str, object]) -> dict[str, float]:
    """Cell -> the scale a program's value is compared on: its column's largest magnitude
    (workbooks.column_scales), but on Numerics (issue 15) the table's columns measured over the
    table's rows only (not the inputs above them), and each method's error column and its
    largest |error| (M5:O5) on the scale of the two u's it is the difference of: the method's
    and MassSpring's exact u. A last-bit difference of the exact u between programs is ~1e-16
    of u, while RK4's error itself can be 1e-10 of u (over- and critically damped), so measured
    on its own scale it would charge the u's rounding to the error. The energy drifts M6:O6 are
    quotients of two energies: relative."""
    columns = column_scales(values)
    out = {ref: columns.get(_column(ref), 0.0) for ref in values}
    if sheet != NUMERICS.name:
        return out
    tab = NUMERICS.tables["table"]
    inside = {ref: v for ref, v in values.items() if tab.first_row <= _row(ref) <= tab.last_row}
    table = column_scales(inside)
    for ref, v in values.items():  # the inputs and the summary: relative
        number = isinstance(v, (int, float)) and not isinstance(v, bool)
        out[ref] = table.get(_column(ref), 0.0) if ref in inside else abs(v) if number else 0.0
    for name in METHODS:
        u = max(table[tab.columns[f"{name}_u"]], table[tab.columns["exact"]])
        for i in range(tab.rows):
            out[tab.cell(f"{name}_error", i)] = u
        out[NUMERICS.cells[f"max_error_{name}"]] = u
    return out


def _column(ref: str) -> str:
    return ref.rstrip("0123456789")


def _row(ref: str) -> int:
    return int(ref[len(_column(ref)):])


def _compare(program_values, stored, formulas, label):
    checked = 0
    for sheet, cells in formulas.items():
        got = as_cells(program_values[sheet])
        want_sheet = stored[sheet]
        scale = cell_scales(sheet, want_sheet)
        for ref, formula in cells.items():
            value, want = got.get(ref), want_sheet.get(ref)
            if isinstance(value, CellError) or isinstance(want, str) and want.startswith("#"):
                assert value == "#N/A" and want == "#N/A" and _may_be_na(formula), (
                    f"{label} {sheet}!{ref} {formula}: program {value!r}, cached {want!r}")
            elif want is None:  # a formula whose text is "" (openpyxl reads it as nothing)
                assert value in (None, ""), f"{label} {sheet}!{ref}: program {value!r}, cached ''"
            elif isinstance(want, str):
                assert value == want, f"{label} {sheet}!{ref}: program {value!r}, cached {want!r}"
            else:
                assert isinstance(value, float), f"{label} {sheet}!{ref}: {value!r}"
                assert abs(value - want) <= 1e-9 * scale[ref], (
                    f"{label} {sheet}!{ref} {formula}: program {value!r}, cached {want!r}")
            checked += 1
    return checked


def _no_error_cells(program_values, formulas, label):
    for sheet, rows in program_values.items():
        for ref, value in as_cells(rows).items():
            if isinstance(value, CellError):
                assert value == "#N/A" and _may_be_na(formulas[sheet].get(ref, "")), (
                    f"{label}: {sheet}!{ref} shows {value}")


RECALCULATED = {"LibreOffice": lambda path: libreoffice_values(path, recalc=True),
                "Gnumeric": lambda path: gnumeric_values(path, recalc=True)}


@pytest.mark.parametrize("program", RECALCULATED)
def test_the_program_recalculates_what_is_cached(workbook, program):
    case, path, stored, formulas = workbook
    values = RECALCULATED[program](path)
    assert _compare(values, stored, formulas, f"{program} {case}") > 4000
    _no_error_cells(values, formulas, f"{program} recalculated {case}")


def test_libreoffice_shows_the_cached_values_without_recalculating(workbook):
    case, path, stored, formulas = workbook
    values = libreoffice_values(path, recalc=False)
    _compare(values, stored, formulas, f"LibreOffice as stored {case}")
    _no_error_cells(values, formulas, f"LibreOffice as stored {case}")


def test_the_table_equals_the_exact_motion_in_libreoffice(workbook):
    """t, u(t), v(t) as LibreOffice recalculates them, within 1e-9 of their scale of n·Δt and of
    the exact solution (tests/support/exact.py, not xlbuild's model)."""
    case, path, _, _ = workbook
    p = CASES[case]
    got = as_cells(libreoffice_values(path, recalc=True)[L.name])
    tab = L.tables["table"]
    t = [i * p["dt"] for i in range(TABLE_ROWS)]
    u, v = exact.motion(p["m"], p["c"], p["k"], p["u0"], p["v0"], t)
    for name, ref in (("t", np.array(t)), ("u", np.array(u)), ("v", np.array(v))):
        lo = np.array([got[tab.cell(name, i)] for i in range(tab.rows)])
        assert np.max(np.abs(lo - ref)) <= 1e-9 * np.max(np.abs(ref)), (case, name)


def test_package_is_well_formed(workbook):
    check_package(workbook[1])


FIGURES = tomllib.loads((Path(__file__).parent / "data" / "figures.toml").read_text())


def test_figure3_digit_for_digit_in_libreoffice_without_recalculation(tmp_path):
    """What a student sees on opening figure 3's workbook: t and u(t) as the paper prints them."""
    f = FIGURES["figure3"]
    got = as_cells(libreoffice_values(build(tmp_path, **f["inputs"]), recalc=False)[L.name])
    tab = L.tables["table"]
    shown = lambda v: f"{v:.2f}"  # noqa: E731  the cells' number format is 0.00
    assert [shown(got[tab.cell("t", i)]) for i in range(6)] == [f"{x:.2f}" for x in f["t"]]
    assert [shown(got[tab.cell("u", i)]) for i in range(6)] == [f"{x:.2f}" for x in f["u"]]
    assert shown(got[L.cells["time"]]) == "20.00"
    assert f"{got[L.cells['omega']]:.2f}" == "5.18" and f"{got[L.cells['alpha']]:.6f}" == "0.105263"


def test_libreoffice_renders_the_default_workbook():
    require_programs("soffice", "pdftoppm")
    out = RENDER_DIR / "default"
    out.mkdir(parents=True, exist_ok=True)
    path = build(out, name="mass_spring.xlsx")
    pages = render_png(path, out)
    assert pages and not is_blank(pages[0])
    # measured at 80 dpi: ~400 blue pixels with the curves drawn, 0 orange while F9 = 0
    assert count_colour_pixels(pages[0], BLUE, tol=60) > 300, "the blue curves are drawn"
    assert count_colour_pixels(pages[0], ORANGE, tol=60) == 0, "no animated trace while F9 = 0"
