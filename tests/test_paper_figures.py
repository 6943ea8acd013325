"""The numbers printed in the paper's figures 2, 3, 9 and 11 (tests/data/figures.toml), as the
workbook built from the figures' inputs shows them; and the parameter studies of figures 13-15
as their captions give them."""
from __future__ import annotations

import re
import tomllib
from pathlib import Path

import pytest
from workbooks import build, cached, recalculate

from xlbuild.core import model
from xlbuild.core.layout import MASS_SPRING as L
from xlbuild.core.studies import studies

FIGURES = tomllib.loads((Path(__file__).parent / "data" / "figures.toml").read_text())


def shows(value: float, printed: float, digits: int) -> bool:
    """A value matches a printed one when it rounds to it at the printed precision."""
    return round(value, digits) == pytest.approx(printed, abs=10 ** -(digits + 3))


@pytest.mark.parametrize("fig", ["figure2", "figure3"])
def test_omega_and_alpha_cells(tmp_path, fig):
    f = FIGURES[fig]
    values = cached(build(tmp_path, **f["inputs"]))[L.name]
    for name in ("omega", "alpha"):
        spec = f[name]
        assert L.cells[name] == spec["cell"]
        assert shows(values[spec["cell"]], spec["value"], spec["digits"]), (name, values[spec["cell"]])


def test_figure3_table(tmp_path):
    """Figure 3: B13:C18, t and u(t) to two decimals, and t = 20 in C9."""
    f = FIGURES["figure3"]
    values = cached(build(tmp_path, **f["inputs"]))[L.name]
    tab = L.tables["table"]
    assert L.cells["time"] == f["t_end"]["cell"]
    assert shows(values[f["t_end"]["cell"]], f["t_end"]["value"], 2)
    for i, (t, u) in enumerate(zip(f["t"], f["u"])):
        assert shows(values[tab.cell("t", i)], t, f["digits"]), (i, values[tab.cell("t", i)])
        assert shows(values[tab.cell("u", i)], u, f["digits"]), (i, values[tab.cell("u", i)])


GEOMETRY = {"L0": "L0", "S": "S", "N": "N", "u": "u_now", "Ls": "Ls", "Sy": "Sy",
            "theta": "theta", "Sx": "Sx"}


@pytest.mark.parametrize("fig", ["figure9", "figure11"])
def test_spring_geometry_model(fig):
    f = FIGURES[fig]
    s = model.spring(f["u"], f["L0"], f["S"], f["N"])
    for key in ("Ls", "Sy", "theta", "Sx"):
        assert shows(getattr(s, key), f[key], f["digits"]), (key, getattr(s, key))
    if "x" in f:
        assert len(s.x) == len(f["x"]) == f["N"] + 5
        for j, (x, y) in enumerate(zip(f["x"], f["y"])):
            assert shows(s.x[j], x, f["digits"]) and shows(s.y[j], y, f["digits"]), j


@pytest.mark.parametrize("fig", ["figure9", "figure11"])
def test_spring_geometry_sheet(engine, fig):
    """The sheet's own formulas K13:L21 and M13:O37, recalculated with u forced to the figure's."""
    f = FIGURES[fig]
    got = recalculate(engine, {L.cells["u_now"]: f["u"]})[L.name.upper()]
    assert L.cells["L0"] == "L13" and L.cells["u_now"] == "L21"
    for key, name in GEOMETRY.items():
        cell = L.cells[name]
        value = got[cell] if cell in got else cached(engine[0])[L.name][cell]
        assert shows(float(value), f[key], f["digits"]), (key, cell, value)
    if "x" in f:
        vert = L.tables["vertices"]
        for j, (x, y) in enumerate(zip(f["x"], f["y"])):
            gx = got.get(vert.cell("x", j), 0.0)
            assert shows(float(gx), x, f["digits"]), (j, gx)
            assert shows(float(got[vert.cell("y", j)]), y, f["digits"]), j


# Section 5's captions (../shared/paper/mass-spring-spreadsheet-paper.txt), restated: "Figure 13 –
# Influence of k: (a) k=8 (b) k=37.", "Figure 14 – Influence of c: (a) c=0.3 (b) c=0.",
# "Figure 15: Influence of u0 and v0: (a) u0 > 0 and v0 = 0 (b) u0 < 0 and v0 > 0."
# panel -> (the inputs its caption names, whether a study's values are the caption's)
CAPTIONS = {
    "13a": ({"k"}, lambda p: p["k"] == 8),
    "13b": ({"k"}, lambda p: p["k"] == 37),
    "14a": ({"c"}, lambda p: p["c"] == 0.3),
    "14b": ({"c"}, lambda p: p["c"] == 0),
    "15a": ({"u0", "v0"}, lambda p: p["u0"] > 0 and p["v0"] == 0),
    "15b": ({"u0", "v0"}, lambda p: p["u0"] < 0 and p["v0"] > 0),
}


def test_the_parameter_studies_are_the_papers():
    """templates/studies.toml, which the example, the docs' pictures and the tests read: one
    study per panel of figures 13-15, each figure 2's inputs with only what its caption names
    changed, to the caption's values; and one over-damped study (c² > 4mk: section 2's "for high
    values of c there is no oscillation") of figure 2's m, k, u0 and v0."""
    fig2 = {n: v for n, v in FIGURES["figure2"]["inputs"].items() if n != "dt"}
    got = studies()
    panels = {re.fullmatch(r"figure(\d\d[ab])_.+", n).group(1): p for n, p in got.items()
              if n.startswith("figure")}
    assert set(panels) == set(CAPTIONS)
    for panel, (named, holds) in CAPTIONS.items():
        p = panels[panel]
        assert set(p) == set(fig2), (panel, p)
        changed = {n for n in fig2 if p[n] != fig2[n]}
        assert changed and changed <= named and holds(p), (panel, p)
    (over,) = [p for n, p in got.items() if not n.startswith("figure")]
    assert {n: v for n, v in over.items() if n != "c"} == {n: v for n, v in fig2.items() if n != "c"}
    assert over["c"] ** 2 > 4 * over["m"] * over["k"]
