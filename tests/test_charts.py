"""Sheet 1's pictures (paper figures 4, 6, 12; energy beyond the paper), read from the package."""
from __future__ import annotations

import math

import numpy as np
import pytest
from cases import CASES, FIG2
from charts_xml import charts
from workbooks import TABLE, TABLE_ROWS, build, cached

from xlbuild.cli import main
from xlbuild.core import model
from xlbuild.core.layout import MASS_SPRING as L

SHEET = f"'{L.name}'!"
VERTICES = L.tables["vertices"]
TITLES = {"Time–displacement", "State curve (u, v)", "Spring", "Energy"}


@pytest.fixture(scope="module")
def default(tmp_path_factory):
    path = build(tmp_path_factory.mktemp("charts"))
    return path, charts(path), cached(path)[L.name]


def test_each_chart_has_the_papers_series(default):
    _, ch, _ = default
    assert TITLES <= set(ch)
    series = lambda title: [(s["x"], s["y"]) for s in ch[title]["series"]]  # noqa: E731
    col = lambda name: SHEET + TABLE.span(name)  # noqa: E731  e.g. 'MassSpring'!B13:B513
    assert series("Time–displacement") == [(col("t"), col("u")), (col("t"), col("anim_u"))]
    assert series("State curve (u, v)") == [(col("u"), col("v")),
                                            (col("anim_state_u"), col("anim_state_v"))]
    assert series("Spring") == [(SHEET + VERTICES.span("x"), SHEET + VERTICES.span("y")),
                                (SHEET + VERTICES.cell("x", 0), SHEET + VERTICES.cell("y", 0))]
    assert series("Energy") == [(col("t"), col(name)) for name in ("kinetic", "potential", "energy")]


def _cells(values, ref):
    """Values of a range like 'MassSpring'!B13:B513 from the cached cells."""
    span = ref.split("!")[1]
    first, _, last = span.partition(":")
    last = last or first
    col, r0, r1 = first.rstrip("0123456789"), int(first.lstrip("ABCDEFGHIJKLMNOPQRSTUVWXYZ")), \
        int(last.lstrip("ABCDEFGHIJKLMNOPQRSTUVWXYZ"))
    return [values.get(f"{col}{r}") for r in range(r0, r1 + 1)]


@pytest.mark.parametrize("case", ["figure2", "over c=3*sqrt(mk)"])
def test_series_caches_equal_the_cells(tmp_path, case):
    """A previewer draws the cached points: they are the cells' values, #N/A points left out."""
    path = build(tmp_path, **CASES[case])
    values = cached(path)[L.name]
    for title, chart in charts(path).items():
        if title not in TITLES:  # TimeState's chart: tests/test_time_state.py
            continue
        for s in chart["series"]:
            for ref, cache in ((s["x"], s["x_cache"]), (s["y"], s["y_cache"])):
                cells = _cells(values, ref)
                assert s["count"] == len(cells)
                want = {i: v for i, v in enumerate(cells) if isinstance(v, (int, float))}
                assert cache.keys() == want.keys(), (title, ref)
                assert all(cache[i] == want[i] for i in want), (title, ref)


def test_animation_series_is_empty_while_flag_is_off(default):
    """F9 = 0 at the last time: the orange trace has no points, the blue curve all 501."""
    _, ch, values = default
    assert values[L.cells["flag"]] == 0
    blue, orange = ch["Time–displacement"]["series"]
    assert len(blue["y_cache"]) == TABLE_ROWS and orange["y_cache"] == {}


@pytest.mark.parametrize("case", ["figure2", "figure3", "undamped c=0", "over c=3*sqrt(mk)",
                                  "strongly over m=0.1 c=10 k=1"])
def test_axes_are_fixed_and_hold_the_whole_motion(tmp_path, case):
    p = CASES[case]
    ch = charts(build(tmp_path, **p))
    t = model.times(p["dt"], TABLE_ROWS)
    u, v = model.motion(p["m"], p["c"], p["k"], p["u0"], p["v0"], t)
    (tx, uy) = ch["Time–displacement"]["axes"]
    (su, sv) = ch["State curve (u, v)"]["axes"]
    assert tx["min"] == 0 and tx["max"] >= t[-1], "t runs from 0 past the last time"
    for ax, data in ((uy, u), (su, u), (sv, v)):
        assert ax["min"] == -ax["max"], "symmetric about 0"
        peak = np.max(np.abs(data))
        assert ax["max"] >= 1.05 * peak, (ax, peak)  # the whole motion fits, with margin
        energy_bound = math.sqrt(2 * (0.5 * p["m"] * p["v0"] ** 2 + 0.5 * p["k"] * p["u0"] ** 2)
                                 / (p["k"] if data is u else p["m"]))
        assert ax["max"] <= 2.5 * energy_bound, "not so wide the curve is lost"
    assert uy == su, "u has the same scale in both charts"


