"""Sheet 2, TimeState (paper section 6): the rotation matrices, T = Rv × Ru × Rt by MMULT, the
projection [x' y' z'] = [t u v] × S × T by one MMULT array formula, its animated copy, the chart.

The references here are built afresh from the paper: Rv, Ru, Rt as section 6 prints them and the
model's (t, u, v), never from xlbuild's own sheet code. The programs that recalculate are the
`formulas` engine, LibreOffice (recalculating on load) and Gnumeric (ssconvert --recalc).
"""
from __future__ import annotations

import math
import re
import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path

import numpy as np
import openpyxl
import pytest
import spreadsheets as ss
from command import run
from workbooks import TABLE_ROWS, build, formulas_of, recalculate, table_span

from xlbuild.build.charts import BLUE, ORANGE
from xlbuild.build.sheets import time_state
from xlbuild.core import model
from xlbuild.core.address import absolute, offset
from xlbuild.core.errors import ParameterError
from xlbuild.core.layout import SHEETS
from xlbuild.core.params import Params

L = SHEETS["time_state"]
MS = SHEETS["mass_spring"]
NAME = L.name
TAB, MS_TAB = L.tables["table"], MS.tables["table"]
ROWS = range(TAB.rows)  # the table's rows, by index: TAB.cell(name, i)
ANGLES = ("theta_v", "theta_u", "theta_t")
ANIMATED = ("anim_x", "anim_y", "anim_z")  # the animated copy's columns
DEFAULT = Params()
VIEWS = {  # (θv, θu, θt) in degrees
    "default": (DEFAULT.theta_v, DEFAULT.theta_u, DEFAULT.theta_t),
    "0/0/0": (0, 0, 0),
    "θv=90": (90, 0, 0),
    "θu=90": (0, 90, 0),
    "θt=90": (0, 0, 90),
    "30/45/60": (30, 45, 60),
    "beyond a turn": (370, -725, 1e6),
}


# -- the references: the paper's matrices, the model's motion --------------------------------

def paper_T(theta_v: float, theta_u: float, theta_t: float) -> np.ndarray:
    """T = Rv × Ru × Rt with Rv, Ru, Rt exactly as the paper's section 6 prints them."""
    v, u, t = np.deg2rad([theta_v, theta_u, theta_t])
    Rv = np.array([[np.cos(v), -np.sin(v), 0], [np.sin(v), np.cos(v), 0], [0, 0, 1]])
    Ru = np.array([[np.cos(u), 0, -np.sin(u)], [0, 1, 0], [np.sin(u), 0, np.cos(u)]])
    Rt = np.array([[1, 0, 0], [0, np.cos(t), -np.sin(t)], [0, np.sin(t), np.cos(t)]])
    return Rv @ Ru @ Rt


def motion(p: Params) -> np.ndarray:
    """The model's (t, u, v), 501 rows."""
    t = model.times(p.dt, TABLE_ROWS)
    u, v = model.motion(p.m, p.c, p.k, p.u0, p.v0, t)
    return np.column_stack([t, u, v])


def projection(p: Params, s: float) -> np.ndarray:
    """[t u v] with t scaled by s, rotated by the paper's T."""
    return motion(p) * [s, 1, 1] @ paper_T(*turn(p.theta_v, p.theta_u, p.theta_t))


def turn(*angles: float) -> list[float]:
    """The angles as the sheet stores them, within one turn (exactly: fmod). Rotating by 1e6°
    itself would lose ~1e-12 to the cosine of a large argument."""
    return [math.fmod(a, 360) for a in angles]


# -- reading blocks ---------------------------------------------------------------------------

def cells(first: str, rows: int, cols: int) -> list[list[str]]:
    r0, c0 = ss.parse_ref(first)
    return [[f"{openpyxl.utils.get_column_letter(c0 + j + 1)}{r0 + i + 1}" for j in range(cols)]
            for i in range(rows)]


