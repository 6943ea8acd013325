"""Sheet 3's pictures (issue 15): u(t) of the three methods over the exact curve, and their
energies on a logarithmic axis wide enough for Euler's growth, read from the package."""
from __future__ import annotations

import re
import xml.etree.ElementTree as ET
import zipfile

import pytest
from cases import FIG2
from charts_xml import NS, charts
from workbooks import build, cached

from xlbuild.core.layout import MASS_SPRING as MS
from xlbuild.core.layout import SHEETS

L = SHEETS["numerics"]
TAB, MS_TAB = L.tables["table"], MS.tables["table"]
U_TITLE = "u(t): three methods over the exact solution"
E_TITLE = "Energy ½mv² + ½ku² (log scale)"
METHODS = ("euler", "euler_cromer", "rk4")


def col(name: str, sheet=L, tab=TAB) -> str:
    return f"'{sheet.name}'!{tab.span(name)}"


def log_axes(path) -> dict[str, list[float | None]]:
    """Chart title -> the logBase of each value axis (None: linear)."""
    out = {}
    with zipfile.ZipFile(path) as z:
        for n in z.namelist():
            if re.fullmatch(r"xl/charts/chart\d+\.xml", n):
                root = ET.fromstring(z.read(n))
                heading = root.find("c:chart/c:title", NS)
                title = "".join(t.text or "" for t in heading.iter(f"{{{NS['a']}}}t"))
                bases = []
                for ax in root.iter(f"{{{NS['c']}}}valAx"):
                    base = ax.find("c:scaling/c:logBase", NS)
                    bases.append(None if base is None else float(base.get("val")))
                out[title] = bases
    return out


@pytest.fixture(scope="module")
def default(tmp_path_factory):
    path = build(tmp_path_factory.mktemp("numerics_charts"))
    return path, charts(path), cached(path)


def test_the_charts_draw_the_exact_curve_and_each_method(default):
    _, ch, _ = default
    u = [(s["x"], s["y"], s["name"]) for s in ch[U_TITLE]["series"]]
    assert u == [(col("t"), col("exact"), "exact")] + [
        (col("t"), col(f"{m}_u"), name) for m, name in zip(METHODS, ("Euler", "Euler–Cromer", "RK4"))]
    e = [(s["x"], s["y"]) for s in ch[E_TITLE]["series"]]
    assert e == [(col("t", MS, MS_TAB), col("energy", MS, MS_TAB))] + [
        (col("t"), col(f"{m}_energy")) for m in METHODS]
    assert all(s["count"] == TAB.rows for s in ch[U_TITLE]["series"] + ch[E_TITLE]["series"])


def test_series_caches_equal_the_cells(default):
    """A previewer draws the cached points: they are the cells' own cached values."""
    _, ch, values = default
    for title in (U_TITLE, E_TITLE):
        for s in ch[title]["series"]:
            for ref, cache in ((s["x"], s["x_cache"]), (s["y"], s["y_cache"])):
                sheet, span = ref.split("!")
                c, r0 = span.split(":")[0].rstrip("0123456789"), TAB.first_row
                cells = [values[sheet.strip("'")].get(f"{c}{r0 + i}") for i in range(TAB.rows)]
                assert [cache.get(i) for i in range(TAB.rows)] == pytest.approx(cells, rel=1e-15), ref


def test_u_axis_is_sheet_1s_and_the_energy_axis_holds_eulers_growth(default):
    path, ch, values = default
    assert ch[U_TITLE]["axes"][1] == ch["Time–displacement"]["axes"][1]  # the same fixed u axis
    assert log_axes(path)[E_TITLE] == [None, 10.0] and log_axes(path)[U_TITLE] == [None, None]
    lo, hi = ch[E_TITLE]["axes"][1]["min"], ch[E_TITLE]["axes"][1]["max"]
    energies = [values[L.name][TAB.cell(f"{m}_energy", i)] for m in METHODS for i in range(TAB.rows)]
    exact = [values[MS.name][MS_TAB.cell("energy", i)] for i in range(TAB.rows)]
    # Euler's energy grows 5e12-fold at figure 2 (1 + (ω·Δt)² − 2α·Δt per step): all inside
    assert max(energies) > 1e12 * exact[0] and lo <= min(energies + exact) and max(energies) <= hi
    assert hi <= 100 * max(energies)  # no empty decades above


def test_a_method_at_the_cap_leaves_the_energy_plot_the_exact_curve_stays(tmp_path):
    """At ω₀·Δt = 6.3 every method reaches the ±1E+100 cap (energies ~1E+203): the axis keeps
    the exact energy's decades readable instead of spanning 200 of them."""
    path = build(tmp_path, **dict(FIG2, m=0.1, c=1, k=100, dt=0.2))
    ch, values = charts(path), cached(path)
    lo, hi = ch[E_TITLE]["axes"][1]["min"], ch[E_TITLE]["axes"][1]["max"]
    exact = [values[MS.name][MS_TAB.cell("energy", i)] for i in range(TAB.rows)]
    assert lo <= exact[0] <= hi and hi <= 1e21 * max(exact) and hi / lo <= 1e31
    assert max(values[L.name][TAB.cell("euler_energy", i)] for i in range(TAB.rows)) > hi
