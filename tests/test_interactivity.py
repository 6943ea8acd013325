"""Issue 6: the workbook is interactive in the real programs.

A student moves a scroll bar and the sheet follows; in the .xlsm the Animation button plays the
motion and every bar resets it.  Proven here in LibreOffice (through UNO, one soffice for the
whole module: tests/support/uno_interactivity.py plays a scripted session and prints JSON), Gnumeric,
openpyxl and oletools.  Expected ranges come from templates/controls.toml, read here; expected
physics from xlbuild.model for the new parameter values, never from the workbook's cached values.

Nothing here skips: a missing program fails the test that needs it.
"""
from __future__ import annotations

import gzip
import json
import os
import re
import signal
import subprocess
import tomllib
import zipfile
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
import openpyxl
import pytest
from oletools.olevba import VBA_Parser
from opc_check import check_package
from spreadsheets import (
    LAST_RUN,
    RENDER_DIR,
    gnumeric_values,
    processes_mentioning,
    read_png,
    render_png,
    require_programs,
    run_in_group,
)
from workbooks import table_span

from xlbuild.build import macros, workbook, writer
from xlbuild.core import model
from xlbuild.core.address import col_index, rc
from xlbuild.core.layout import SHEETS
from xlbuild.core.params import Params
from xlbuild.grading.office import uno_python

HERE = Path(__file__).resolve().parent
TEMPLATES = HERE.parent / "templates"
HELPER = HERE / "support" / "uno_interactivity.py"
HELPER_TIMEOUT = 240

with open(TEMPLATES / "controls.toml", "rb") as f:
    CONTROLS = tomllib.load(f)

MS_L, TS_L, NUM_L = SHEETS["mass_spring"], SHEETS["time_state"], SHEETS["numerics"]
MS, TS, NUM = MS_L.name, TS_L.name, NUM_L.name
TABLE, TS_TABLE, NUM_TABLE = MS_L.tables["table"], TS_L.tables["table"], NUM_L.tables["table"]
FIRST, ROWS = TABLE.first_row, TABLE.rows
GEOMETRY = MS_L.constants["spring"]
VERTICES = MS_L.tables["vertices"]
LAST_ROW = ROWS - 1  # the table's last row, by index


def ms(cell: str) -> str:
    """'MassSpring!C4': a cell or range of MassSpring, as the LibreOffice session names it."""
    return f"{MS}!{cell}"


def ts(cell: str) -> str:
    return f"{TS}!{cell}"


def num(cell: str) -> str:
    return f"{NUM}!{cell}"


M_CELL, TIME_CELL, FLAG, U_NOW, DT_CELL = (MS_L.cells[n] for n in ("m", "time", "flag", "u_now", "dt"))
T_SPAN, U_SPAN, ANIM_U_SPAN = (ms(TABLE.span(n)) for n in ("t", "u", "anim_u"))
TUV_SPAN = ms(table_span(TABLE, "t", "v"))                          # B13:D513
ANIM_STATE_SPAN = ms(table_span(TABLE, "anim_state_u", "anim_state_v"))  # H13:I513
XYZ_SPAN = ts(table_span(TS_TABLE, "x", "z"))                       # A13:C513
ANIM_XYZ_SPAN = ts(table_span(TS_TABLE, "anim_x", "anim_z"))        # E13:G513
LAST_T = ms(TABLE.cell("t", LAST_ROW))                              # B513
SECOND_ANIM_U = ms(TABLE.cell("anim_u", 1))                         # F14

M_POSITION = 137     # the m bar moved to 137: m = 13.7
TIME_ROW = 173       # the time bar moved to row 173: t = 173·Δt
FIRE_POSITION = 70   # the m bar "moved by a user" in the .xlsm
DT_POSITION = 40     # Numerics' Δt bar moved to 40: Δt = 0.02 s for every sheet
NUM_SPANS = {n: num(NUM_TABLE.span(n)) for n in ("t", "exact", "euler_u", "euler_cromer_u", "rk4_u")}
NA_ERROR = 32767     # LibreOffice's error code of #N/A (FormulaError::NotAvailable)
MACRO_URL = "vnd.sun.star.script:VBAProject.Animation.{}?language=Basic&location=document"


# -- what templates/controls.toml asks for ------------------------------------------------------

@dataclass(frozen=True)
class Expected:
    """One scroll bar as controls.toml describes it, in positions and in values."""

    sheet: str
    key: str
    cell: str
    anchor: str
    rows: bool
    pmin: int
    pmax: int
    vmin: float | None = None   # the parameter cell's value at pmin, pmin + 1 and pmax
    vnext: float | None = None
    vmax: float | None = None
    step: float | None = None
    offset: float = 0.0
    driven: str = ""  # 'Sheet!A1': the cell whose formula reads the bar's linked cell

    def __post_init__(self):
        if not self.driven:
            object.__setattr__(self, "driven", f"{self.sheet}!{self.cell}")

    def value(self, position: float) -> float:
        return position * self.step + self.offset


def expected_bars() -> list[Expected]:
    """Every scroll bar of controls.toml: value = position · step + offset, offset = min when
    min < 0 (else 0); a 'rows' bar's position is the table row (value = that row's time)."""
    out = []
    for key, section in CONTROLS.items():
        if key not in SHEETS:
            continue
        layout = SHEETS[key]
        sheet = layout.name
        for name, s in section.items():
            cell, anchor = layout.cells[name], layout.scroll_bars[name]
            if s.get("rows"):
                rows = s.get("count") or layout.tables["table"].rows
                t = model.times(Params().dt, rows)
                out.append(Expected(sheet, name, cell, anchor, True, 0, rows - 1,
                                    t[0], t[1], t[-1]))
                continue
            offset = s["min"] if s["min"] < 0 else 0.0
            pmin = round((s["min"] - offset) / s["step"])
            pmax = round((s["max"] - offset) / s["step"])
            out.append(Expected(sheet, name, cell, anchor, False, pmin, pmax,
                                s["min"], s["min"] + s["step"], s["max"], s["step"], offset))
    return out