def block_span(first: str, rows: int = 3, cols: int = 3) -> str:
    """'H2:J4': the range of a block from its top-left cell."""
    return f"{first}:{offset(first, rows - 1, cols - 1)}"


BLOCKS = {  # the array formulas: top-left cell and shape
    "T": (L.cells["T"], 3, 3),
    "projection": (TAB.cell("x", 0), TAB.rows, 3),
    "axes": (L.cells["axis_projection"], 6, 3),
}


def block(rows: ss.Rows, name: str) -> np.ndarray:
    first, n, m = BLOCKS[name]
    out = np.array([[ss.cell(rows, ref) for ref in line] for line in cells(first, n, m)],
                   dtype=object)
    assert all(isinstance(x, float) for x in out.flat), f"{name}: not all numbers"
    return out.astype(float)


def close(a: np.ndarray, b: np.ndarray, rel: float) -> bool:
    scale = max(np.max(np.abs(b)), 1e-300)
    return bool(np.max(np.abs(a - b)) <= rel * scale)


@pytest.fixture(scope="module")
def workbooks(tmp_path_factory):
    """One workbook per view, built once: {view: path}."""
    folder = tmp_path_factory.mktemp("views")
    return {view: build(folder, f"view{i}.xlsx", theta_v=a, theta_u=b, theta_t=c)
            for i, (view, (a, b, c)) in enumerate(VIEWS.items())}


# -- the cells --------------------------------------------------------------------------------

def test_figure17_cells_and_formulas(tmp_path):
    """Angles in F2:F4, the paper's matrices entry by entry, T and the projection by MMULT."""
    path = build(tmp_path)
    ws = openpyxl.load_workbook(path)[NAME]
    at = L.cells
    beside = lambda name: offset(at[name], 0, -1)  # noqa: E731  a label, left of its cell
    assert [ws[beside(n)].value for n in ANGLES] == ["θv=", "θu=", "θt="]
    # the angles are driven by their scroll bars' positions B7:B9 (degrees + 180)
    helpers = L.tables["helpers"]
    assert [ws[at[n]].value for n in ANGLES] == [
        f"={helpers.cell('position', i)}-180" for i in range(3)]
    shown = openpyxl.load_workbook(path, data_only=True)[NAME]
    assert [shown[at[n]].value for n in ANGLES] == [-20, 8, -10]
    assert [ws[f"{TAB.columns[n]}{TAB.header_row}"].value for n in ("x", "y", "z")] == [
        "x'", "y'", "z'"]
    rv, ru, rt = (f"RADIANS({L.ref(n)})" for n in ANGLES)
    matrices = {
        "Rv": [[f"=COS({rv})", f"=-SIN({rv})", 0], [f"=SIN({rv})", f"=COS({rv})", 0], [0, 0, 1]],
        "Ru": [[f"=COS({ru})", 0, f"=-SIN({ru})"], [0, 1, 0], [f"=SIN({ru})", 0, f"=COS({ru})"]],
        "Rt": [[1, 0, 0], [0, f"=COS({rt})", f"=-SIN({rt})"], [0, f"=SIN({rt})", f"=COS({rt})"]],
        "S": [[f"={L.ref('scale')}", 0, 0], [0, 1, 0], [0, 0, 1]],
    }
    want = {offset(at[name], i, j): entry for name, rows in matrices.items()
            for i, row in enumerate(rows) for j, entry in enumerate(row)}
    assert {cell: ws[cell].value for cell in want} == want
    # each block labelled in the column to its left, on its middle row
    assert [ws[offset(at[n], 1, -1)].value for n in ("Rv", "Ru", "Rt", "T", "S")] + [
        ws[beside("scale")].value] == ["Rv=", "Ru=", "Rt=", "T=", "S=", "s="]
    arrays = {x.coordinate: x.value for row in ws.iter_rows() for x in row
              if isinstance(x.value, openpyxl.worksheet.formula.ArrayFormula)}
    rv_, ru_, rt_, t_, s_ = (block_span(at[n]) for n in ("Rv", "Ru", "Rt", "T", "S"))
    axes = block_span(at["axis_points"], 6, 3)
    assert {cell: (f.ref, f.text) for cell, f in arrays.items()} == {
        at["T"]: (t_, f"=MMULT(MMULT({rv_},{ru_}),{rt_})"),
        TAB.cell("x", 0): (table_span(TAB, "x", "z"),
                           f"=MMULT(MMULT({MS.name}!{table_span(MS_TAB, 't', 'v')},{s_}),{t_})"),
        # IFERROR: the exercise's T may be empty, and MMULT of an empty block is #VALUE!
        at["axis_projection"]: (block_span(at["axis_projection"], 6, 3),
                               f"=IFERROR(MMULT(MMULT({axes},{s_}),{t_}),0)"),
    }
    # the t axis runs to the last time
    assert ws[offset(at["axis_points"], 1, 0)].value == (
        f"={MS.name}!{absolute(MS_TAB.cell('t', MS_TAB.rows - 1))}")
    for i in (0, 287, TAB.rows - 1):  # rows 13, 300, 513 in the paper's layout
        shown_at = (f"AND({MS.qualified('flag')}=1,"
                    f"{MS.name}!{MS_TAB.cell('t', i)}<={MS.qualified('time')})")
        assert ws[TAB.cell("anim_x", i)].value == f"=IF({shown_at},{TAB.cell('x', i)},NA())"
        assert ws[TAB.cell("anim_z", i)].value == f"=IF({shown_at},{TAB.cell('z', i)},NA())"
    # the T block is filled (figure 17: "rotation matrix (blue)")
    fill = ws[at["T"]].fill.fgColor.rgb
    assert fill and fill.upper().endswith("9DC3E6")