def test_a_mass_at_rest_still_gets_charts(tmp_path):
    """u0 = v0 = 0: nothing moves, every bound is 0; the axes fall back to a unit scale."""
    ch = charts(build(tmp_path, **dict(FIG2, u0=0, v0=0)))
    for title in ("Time–displacement", "State curve (u, v)", "Energy"):
        for ax in ch[title]["axes"]:
            assert ax["max"] > ax["min"], (title, ax)


def test_teacher_overrides_axes(tmp_path):
    out = tmp_path / "o.xlsx"
    assert main(["--t-axis", "10", "--u-axis", "5", "--v-axis", "30", "-o", str(out)]) == 0
    ch = charts(out)
    assert ch["Time–displacement"]["axes"] == [{"min": 0, "max": 10}, {"min": -5, "max": 5}]
    assert ch["State curve (u, v)"]["axes"] == [{"min": -5, "max": 5}, {"min": -30, "max": 30}]


def test_spring_axes_have_equal_scale_and_hold_the_mass(default):
    _, ch, _ = default
    spring = ch["Spring"]
    (x, y) = spring["axes"]
    cx, cy = spring["size_emu"]
    lay = spring["plot_layout"]
    x_per_emu = (x["max"] - x["min"]) / (lay["w"] * cx)
    y_per_emu = (y["max"] - y["min"]) / (lay["h"] * cy)
    assert x_per_emu == pytest.approx(y_per_emu, rel=1e-6)
    p = FIG2
    reach = math.sqrt(p["u0"] ** 2 + p["m"] * p["v0"] ** 2 / p["k"])
    assert y["min"] < -reach - 0.5 and y["max"] > 6


def test_charts_hide_no_cell(default):
    """Every chart sits over empty cells: no paper cell, label or beyond-the-paper block."""
    path, ch, values = default
    used = {cell for cell in values}
    for title, chart in ch.items():
        if title not in TITLES:
            continue
        c0, r0, c1, r1 = chart["anchor"]
        for cell in used:
            col = cell.rstrip("0123456789")
            ci = sum((ord(a) - 64) * 26 ** i for i, a in enumerate(reversed(col))) - 1
            ri = int(cell[len(col):]) - 1
            assert not (c0 <= ci <= c1 and r0 <= ri <= r1), (title, cell)


@pytest.mark.parametrize("c,falls", [(0.0, False), (2.3, True)])
def test_energy_is_flat_when_undamped_and_falls_when_damped(tmp_path, c, falls):
    values = cached(build(tmp_path, **dict(FIG2, c=c)))[L.name]
    tab = L.tables["table"]
    total = np.array([values[tab.cell("energy", i)] for i in range(tab.rows)])
    e0 = 0.5 * FIG2["m"] * FIG2["v0"] ** 2 + 0.5 * FIG2["k"] * FIG2["u0"] ** 2
    assert total[0] == pytest.approx(e0, rel=1e-12)
    if falls:
        assert np.all(np.diff(total) <= 1e-12 * e0) and total[-1] < 0.01 * e0
    else:
        assert np.ptp(total) <= 1e-9 * e0


@pytest.mark.parametrize("u0,v0", [(10, 1.6), (-10, 0), (100, -1000), (-100, 50)])
def test_spring_chart_holds_the_spring_and_mass_at_every_time(tmp_path, u0, v0):
    """u₀ = 10 is inside the u₀ scroll bar's range; the chart must still show the mass (drawn
    about L0/10 high about vertex 0) and the whole spring, up to its fixed end, at every row."""
    path = build(tmp_path, **dict(FIG2, u0=u0, v0=v0))
    values = cached(path)[L.name]
    tab = L.tables["table"]
    u = [values[tab.cell("u", i)] for i in range(tab.rows)]
    L0 = L.constants["spring"]["L0"]
    (_, y) = charts(path)["Spring"]["axes"]
    mass_half = L0 / 20
    assert y["min"] <= min(min(u), 0) - mass_half
    assert y["max"] >= max(max(u) + L0 / 10, L0)