# A bar whose cell is another sheet's copy: Numerics' Δt bar drives MassSpring's Δt (issue 15,
# item 4: one Δt for the whole workbook; controls.toml: J7 = Numerics!R4/2000), and Numerics' Δt
# cell reads it back. Bar (sheet key, name) -> the (sheet key, cell name) its position drives.
DRIVES = {("numerics", "dt"): ("mass_spring", "dt")}


def expected_bars_driving() -> list[Expected]:
    out = []
    for e in expected_bars():
        key = next(k for k, lay in SHEETS.items() if lay.name == e.sheet)
        if (key, e.key) in DRIVES:
            sheet, name = DRIVES[key, e.key]
            e = replace(e, driven=f"{SHEETS[sheet].name}!{SHEETS[sheet].cells[name]}")
        out.append(e)
    return out


EXPECTED = expected_bars_driving()


def anchor_shape(anchor: str) -> tuple[int, int]:
    """(columns, rows) an anchor like 'D4:H4' spans."""
    (c1, r1), (c2, r2) = (_cr(a) for a in anchor.split(":"))
    return c2 - c1 + 1, r2 - r1 + 1


def _cr(ref: str) -> tuple[int, int]:
    letters, digits = re.fullmatch(r"\$?([A-Z]+)\$?(\d+)", ref).groups()
    col = 0
    for ch in letters:
        col = col * 26 + ord(ch) - 64
    return col, int(digits)


REF = re.compile(r"(?<![A-Za-z0-9_$.!])(?:\$?([A-Za-z][A-Za-z0-9_]*)[.!])?\$?([A-Z]{1,3})\$?(\d+)(?![\d(])")


def references(formula: str, cell: str, home: str | None = None) -> bool:
    """Whether a formula on sheet `home` (XlsxWriter's syntax, Sheet!A1, or LibreOffice's,
    $Sheet.$A$1) refers to `cell`: 'L41' (on `home`, or on any sheet when `home` is None) or
    'Numerics!R4'."""
    sheet, _, bare = cell.rpartition("!")
    for on, col, row in REF.findall(formula):
        if f"{col}{row}" == bare and (not sheet or home is None or (on or home) == sheet):
            return True
    return False


# -- the workbooks and the LibreOffice session --------------------------------------------------