def test_every_cell_of_the_mmult_blocks_holds_its_value(workbooks):
    """XlsxWriter caches an array formula's top-left cell only; every other cell is cached too."""
    for view, path in workbooks.items():
        p = Params(**dict(zip(("theta_v", "theta_u", "theta_t"), VIEWS[view])))
        stored = ss.stored_values(path)[NAME]
        s = ss.cell(stored, L.cells["scale"])
        T = paper_T(*turn(*VIEWS[view]))
        assert close(block(stored, "T"), T, 1e-13), view
        assert close(block(stored, "projection"), projection(p, s), 1e-12), view
        assert all(ss.cell(stored, TAB.cell(n, i)) == "#N/A" for n in ANIMATED for i in ROWS), view


def test_formula_text_does_not_depend_on_the_view(workbooks):
    texts = [formulas_of(path)[NAME] for path in workbooks.values()]
    assert all(t == texts[0] for t in texts)


def test_angles_are_stored_within_one_turn(workbooks):
    """370° is stored as 10°, -725° as -5°: the same view, and COS/SIN arguments every program
    computes alike (1e6° as 1e6 mod 360 = 280°)."""
    stored = ss.stored_values(workbooks["beyond a turn"])[NAME]
    assert [ss.cell(stored, L.cells[n]) for n in ANGLES] == [10, -5, 280]


# -- the time-scale factor ----------------------------------------------------------------------

def test_time_scale_is_automatic_and_round_by_default(tmp_path):
    """Figure 2: s·20 s ≈ 2.5·√(u_max·v_max) = 12.6, made round: s = 0.6."""
    u_max = math.sqrt(1.9**2 + 5.1 * 1.6**2 / 250)
    v_max = math.sqrt(1.6**2 + 250 * 1.9**2 / 5.1)
    assert 0.55 < 2.5 * math.sqrt(u_max * v_max) / 20 < 0.65
    stored = ss.stored_values(build(tmp_path))[NAME]
    assert ss.cell(stored, L.cells["scale"]) == 0.6 and ss.cell(stored, L.cells["S"]) == 0.6
    given = ss.stored_values(build(tmp_path, "given.xlsx", time_scale=1.25))[NAME]
    assert ss.cell(given, L.cells["scale"]) == 1.25
    assert time_state.time_scale(Params(u0=0, v0=0), 20.0) == 1  # at rest: t as it is


# -- recalculated: formulas, LibreOffice, Gnumeric ----------------------------------------------

@pytest.fixture(scope="module")
def view_function(engine):
    """The `formulas` engine's TimeState: (θv, θu, θt, s) -> (T, projection, axes)."""
    path, xl = engine
    key = lambda cell: f"'[{path.name}]{NAME.upper()}'!{cell}"  # noqa: E731
    inputs = [key(L.cells[n]) for n in (*ANGLES, "scale")]
    outputs = [key(f"{first}:{cells(first, n, m)[-1][-1]}") for first, n, m in BLOCKS.values()]
    func = xl.compile(inputs=inputs, outputs=outputs)

    def view(*args):
        return [np.asarray(r.value, dtype=float) for r in func(*args)]

    return view


@pytest.mark.parametrize("view", list(VIEWS))
def test_formulas_engine_T_is_a_rotation_and_the_projection_the_papers(view_function, view):
    angles = turn(*VIEWS[view])
    s = 0.6
    T, P, axes = view_function(*angles, s)
    assert np.max(np.abs(T @ T.T - np.eye(3))) <= 1e-15 * 4
    assert abs(np.linalg.det(T) - 1) <= 1e-15 * 4
    assert close(T, paper_T(*angles), 1e-12)
    p = Params(**dict(zip(("theta_v", "theta_u", "theta_t"), VIEWS[view])))
    assert close(P, projection(p, s), 1e-12)
    assert close(axes, np.array([[0, 0, 0], [20, 0, 0], [0, 0, 0], [0, 2.5, 0], [0, 0, 0],
                                 [0, 0, 15]]) * [s, 1, 1] @ paper_T(*angles), 1e-12)


def test_formulas_engine_view_000_is_t_against_u(view_function):
    """With no rotation the projection is the identity: the chart draws s·t against u(t)."""
    _, P, _ = view_function(0, 0, 0, 0.6)
    tuv = motion(DEFAULT)
    assert np.array_equal(P[:, 0], 0.6 * tuv[:, 0]) and np.array_equal(P[:, 1:], tuv[:, 1:])


def test_formulas_engine_animated_copy_follows_the_current_time(engine):
    """MassSpring's C9 = 10 s sets the flag F9 = 1: E:G copy A:C up to t = 10 s, #N/A after."""
    got = recalculate(engine, {MS.cells["time"]: 10.0})
    ts, ms = got[NAME.upper()], got[MS.name.upper()]
    assert ms[MS.cells["flag"]] == 1
    P = projection(DEFAULT, 0.6)
    for i in ROWS:
        shown = ms[MS_TAB.cell("t", i)] <= 10
        for k, name in enumerate(ANIMATED):
            ref = TAB.cell(name, i)
            value = ts[ref]
            if shown:
                assert abs(float(value) - P[i, k]) <= 1e-12 * 15, ref
            else:
                assert str(value) == "#N/A", ref
    assert sum(ms[MS_TAB.cell("t", i)] <= 10 for i in ROWS) == 251