@pytest.fixture(scope="module")
def books(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("interactivity")
    sheets = workbook.build(Params())
    xlsx = workbook.save(Params(), tmp / "lesson.xlsx")
    xlsm = workbook.save(Params(), tmp / "lesson.xlsm")
    bare = tmp / "lesson-no-bars.xlsx"
    with open(bare, "wb") as f:  # the same workbook without its scroll bars
        writer.write(sheets, f)
    bars = {sheet.name: list(sheet.scroll_bars) for sheet in sheets}
    return {"dir": tmp, "sheets": sheets, "xlsx": xlsx, "xlsm": xlsm, "bare": bare, "bars": bars}


def build_bar(books, sheet: str, cell: str, bar_sheet: str | None = None):
    """The build's ScrollBar (on `bar_sheet`, by default `sheet`) that drives `sheet`!`cell`: the
    cell's formula reads the bar's linked cell."""
    bar_sheet = bar_sheet or sheet
    content = next(s for s in books["sheets"] if s.name == sheet).content(cell)
    found = [b for b in books["bars"][bar_sheet]
             if isinstance(content, str) and references(content, f"{bar_sheet}!{b.link}", sheet)]
    assert len(found) == 1, f"{sheet}!{cell} = {content!r}: {len(found)} bars drive it"
    return found[0]


def driving_bar(books, e: Expected):
    """The build's bar of `e` (on e.sheet), found by the cell it drives."""
    sheet, cell = e.driven.split("!")
    return build_bar(books, sheet, cell, e.sheet)


def _job(books) -> list[dict]:
    """The scripted LibreOffice session: the .xlsx first, then the .xlsm."""
    m_bar = build_bar(books, MS, M_CELL)
    t_bar = build_bar(books, MS, TIME_CELL)
    dt_bar = build_bar(books, MS, DT_CELL, NUM)
    anchors = sorted({f"{s}!{b.anchor}" for s, bars in books["bars"].items() for b in bars}
                     | {f"{e.sheet}!{e.anchor}" for e in EXPECTED})
    cells = sorted({f"{e.sheet}!{e.cell}" for e in EXPECTED} | {e.driven for e in EXPECTED})
    vert = ms(table_span(VERTICES, "x", "y"))
    now = [ms(TIME_CELL), ms(FLAG), ms(U_NOW)]
    steps = [
        {"tag": "x.open", "op": "open", "path": str(books["xlsx"])},
        {"tag": "x.controls", "op": "controls"},
        {"tag": "x.events", "op": "events"},
        {"tag": "x.rects", "op": "rects", "refs": anchors},
        {"tag": "x.formulas", "op": "formulas", "refs": cells},
        {"tag": "x.before", "op": "read", "refs": cells + [U_SPAN]},
        {"tag": "x.set_m", "op": "set", "sheet": MS, "bar": m_bar.link, "value": M_POSITION},
        {"tag": "x.m_set", "op": "read", "refs": [ms(M_CELL)]},
        {"tag": "x.recalc1", "op": "recalc"},
        {"tag": "x.m_recalc", "op": "read", "refs": [ms(M_CELL), U_SPAN, T_SPAN]},
        {"tag": "x.set_t", "op": "set", "sheet": MS, "bar": t_bar.link, "value": TIME_ROW},
        {"tag": "x.t_set", "op": "read", "refs": now},
        {"tag": "x.recalc2", "op": "recalc"},
        {"tag": "x.t_recalc", "op": "read", "refs": [*now, vert, ANIM_U_SPAN, U_SPAN]},
        # Numerics' Δt bar sets Δt for every sheet, then goes back to its start
        {"tag": "x.dt_before", "op": "read", "refs": [TUV_SPAN, XYZ_SPAN, *NUM_SPANS.values()]},
        {"tag": "x.set_dt", "op": "set", "sheet": NUM, "bar": dt_bar.link, "value": DT_POSITION},
        {"tag": "x.recalc_dt", "op": "recalc"},
        {"tag": "x.dt_recalc", "op": "read",
         "refs": [ms(DT_CELL), num(NUM_L.cells["dt"]), TUV_SPAN, XYZ_SPAN, *NUM_SPANS.values()]},
        {"tag": "x.dt_back", "op": "set", "sheet": NUM, "bar": dt_bar.link, "value": dt_bar.value},
        {"tag": "x.recalc_dt_back", "op": "recalc"},
        {"tag": "x.dt_back_read", "op": "read", "refs": [ms(DT_CELL), TUV_SPAN]},
    ]
    for e in EXPECTED:  # last: each bar to its ends and one step, the cells read each time
        sheet, cell = e.driven.split("!")
        content = next(s for s in books["sheets"] if s.name == sheet).content(cell)
        if not any(isinstance(content, str) and references(content, f"{e.sheet}!{b.link}", sheet)
                   for b in books["bars"].get(e.sheet, ())):
            continue  # no bar drives it: the range test says so, the sweep test fails
        bar = driving_bar(books, e)
        for label, position in (("min", e.pmin), ("next", e.pmin + 1), ("max", e.pmax)):
            steps += [{"tag": f"x.sweep.{e.sheet}.{e.key}.{label}.set", "op": "set",
                       "sheet": e.sheet, "bar": bar.link, "value": position},
                      {"tag": f"x.sweep.{e.sheet}.{e.key}.{label}", "op": "read",
                       "refs": sorted({f"{e.sheet}!{e.cell}", e.driven})}]
    steps.append({"tag": "x.close", "op": "close"})

    # the cells Animate overwrites and ResetAnimation puts back: C9, F9, then F13, F14, F513,
    # H13, H14, I13, I14, I513 and TimeState's E13, F13, G13, E14, F14, G14, G513
    formulas = [ms(TIME_CELL), ms(FLAG)] + \
        [ms(TABLE.cell(n, i)) for n, rows in (("anim_u", (0, 1, LAST_ROW)),
                                              ("anim_state_u", (0, 1)),
                                              ("anim_state_v", (0, 1, LAST_ROW)))
         for i in rows] + \
        [ts(TS_TABLE.cell(n, i)) for i in (0, 1) for n in ("anim_x", "anim_y", "anim_z")] + \
        [ts(TS_TABLE.cell("anim_z", LAST_ROW))]
    steps += [
        {"tag": "m.open", "op": "open", "path": str(books["xlsm"]), "macros": True},
        {"tag": "m.controls", "op": "controls"},
        {"tag": "m.events", "op": "events"},
        {"tag": "m.modules", "op": "modules"},
        {"tag": "m.formulas0", "op": "formulas", "refs": formulas},
        {"tag": "m.animate", "op": "run", "macro": "Animation.Animate"},
        {"tag": "m.animated", "op": "read",
         "refs": [TUV_SPAN, ANIM_U_SPAN, ANIM_STATE_SPAN, ms(TIME_CELL), ms(FLAG), LAST_T,
                  XYZ_SPAN, ANIM_XYZ_SPAN]},
        {"tag": "m.reset", "op": "run", "macro": "Animation.ResetAnimation"},
        {"tag": "m.formulas_reset", "op": "formulas", "refs": formulas},
        {"tag": "m.recalc", "op": "recalc"},
        {"tag": "m.after_reset", "op": "read",
         "refs": [ms(TIME_CELL), ms(FLAG), LAST_T, ANIM_U_SPAN, ANIM_STATE_SPAN, ANIM_XYZ_SPAN]},
        # after the reset, the time bar drives the animated curve again
        {"tag": "m.set_t", "op": "set", "sheet": MS, "bar": t_bar.link, "value": TIME_ROW},
        {"tag": "m.recalc2", "op": "recalc"},
        {"tag": "m.t_after_reset", "op": "read",
         "refs": [ms(FLAG), U_SPAN, ANIM_U_SPAN, ANIM_STATE_SPAN]},
        # the bars' assigned macro: animate, then move the m bar two ways
        {"tag": "m.animate2", "op": "run", "macro": "Animation.Animate"},
        {"tag": "m.model_set", "op": "set", "sheet": MS, "bar": m_bar.link, "value": 60},
        {"tag": "m.after_model_set", "op": "formulas", "refs": [ms(FLAG), SECOND_ANIM_U]},
        {"tag": "m.fire", "op": "fire", "sheet": MS, "bar": m_bar.link,
         "value": FIRE_POSITION},
        {"tag": "m.after_fire", "op": "formulas", "refs": [ms(FLAG), SECOND_ANIM_U]},
        {"tag": "m.after_fire_values", "op": "read", "refs": [ms(m_bar.link), ms(M_CELL)]},
        {"tag": "m.close", "op": "close"},
    ]
    return steps


@pytest.fixture(scope="module")
def lo(books):
    """Results of the LibreOffice session, by step tag (one soffice, stopped at the end)."""
    require_programs("soffice")
    python = uno_python()
    profile = books["dir"] / "lo-profile"
    job = books["dir"] / "job.json"
    job.write_text(json.dumps({"profile": str(profile), "steps": _job(books)}), encoding="utf-8")
    try:
        returncode, out, err = run_in_group([python, str(HELPER), str(job)], HELPER_TIMEOUT)
    finally:
        left = processes_mentioning(str(profile))
        for pid in left:  # only processes started with our private profile
            try:
                os.kill(pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
    assert returncode == 0, err[-3000:]
    assert not left, f"soffice processes left running with our profile: {left}"
    result = json.loads(out)
    results = result["results"]
    failed = {tag: r["exception"] for tag, r in results.items()
              if isinstance(r, dict) and "exception" in r}
    print(f"LibreOffice session: {result['total_s']} s (start {result['start_s']} s)")
    results["_failed"] = failed
    return results


def ok(lo, tag):
    """The result of one step, failing the test if that step raised in LibreOffice."""
    assert tag not in lo["_failed"], f"step {tag} failed in LibreOffice:\n{lo['_failed'][tag]}"
    return lo[tag]


def column(rows) -> np.ndarray:
    return np.array([r[0] for r in rows], dtype=float)


def default_params(**changes) -> Params:
    return replace(Params(), **changes)


# -- LibreOffice imports every scroll bar ------------------------------------------------------

@pytest.mark.parametrize("variant", ["x", "m"])
def test_libreoffice_imports_every_scroll_bar_the_build_lists(books, lo, variant):
    """Each ScrollBar of the build is a LibreOffice scroll bar on its sheet, bound to its own
    linked cell on that sheet, with the same range, steps, value, orientation and place."""
    got = ok(lo, f"{variant}.controls")
    rects = ok(lo, "x.rects")
    wanted = [b for bars in books["bars"].values() for b in bars]
    assert len([b for b in wanted if b.sheet == MS]) >= 6  # m, c, k, u0, v0, time
    assert len(got) == len(wanted), [c["name"] for c in got]
    for bar in wanted:
        found = [c for c in got if c["sheet"] == bar.sheet
                 and c["linked_cell"] == f"{bar.sheet}!{bar.link}"]
        assert len(found) == 1, (bar, got)
        c = found[0]
        assert c["binding"] == "com.sun.star.comp.sheet.OCellValueBinding", c
        assert c["linked_cell"] == f"{bar.sheet}!{bar.link}", c
        assert c["linked_sheet"] == c["sheet"] == bar.sheet, c
        assert (c["min"], c["max"], c["inc"], c["page"], c["value"]) == \
            (bar.min, bar.max, bar.inc, bar.page, bar.value), c
        assert c["orientation"] == ("horizontal" if bar.horizontal else "vertical"), c
        anchor = rects[f"{bar.sheet}!{bar.anchor}"]
        assert np.allclose(c["rect"], anchor, atol=20), (c["rect"], anchor)  # 0.2 mm


def test_scroll_bar_ranges_are_those_of_controls_toml(lo):
    """For every bar controls.toml lists: exactly one LibreOffice bar feeds its cell's formula;
    its range is the toml's min..max in steps of `step` (m: positions 1..200 for 0.1..20), one
    line step is one `step`, it lies on its anchor in the anchor's orientation, and it starts at
    the default parameter value."""
    got = ok(lo, "x.controls")
    formulas = ok(lo, "x.formulas")
    before = ok(lo, "x.before")
    rects = ok(lo, "x.rects")
    assert {e.key for e in EXPECTED if e.sheet == MS} >= {"m", "c", "k", "u0", "v0", "time"}
    m = next(e for e in EXPECTED if e.sheet == MS and e.key == "m")
    assert (m.pmin, m.pmax) == (1, 200)
    params, t = Params(), model.times(Params().dt, ROWS)
    for e in EXPECTED:
        ref, home = f"{e.sheet}!{e.cell}", e.driven.split("!")[0]
        feeding = [c for c in got if c["linked_cell"] and c["linked_sheet"] == e.sheet
                   and references(formulas[e.driven], c["linked_cell"], home)]
        assert len(feeding) == 1, (e.driven, formulas[e.driven], [c["linked_cell"] for c in got])
        if e.driven != ref:  # the bar's sheet shows the cell it drives (Numerics!E6 = MassSpring!J7)
            assert references(formulas[ref], e.driven, e.sheet), (ref, formulas[ref], e.driven)
        c = feeding[0]
        assert c["sheet"] == e.sheet, c
        assert (c["min"], c["max"], c["inc"]) == (e.pmin, e.pmax, 1), (e, c)
        cols, rows = anchor_shape(e.anchor)
        assert c["orientation"] == ("horizontal" if cols > rows else "vertical"), (e, c)
        assert np.allclose(c["rect"], rects[f"{e.sheet}!{e.anchor}"], atol=20), (e, c)
        start = t[c["value"]] if e.rows else e.value(c["value"])
        default = t[-1] if e.rows else getattr(params, e.key, None)
        if default is not None:
            assert start == pytest.approx(default, rel=1e-12, abs=1e-12), (e, c)
            for cell in {ref, e.driven}:
                assert before[cell] == pytest.approx(default, rel=1e-12, abs=1e-12), (e, cell, before[cell])


def test_each_bar_sweeps_its_cell_from_min_to_max_in_steps(lo):
    """Moving each bar in LibreOffice to its first, second and last position puts the toml's
    min, min + step and max in the cell it drives (the time bar: the first, second and last
    time of the table)."""
    for e in EXPECTED:
        for ref in {f"{e.sheet}!{e.cell}", e.driven}:  # the bar's cell and the one it drives
            seen = {label: ok(lo, f"x.sweep.{e.sheet}.{e.key}.{label}")[ref]
                    for label in ("min", "next", "max")}
            want = {"min": e.vmin, "next": e.vnext, "max": e.vmax}
            for label in want:
                assert seen[label] == pytest.approx(want[label], rel=1e-12, abs=1e-12), \
                    (e.key, ref, label, seen, want)


# -- moving bars through UNO -------------------------------------------------------------------

def test_m_scroll_bar_sets_the_mass_and_the_motion(lo):
    """ScrollValue = 137 on the m bar: C4 = 13.7 and, recalculated, u(t) in C13:C513 is the
    model's motion for m = 13.7 (the other inputs as the defaults)."""
    assert ok(lo, "x.m_set")[ms(M_CELL)] == M_POSITION / 10  # written and recalculated at once
    after = ok(lo, "x.m_recalc")
    assert after[ms(M_CELL)] == M_POSITION / 10
    p = default_params(m=M_POSITION / 10)
    t = model.times(p.dt, ROWS)
    u, _ = model.motion(p.m, p.c, p.k, p.u0, p.v0, t)
    got_t = column(after[T_SPAN])
    got_u = column(after[U_SPAN])
    np.testing.assert_allclose(got_t, t, rtol=0, atol=1e-12 * t[-1])
    np.testing.assert_allclose(got_u, u, rtol=0, atol=1e-9 * np.abs(u).max())
    before_u = column(ok(lo, "x.before")[U_SPAN])
    assert np.abs(got_u - before_u).max() > 0.1 * np.abs(before_u).max()  # it really moved


def test_time_scroll_bar_moves_time_spring_and_animated_curve(lo):
    """ScrollValue = 173 on the time bar: C9 = t₁₇₃, the flag F9 = 1, L21 = u(t₁₇₃), the spring's
    vertices follow u(t₁₇₃), and F13:F513 shows u up to C9 and #N/A after it."""
    p = default_params(m=M_POSITION / 10)
    t = model.times(p.dt, ROWS)
    u, _ = model.motion(p.m, p.c, p.k, p.u0, p.v0, t)
    scale = np.abs(u).max()
    for tag in ("x.t_set", "x.t_recalc"):
        got = ok(lo, tag)
        assert got[ms(TIME_CELL)] == pytest.approx(t[TIME_ROW], rel=1e-13), tag
        assert got[ms(FLAG)] == 1, tag
        assert got[ms(U_NOW)] == pytest.approx(u[TIME_ROW], abs=1e-9 * scale), tag
    got = ok(lo, "x.t_recalc")
    s = model.spring(float(u[TIME_ROW]), GEOMETRY["L0"], GEOMETRY["S"], GEOMETRY["N"])
    vert = np.array(got[ms(table_span(VERTICES, "x", "y"))], dtype=float)
    assert vert.shape == (VERTICES.rows, 2)
    np.testing.assert_allclose(vert[:, 0], s.x, rtol=0, atol=1e-9)
    np.testing.assert_allclose(vert[:, 1], s.y, rtol=0, atol=1e-9 * GEOMETRY["L0"])
    shown = [r[0] for r in got[ANIM_U_SPAN]]
    assert all(isinstance(v, float) for v in shown[:TIME_ROW + 1]), shown[:TIME_ROW + 1]
    np.testing.assert_allclose(shown[:TIME_ROW + 1], u[:TIME_ROW + 1], rtol=0, atol=1e-9 * scale)
    assert all(v == {"error": NA_ERROR} for v in shown[TIME_ROW + 1:]), \
        [v for v in shown[TIME_ROW + 1:] if v != {"error": NA_ERROR}][:5]


def test_numerics_dt_bar_sets_dt_and_every_sheets_table(lo):
    """Numerics' Δt bar moved to 40 (its helper R4 = 40): MassSpring's J7 = 0.02 and Numerics'
    own Δt with it; MassSpring's t, u, v are the motion at Δt = 0.02 (m = 13.7 from the m bar),
    TimeState's projection is a fixed linear image of the new (t, u, v), and Numerics' t, exact
    u and each method's u follow; moved back, Δt is 0.04 again."""
    dt = DT_POSITION * CONTROLS["numerics"]["dt"]["step"]
    before, got = ok(lo, "x.dt_before"), ok(lo, "x.dt_recalc")
    assert got[ms(DT_CELL)] == got[num(NUM_L.cells["dt"])] == dt
    p = default_params(m=M_POSITION / 10, dt=dt)
    t = model.times(p.dt, ROWS)
    u, v = model.motion(p.m, p.c, p.k, p.u0, p.v0, t)
    tuv = np.array(got[TUV_SPAN], dtype=float)
    np.testing.assert_allclose(tuv[:, 0], t, rtol=0, atol=1e-12 * t[-1])
    np.testing.assert_allclose(tuv[:, 1], u, rtol=0, atol=1e-9 * np.abs(u).max())
    np.testing.assert_allclose(tuv[:, 2], v, rtol=0, atol=1e-9 * np.abs(v).max())
    xyz, xyz0 = np.array(got[XYZ_SPAN], dtype=float), np.array(before[XYZ_SPAN], dtype=float)
    T, *_ = np.linalg.lstsq(tuv, xyz, rcond=None)
    assert np.abs(tuv @ T - xyz).max() <= 1e-9 * np.abs(xyz).max()  # xyz = [t u v]·T
    assert np.abs(xyz - xyz0).max() > 0.1 * np.abs(xyz0).max()  # and it moved
    np.testing.assert_allclose(column(got[NUM_SPANS["t"]]), t, rtol=0, atol=1e-12 * t[-1])
    np.testing.assert_allclose(column(got[NUM_SPANS["exact"]]), u, rtol=0, atol=1e-9 * np.abs(u).max())
    for name, method in (("euler_u", model.euler), ("euler_cromer_u", model.euler_cromer),
                         ("rk4_u", model.rk4)):
        want = method(p.m, p.c, p.k, p.u0, p.v0, p.dt, ROWS).u
        shown = column(got[NUM_SPANS[name]])
        np.testing.assert_allclose(shown, want, rtol=0, atol=1e-9 * np.abs(want).max(), err_msg=name)
        assert np.abs(shown - column(before[NUM_SPANS[name]])).max() > 0.01, name
    back = ok(lo, "x.dt_back_read")
    assert back[ms(DT_CELL)] == Params().dt
    assert column([[r[0]] for r in back[TUV_SPAN]])[-1] == pytest.approx(model.times(Params().dt, ROWS)[-1])


# -- the .xlsm: its VBA, the button, the macros ------------------------------------------------

def test_oletools_recovers_the_animation_module_exactly(books):
    """The Animation module in the .xlsm's vbaProject.bin is animation_macro(sheets), with CRLF
    line ends after its Attribute line, and its ResetAnimation carries the workbook's formulas."""
    with zipfile.ZipFile(books["xlsm"]) as z:
        project = z.read("xl/vbaProject.bin")
    parser = VBA_Parser("vbaProject.bin", data=project, relaxed=False)
    try:
        assert parser.detect_vba_macros()
        found = {stream: code for _, stream, _, code in parser.extract_all_macros()}
    finally:
        parser.close()
    source = macros.animation_macro(books["sheets"]).replace("\r\n", "\n")
    if not source.endswith("\n"):
        source += "\n"
    assert found["VBA/Animation"] == 'Attribute VB_Name = "Animation"\r\n' + \
        source.replace("\n", "\r\n")
    formulas = openpyxl.load_workbook(books["xlsx"])
    for sheet, cell in ((MS, TIME_CELL), (MS, FLAG),
                        *((MS, TABLE.cell(n, 0)) for n in ("anim_u", "anim_state_u", "anim_state_v")),
                        *((TS, TS_TABLE.cell(n, 0)) for n in ("anim_x", "anim_y", "anim_z"))):
        text = formulas[sheet][cell].value
        assert isinstance(text, str) and text.startswith("="), (sheet, cell, text)
        assert f'.Formula = "{text.replace(chr(34), chr(34) * 2)}"' in found["VBA/Animation"], \
            (sheet, cell, text)


def test_libreoffice_imports_the_project_and_binds_the_button(books, lo):
    modules = ok(lo, "m.modules")
    assert modules is not None, "LibreOffice found no VBAProject library"
    assert {"Animation", "ThisWorkbook", "Sheet1", "Sheet2"} <= set(modules)
    text = modules["Animation"]
    assert "Option VBASupport 1" in text
    assert macros.animation_macro(books["sheets"]).replace("\r\n", "\n").strip() in \
        text.replace("\r\n", "\n")
    events = ok(lo, "m.events")
    buttons = [e for e in events if e[2] == "Animation"]
    assert len(buttons) == 1 and buttons[0][0] == MS, events
    assert ["XActionListener", "actionPerformed", "Script", MACRO_URL.format("Animate")] in \
        buttons[0][3], buttons


def test_animate_copies_the_motion_into_the_animation_columns(lo):
    ok(lo, "m.animate")
    got = ok(lo, "m.animated")
    btd = got[TUV_SPAN]
    assert len(btd) == ROWS and all(isinstance(v, float) for row in btd for v in row)
    assert got[ANIM_U_SPAN] == [[row[1]] for row in btd]
    assert got[ANIM_STATE_SPAN] == [[row[1], row[2]] for row in btd]
    assert got[ANIM_XYZ_SPAN] == got[XYZ_SPAN]
    assert got[ms(TIME_CELL)] == got[LAST_T] == btd[-1][0]
    assert got[ms(FLAG)] == 1
    print(f"Animate ran in {lo['m.animate']['seconds']} s")


def test_reset_animation_restores_the_first_row_and_the_flag(lo):
    """After Animate then ResetAnimation, C9, F9 and the first row of every animation column
    hold the formulas they had on load (LibreOffice's syntax on both sides), F9 is 0 again and
    the animated curves are #N/A."""
    ok(lo, "m.reset")
    before, after = ok(lo, "m.formulas0"), ok(lo, "m.formulas_reset")
    for ref in (ms(TIME_CELL), ms(FLAG),
                *(ms(TABLE.cell(n, 0)) for n in ("anim_u", "anim_state_u", "anim_state_v")),
                *(ts(TS_TABLE.cell(n, 0)) for n in ("anim_x", "anim_y", "anim_z"))):
        assert before[ref].startswith("="), (ref, before[ref])
        assert after[ref] == before[ref], ref
    values = ok(lo, "m.after_reset")
    assert values[ms(FLAG)] == 0
    assert values[ms(TIME_CELL)] == values[LAST_T]
    assert values[ANIM_U_SPAN][0] == [{"error": NA_ERROR}]


def test_reset_animation_restores_every_rows_formula(lo):
    """Range("F13:F513").Formula = "=...B13...C13..." must give F14 its own row's formula (B14,
    C14), as Excel fills a range.  LibreOffice 7.4 writes the same text into every cell: after
    ResetAnimation F14..F513 all read row 13, and moving the time bar would draw a flat line."""
    ok(lo, "m.animate")
    ok(lo, "m.reset")
    before, after = ok(lo, "m.formulas0"), ok(lo, "m.formulas_reset")
    assert TABLE.cell("t", 1) in before[SECOND_ANIM_U] and \
        TABLE.cell("u", 1) in before[SECOND_ANIM_U], before
    wrong = {ref: after[ref] for ref in before if after[ref] != before[ref]}
    assert not wrong, f"formulas not restored per row: {wrong}"
    values = ok(lo, "m.after_reset")
    assert all(row == [{"error": NA_ERROR}] for row in values[ANIM_U_SPAN])
    assert all(row == [{"error": NA_ERROR}] * 2 for row in values[ANIM_STATE_SPAN])
    assert all(row == [{"error": NA_ERROR}] * 3 for row in values[ANIM_XYZ_SPAN])


def test_time_bar_animates_the_curves_again_after_reset(lo):
    """After Animate and ResetAnimation, moving the time bar to row 173 shows u and v up to that
    row in the animated columns and #N/A after it, as on a fresh workbook."""
    ok(lo, "m.reset")
    ok(lo, "m.set_t")
    got = ok(lo, "m.t_after_reset")
    assert got[ms(FLAG)] == 1
    u = [r[0] for r in got[U_SPAN]]
    na = {"error": NA_ERROR}
    want_f = [[u[i] if i <= TIME_ROW else na] for i in range(ROWS)]
    bad = [FIRST + i for i in range(ROWS) if got[ANIM_U_SPAN][i] != want_f[i]]
    assert not bad, f"{TABLE.columns['anim_u']} column wrong in rows {bad[:3]}...{bad[-3:]} " \
        f"({len(bad)} rows): {SECOND_ANIM_U} = {got[ANIM_U_SPAN][1]}, want {want_f[1]}"
    bad_h = [FIRST + i for i in range(ROWS)
             if got[ANIM_STATE_SPAN][i][0] != want_f[i][0]]
    assert not bad_h, f"{TABLE.columns['anim_state_u']} column wrong in {len(bad_h)} rows"


def test_scroll_bars_are_assigned_reset_animation_in_the_xlsm_only(books, lo):
    """LibreOffice imports x:FmlaMacro as each bar's adjustmentValueChanged script event; the
    .xlsx's bars have none.  A user's move (the control's own adjustment event) runs
    ResetAnimation: the flag's formula is back."""
    reset = MACRO_URL.format("ResetAnimation")
    links = {f"{b.sheet}!{b.link}" for bars in books["bars"].values() for b in bars}
    for tag, want in (("m.events", [["XAdjustmentListener", "adjustmentValueChanged", "Script",
                                     reset]]), ("x.events", [])):
        bars = [e for e in ok(lo, tag) if e[4] in links]
        assert len(bars) == len(links), (tag, bars)
        for e in bars:
            assert e[3] == want, (tag, e)
    ok(lo, "m.animate2")
    ok(lo, "m.model_set")
    formulas0 = ok(lo, "m.formulas0")
    after_set = ok(lo, "m.after_model_set")
    print(f"after model.ScrollValue = 60 on the animated sheet, {FLAG} holds "
          f"{after_set[ms(FLAG)]!r}: the assigned macro "
          f"{'ran' if after_set[ms(FLAG)] == formulas0[ms(FLAG)] else 'did not run'}")
    ok(lo, "m.fire")
    assert ok(lo, "m.after_fire")[ms(FLAG)] == formulas0[ms(FLAG)]
    m_bar = build_bar(books, MS, M_CELL)
    values = ok(lo, "m.after_fire_values")
    assert values[ms(m_bar.link)] == FIRE_POSITION
    assert values[ms(M_CELL)] == FIRE_POSITION / 10


# -- Gnumeric, openpyxl, the package -----------------------------------------------------------

@pytest.mark.parametrize("variant", ["xlsx", "xlsm"])
def test_gnumeric_opens_the_workbook_without_complaint(books, variant):
    """ssconvert --recalc reads the workbook printing nothing beyond the harness's allow-list,
    and computes the default motion."""
    values = gnumeric_values(books[variant])
    if variant == "xlsx":  # the .xlsm's button and bar macros give allow-listed VML notes
        assert LAST_RUN["ssconvert"].stderr.strip() == "", LAST_RUN["ssconvert"].stderr
    assert set(values) >= {MS, TS}
    rows = values[MS]
    p = Params()
    r, c = rc(M_CELL)
    assert rows[r][c] == pytest.approx(p.m, rel=1e-15)  # C4, from its scroll bar's helper
    u, _ = model.motion(p.m, p.c, p.k, p.u0, p.v0, model.times(p.dt, ROWS))
    u_col = col_index(TABLE.columns["u"])
    got = np.array([rows[FIRST - 1 + i][u_col] for i in range(ROWS)], dtype=float)
    np.testing.assert_allclose(got, u, rtol=0, atol=1e-9 * np.abs(u).max())


@pytest.mark.parametrize("variant", ["xlsx", "xlsm"])
def test_gnumeric_reads_every_scroll_bar(books, variant, tmp_path):
    """Gnumeric's own file lists each bar of the build with its linked cell, range and value."""
    require_programs("ssconvert")
    out = tmp_path / "book.gnumeric"
    run = subprocess.run(["ssconvert", str(books[variant]), str(out)], capture_output=True,
                         text=True, timeout=120, start_new_session=True)
    assert run.returncode == 0 and out.is_file(), run.stderr
    xml = gzip.decompress(out.read_bytes()).decode()
    got = sorted(tuple(re.search(f'{k}="([^"]*)"', b).group(1)
                       for k in ("Input", "Min", "Max", "Inc", "Page", "Value", "Horizontal"))
                 for b in re.findall(r"<gnm:SheetWidgetScrollbar\b[^>]*>", xml))
    want = sorted((f"{b.sheet}!${re.match('[A-Z]+', b.link).group()}$"
                   f"{re.search('[0-9]+', b.link).group()}", str(b.min), str(b.max), str(b.inc),
                   str(b.page), str(b.value), "1" if b.horizontal else "0")
                  for bars in books["bars"].values() for b in bars)
    assert got == want


def test_openpyxl_loads_both_variants(books):
    for path, kwargs in ((books["xlsx"], {}), (books["xlsm"], {}),
                         (books["xlsm"], {"keep_vba": True})):
        wb = openpyxl.load_workbook(path, **kwargs)
        assert wb.sheetnames[:2] == [MS, TS]
        assert wb[MS][M_CELL].value.startswith("=")
    assert wb.vba_archive is not None
    assert "xl/vbaProject.bin" in wb.vba_archive.namelist()


@pytest.mark.parametrize("variant", ["xlsx", "xlsm"])
def test_package_is_sound(books, variant):
    check_package(books[variant])


# -- the picture -------------------------------------------------------------------------------

GREY = np.array([215, 215, 215])  # LibreOffice's scroll-bar track


def _grey(pixels: np.ndarray) -> np.ndarray:
    return (np.abs(pixels.astype(int) - GREY) <= 12).all(axis=2)


def test_libreoffice_draws_the_scroll_bars_on_their_anchors(books, lo):
    """Printed by LibreOffice, the workbook differs from the same workbook without scroll bars
    only on the bars' anchors, and every anchor is drawn (mostly the track's grey)."""
    require_programs("soffice", "pdftoppm")
    out = RENDER_DIR / "interactivity"
    with_bars = render_png(books["xlsx"], out, dpi=100)
    without = render_png(books["bare"], out, dpi=100)
    assert len(with_bars) == len(without) == len(books["sheets"])  # one page per sheet
    rects = ok(lo, "x.rects")
    for page, bare, sheet in zip(with_bars, without, books["sheets"]):
        a, b = read_png(page), read_png(bare)
        assert a.shape == b.shape
        diff = (a != b).any(axis=2)
        bars = books["bars"][sheet.name]
        if not bars:
            assert not diff.any(), f"{page}: differs without scroll bars on {sheet.name}"
            continue
        ys, xs = np.nonzero(diff)
        boxes = np.array([rects[f"{sheet.name}!{bar.anchor}"] for bar in bars], dtype=float)
        left, top = boxes[:, 0].min(), boxes[:, 1].min()
        right, bottom = (boxes[:, 0] + boxes[:, 2]).max(), (boxes[:, 1] + boxes[:, 3]).max()
        width, height = xs.max() + 1 - xs.min(), ys.max() + 1 - ys.min()
        sx, sy = width / (right - left), height / (bottom - top)
        # one scale for both sides, read on the longer: the other side is then predicted, within
        # 5 % or 2 pixels (a lone bar, Numerics' Δt, is ~8 px tall at 100 dpi on a page fitted to
        # 34 columns: its anti-aliased edges are a pixel each, 25 % of its height)
        s = sx if width >= height else sy
        for side, px, length in (("width", width, right - left), ("height", height, bottom - top)):
            assert abs(px - s * length) <= max(0.05 * s * length, 2), (
                f"the drawn region is not the anchors' shape: {side} {px} px, {s * length:.1f} expected")
        covered = np.zeros_like(diff)
        for bar, (x, y, w, h) in zip(bars, boxes):
            x0 = int(round(xs.min() + (x - left) * sx))
            y0 = int(round(ys.min() + (y - top) * sy))
            x1 = int(round(xs.min() + (x + w - left) * sx))
            y1 = int(round(ys.min() + (y + h - top) * sy))
            inner = (slice(y0 + 1, y1 - 1), slice(x0 + 1, x1 - 1))
            area = (y1 - y0 - 2) * (x1 - x0 - 2)
            assert area > 0, (bar.name, x0, y0, x1, y1)
            assert diff[inner].sum() >= 0.6 * area, (bar.name, diff[inner].sum(), area)
            assert _grey(a[inner]).sum() >= 0.4 * area, (bar.name, _grey(a[inner]).sum(), area)
            assert _grey(b[inner]).sum() == 0, bar.name
            covered[max(y0 - 2, 0):y1 + 2, max(x0 - 2, 0):x1 + 2] = True
        assert (diff & ~covered).sum() == 0, "pixels changed outside the bars' anchors"
        print(f"{page.name}: {len(bars)} scroll bars drawn, {int(diff.sum())} pixels differ "
              f"from {bare.name}, {int(_grey(a).sum())} track-grey pixels")