@pytest.mark.parametrize("view", list(VIEWS))
def test_libreoffice_recalculates_what_is_cached(workbooks, view):
    """LibreOffice, recalculating on load: every cell of every MMULT block equals the cached
    value; T is a rotation (orthogonal, determinant 1); the projection is the paper's."""
    path = workbooks[view]
    stored = ss.stored_values(path)[NAME]
    lo = ss.libreoffice_values(path, recalc=True)[NAME]
    for name in BLOCKS:
        assert close(block(lo, name), block(stored, name), 1e-13), f"{view} {name}"
    T = block(lo, "T")
    assert np.max(np.abs(T @ T.T - np.eye(3))) <= 1e-14
    assert abs(np.linalg.det(T) - 1) <= 1e-14
    p = Params(**dict(zip(("theta_v", "theta_u", "theta_t"), VIEWS[view])))
    assert close(block(lo, "projection"), projection(p, ss.cell(stored, L.cells["scale"])), 1e-12)
    # the other formulas too: the matrices, S, the animated copy (#N/A: the flag is 0)
    for name in ("Rv", "Ru", "Rt", "S"):
        for ref in sum(cells(L.cells[name], 3, 3), []):
            assert abs(ss.cell(lo, ref) - ss.cell(stored, ref)) <= 1e-15, f"{view} {ref}"
    assert all(ss.cell(lo, TAB.cell(n, i)) == "#N/A" for n in ANIMATED for i in ROWS)


@pytest.mark.parametrize("view", ["default", "0/0/0", "θu=90", "beyond a turn"])
def test_gnumeric_recalculates_what_is_cached(workbooks, view):
    path = workbooks[view]
    stored = ss.stored_values(path)[NAME]
    gn = ss.gnumeric_values(path)[NAME]
    for name in BLOCKS:
        assert close(block(gn, name), block(stored, name), 1e-13), f"{view} {name}"
    assert all(ss.cell(gn, TAB.cell(n, i)) == "#N/A" for n in ANIMATED for i in ROWS)


def test_libreoffice_as_stored_shows_the_cached_blocks(workbooks):
    """A student's view (no recalculation): the whole projection, not zeros past A13."""
    path = workbooks["default"]
    lo = ss.libreoffice_values(path, recalc=False)[NAME]
    stored = ss.stored_values(path)[NAME]
    for name in BLOCKS:
        assert close(block(lo, name), block(stored, name), 1e-14), name
    assert np.count_nonzero(block(lo, "projection")[1:]) > 1400


# -- the chart ------------------------------------------------------------------------------------

def _parts(path: Path) -> dict[str, bytes]:
    with zipfile.ZipFile(path) as z:
        return {n: z.read(n) for n in z.namelist()}


C = "{http://schemas.openxmlformats.org/drawingml/2006/chart}"
XDR = "{http://schemas.openxmlformats.org/drawingml/2006/spreadsheetDrawing}"


def time_state_chart(parts: dict[str, bytes]) -> ET.Element:
    found = [ET.fromstring(b) for n, b in parts.items()
             if re.fullmatch(r"xl/charts/chart\d+\.xml", n) and f"'{NAME}'!".encode() in b]
    assert len(found) == 1
    return found[0]


def test_chart_series_point_at_the_projection_and_the_axes(tmp_path):
    chart = time_state_chart(_parts(build(tmp_path)))
    assert chart.find(f".//{C}scatterChart") is not None
    refs = [f.text for f in chart.iter(f"{C}f")]
    sheet = f"'{NAME}'!"
    axes = [sheet + f"{offset(L.cells['axis_projection'], 2 * i, j)}:"
            f"{offset(L.cells['axis_projection'], 2 * i + 1, j)}"
            for i in range(3) for j in range(2)]  # each axis's origin and end, x' then y'
    assert refs == [sheet + TAB.span("x"), sheet + TAB.span("y"),
                    sheet + TAB.span("anim_x"), sheet + TAB.span("anim_y"), *axes]
    colours = [s.find(f"{C}spPr//*[@val]").get("val") for s in chart.iter(f"{C}ser")]
    assert colours[:2] == [BLUE.lstrip("#"), ORANGE.lstrip("#")]
    names = [s.find(f"{C}tx//{C}v").text for s in chart.iter(f"{C}ser")]
    assert names[2:] == ["t axis", "u axis", "v axis"]


def test_chart_caches_are_the_cells_values(workbooks):
    """A previewer draws the cached points: the projection's and the axes' cached values, and
    none of the animated copy while it is all #N/A."""
    from charts_xml import charts

    path = workbooks["default"]
    stored = ss.stored_values(path)[NAME]
    (chart,) = [c for c in charts(path).values() if c["series"][0]["x"].startswith(f"'{NAME}'")]
    for s in chart["series"]:
        for ref, cache in ((s["x"], s["x_cache"]), (s["y"], s["y_cache"])):
            first, last = ref.split("!")[1].split(":")
            (r0, c0), (r1, _) = ss.parse_ref(first), ss.parse_ref(last)
            want = {i: stored[r0 + i][c0] for i in range(r1 - r0 + 1)
                    if isinstance(stored[r0 + i][c0], float)}
            assert cache.keys() == want.keys(), ref
            assert all(abs(cache[i] - want[i]) <= 1e-15 * max(1, abs(want[i])) for i in want), ref
    assert chart["series"][1]["x_cache"] == {}


def test_chart_axes_are_fixed_with_equal_scale(workbooks):
    """x' and y' have the same gridline step and as many units per pixel: a rotation looks like
    one. The bounds hold the whole curve and the axes drawn."""
    for view, path in workbooks.items():
        chart = time_state_chart(_parts(path))
        axes = chart.findall(f".//{C}valAx")
        lo_hi = [(float(a.find(f"{C}scaling/{C}min").get("val")),
                  float(a.find(f"{C}scaling/{C}max").get("val"))) for a in axes]
        steps = [float(a.find(f"{C}majorUnit").get("val")) for a in axes]
        layout = {k: float(chart.find(f".//{C}plotArea/{C}layout//{C}{k}").get("val"))
                  for k in ("w", "h")}
        (x0, x1), (y0, y1) = lo_hi
        assert steps[0] == steps[1], view
        per_px_x = (x1 - x0) / (layout["w"] * 640)
        per_px_y = (y1 - y0) / (layout["h"] * 440)
        assert abs(per_px_x / per_px_y - 1) < 1e-9, view
        stored = ss.stored_values(path)[NAME]
        for name in ("projection", "axes"):
            xy = block(stored, name)[:, :2]
            assert x0 <= xy[:, 0].min() and xy[:, 0].max() <= x1, view
            assert y0 <= xy[:, 1].min() and xy[:, 1].max() <= y1, view


def test_chart_hides_no_cell_with_content(tmp_path):
    path = build(tmp_path)
    parts = _parts(path)
    drawing = next(b for n, b in parts.items() if n.startswith("xl/drawings/drawing")
                   and b"chart" in b and n.endswith(".xml")
                   and _sheet_of_drawing(parts, n) == NAME)
    anchor = ET.fromstring(drawing).find(f"{XDR}twoCellAnchor")
    c0, r0 = (int(anchor.find(f"{XDR}from/{XDR}{k}").text) for k in ("col", "row"))
    c1, r1 = (int(anchor.find(f"{XDR}to/{XDR}{k}").text) for k in ("col", "row"))
    assert (c0, r0) == ss.parse_ref(L.cells["chart"])[::-1]
    ws = openpyxl.load_workbook(path)[NAME]
    under = [c.coordinate for row in ws.iter_rows(min_row=r0 + 1, max_row=r1 + 1,
                                                  min_col=c0 + 1, max_col=c1 + 1)
             for c in row if c.value is not None]
    assert under == []


def _sheet_of_drawing(parts: dict[str, bytes], drawing: str) -> str:
    """The name of the sheet whose relationships point at `drawing`."""
    target = "../drawings/" + drawing.rsplit("/", 1)[1]
    for name, body in parts.items():
        m = re.fullmatch(r"xl/worksheets/_rels/(sheet\d+)\.xml\.rels", name)
        if m and target.encode() in body:
            return _sheet_names(parts)[int(m.group(1)[5:]) - 1]
    return ""


def _sheet_names(parts: dict[str, bytes]) -> list[str]:
    root = ET.fromstring(parts["xl/workbook.xml"])
    return [s.get("name") for s in root.iter(
        "{http://schemas.openxmlformats.org/spreadsheetml/2006/main}sheet")]


def _blue_box(png: Path) -> tuple[int, int, int]:
    """(number of chart-blue pixels, width, height of their bounding box)."""
    pixels = ss.read_png(png).astype(np.int16)
    blue = (np.abs(pixels - np.array(list(bytes.fromhex(BLUE[1:])), np.int16)) <= 40).all(axis=2)
    ys, xs = np.nonzero(blue)
    return int(blue.sum()), int(xs.max() - xs.min()), int(ys.max() - ys.min())


def test_chart_renders_the_helix_and_at_000_the_time_displacement_curve(workbooks):
    """LibreOffice prints TimeState (its sheet's page, the second) with the curve in blue, no
    orange (flag 0). Seen obliquely the helix fills a box of some height; at 0/0/0 it is the
    flat t-u curve."""
    boxes = {}
    for view in ("default", "0/0/0"):
        pages = ss.render_png(workbooks[view], ss.RENDER_DIR / "time_state")
        sheets = ss.sheet_names(workbooks[view])
        assert len(pages) == len(sheets) == 3  # one page per sheet: MassSpring, TimeState, Numerics
        page = pages[sheets.index(NAME)]
        boxes[view] = _blue_box(page)
        assert ss.count_colour_pixels(page, ORANGE) == 0
        assert boxes[view][0] > 100, (view, boxes[view])  # 80 dpi: a thin line, ~150-400 px
    (_, _, h), (_, w0, h0) = boxes["default"], boxes["0/0/0"]
    assert w0 > 3 * h0, "0/0/0: t against u, wider than tall"
    assert h > 1.5 * h0, "the oblique view shows the helix's depth"


# -- the command line and the parameters --------------------------------------------------------

def test_cli_angles_and_time_scale(tmp_path):
    r = run(tmp_path, "--theta-v", "30", "--theta-u", "-45", "--theta-t", "400",
            "--time-scale", "0.5", "-o", "v.xlsx")
    assert r.returncode == 0, r.stderr
    stored = ss.stored_values(tmp_path / "v.xlsx")[NAME]
    assert [ss.cell(stored, L.cells[n]) for n in (*ANGLES, "scale")] == [30, -45, 40, 0.5]


ANGLE = "--theta-{0} (rotation angle θ{0} about the {0} axis) must be a finite number"
SCALE = "--time-scale (time-scale factor s, 0 = automatic)"
BAD = [
    (["--theta-v", "inf"], ANGLE.format("v")),
    (["--theta-u", "nan"], ANGLE.format("u")),
    (["--theta-t", "ten"], ANGLE.format("t")),
    (["--theta-t", "-inf"], ANGLE.format("t")),
    (["--time-scale", "-1"], SCALE + " must be a number from 0 to 1e+06"),
    (["--time-scale", "inf"], SCALE),
]


@pytest.mark.parametrize("args,message", BAD, ids=[" ".join(a) for a, _ in BAD])
def test_cli_bad_view_one_line_exit_2_no_file(tmp_path, args, message):
    r = run(tmp_path, *args)
    assert r.returncode == 2 and r.stdout == ""
    lines = r.stderr.splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"xlbuild: error: {message}"), r.stderr
    assert "; got " in lines[0]
    assert list(tmp_path.iterdir()) == []


def test_params_refuse_what_the_cli_refuses():
    with pytest.raises(ParameterError, match=r"^--theta-v \(.*\) must be a finite number of "
                                              r"degrees; got inf$"):
        Params(theta_v=math.inf)
    with pytest.raises(ParameterError, match=r"^--time-scale .* got -0.1$"):
        Params(time_scale=-0.1)
    assert Params(theta_u=-1e300).theta_u == -1e300  # any finite angle
