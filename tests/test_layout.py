"""templates/layout.toml is the one place that says where things go.

- The paper's cells are pinned here, from ../shared/DESIGN.md's tables (paper figures 2, 3, 9,
  11, 16-19): the only test that writes those addresses, so the layout cannot drift from the
  paper unnoticed.
- The product code, controls.toml and the VBA source write no address of their own.
- A copy of the product with a changed layout (a shorter table, the energy block moved) builds
  workbooks, .xlsm included, that LibreOffice recalculates with no error cell and whose charts,
  TimeState projection and macro follow the layout.
"""
from __future__ import annotations

import ast
import json
import os
import re
import shutil
import subprocess
import sys
import tomllib
from pathlib import Path

import numpy as np
import pytest
from batch import libreoffice_batch
from charts_xml import charts
from oletools.olevba import VBA_Parser
from recalculated import differences_from_cache, error_cells
from spreadsheets import cell, require_programs, stored_values

from xlbuild.build import workbook
from xlbuild.core import layout
from xlbuild.core.address import col_name, offset
from xlbuild.core.params import Params
from xlbuild.grading.office import uno_python

ROOT = Path(__file__).resolve().parents[1]
MS, TS = layout.MASS_SPRING, layout.SHEETS["time_state"]


# -- the paper's cells -------------------------------------------------------------------------

def test_the_paper_cells():
    """DESIGN.md's cell tables, restated: sheet 1 (figures 2, 3, 9, 11) and sheet 2 (section 6)."""
    assert (MS.name, TS.name) == ("MassSpring", "TimeState")
    paper = {"m": "C4", "c": "C5", "k": "C6", "omega": "C7", "alpha": "E7", "u0": "J4",
             "v0": "J5", "dt": "J7", "time": "C9", "flag": "F9",
             "L0": "L13", "S": "L14", "N": "L15", "Ls": "L16", "Sy": "L17", "theta": "L18",
             "Sx": "L19", "u_now": "L21"}
    assert {name: MS.cells[name] for name in paper} == paper
    labels = {"A1": "Spring-mass system. Free-vibration with damping", "B3": "Parameters",
              "I3": "Initial conditions", "B4": "m=", "B5": "c=", "B6": "k=", "B7": "ω=",
              "D7": "α=", "I4": "u₀=", "I5": "v₀=", "I6": "Time discretization", "I7": "Δt=",
              "B9": "t=", "B12": "t", "C12": "u(t)", "D12": "v(t)", "K11": "Geometry Spring",
              "K13": "L0=", "K21": "u=", "M12": "n", "N12": "x", "O12": "y"}
    sheet = workbook.build()[0]  # the English workbook: its symbols and words
    built = {f"{col_name(x.col)}{x.row + 1}": x.content for x in sheet.cells if isinstance(x.content, str)}
    built = {c: v for c, v in built.items() if c in labels}
    assert built == labels
    table = MS.tables["table"]
    assert (table.header_row, table.first_row, table.last_row) == (12, 13, 513)
    assert [table.span(n) for n in ("t", "u", "v", "anim_u", "anim_state_u", "anim_state_v")] == [
        "B13:B513", "C13:C513", "D13:D513", "F13:F513", "H13:H513", "I13:I513"]
    vertices = MS.tables["vertices"]  # the spring's 25 vertices n = 0..24 in M13:O37
    assert [vertices.span(n) for n in ("n", "x", "y")] == ["M13:M37", "N13:N37", "O13:O37"]
    assert MS.constants["spring"] == {"L0": 6, "S": 1.5, "N": 20}

    assert {n: TS.cells[n] for n in ("theta_v", "theta_u", "theta_t")} == {
        "theta_v": "F2", "theta_u": "F3", "theta_t": "F4"}
    assert [TS.labels[c] for c in ("E2", "E3", "E4", "A12", "B12", "C12")] == [
        "θv=", "θu=", "θt=", "x'", "y'", "z'"]
    state = TS.tables["table"]
    assert (state.first_row, state.last_row) == (13, 513)
    assert [state.span(n) for n in ("x", "z", "anim_x", "anim_z")] == [
        "A13:A513", "C13:C513", "E13:E513", "G13:G513"]
    # the 3×3 blocks Rv, Ru, Rt, T sit in rows 2-4, right of F
    for name in ("Rv", "Ru", "Rt", "T"):
        col, row = re.fullmatch(r"([A-Z]+)(\d+)", TS.cells[name]).groups()
        assert int(row) == 2 and len(col) == 1 and col > "F", (name, TS.cells[name])


# -- no address outside the layout -------------------------------------------------------------

ADDRESS = re.compile(r"(?<![A-Za-z0-9_$])\$?[A-Z]{1,3}\$?[1-9][0-9]*(?![A-Za-z0-9_(])")
GUID = re.compile(r"\{[0-9A-F]{8}(-[0-9A-F]{4}){3}-[0-9A-F]{12}\}|#[0-9A-F]{6}\b")  # hex, not cells


def _strings(tree: ast.AST):
    """Every string constant of a module that is not a docstring, with its line."""
    docstrings = set()
    for node in ast.walk(tree):
        if isinstance(node, (ast.Module, ast.ClassDef, ast.FunctionDef, ast.AsyncFunctionDef)):
            body = node.body
            if body and isinstance(body[0], ast.Expr) and isinstance(body[0].value, ast.Constant):
                docstrings.add(id(body[0].value))
    for node in ast.walk(tree):
        if isinstance(node, ast.Constant) and isinstance(node.value, str) and id(node) not in docstrings:
            yield node.lineno, node.value


def _toml_strings(table: dict, prefix: str = ""):
    """(dotted key, value) of every string value in a TOML table, at any depth."""
    for key, v in table.items():
        if isinstance(v, dict):
            yield from _toml_strings(v, f"{prefix}{key}.")
        elif isinstance(v, str):
            yield f"{prefix}{key}", v


def test_the_address_finder_finds_addresses():
    """The scan below would see an address in any of its forms, and not in formula names."""
    found = [t for t in ("C4", "$C$4", "B13:D513", "=L41/10", "K7", "AM47") if ADDRESS.search(t)]
    assert len(found) == 6
    assert not [t for t in ("LOG10(2)", "ATAN2(1,1)", "D0CF11E0", "Sheet1", "x14", "_x0000_s1025",
                            "1E-12", "UTF-8") if ADDRESS.search(t)]
    assert ADDRESS.search("#C65911") and not ADDRESS.search(GUID.sub("", "#C65911"))  # a colour
    tree = ast.parse('"""Docstring C4."""\nX = "J7"\n')
    assert list(_strings(tree)) == [(2, "J7")]


def test_product_code_writes_no_address():
    """xlbuild/ asks the layout for every cell (docstrings may give examples); controls.toml
    keys its ranges by name; the VBA source has placeholders where it used to have ranges."""
    found = []
    for path in sorted((ROOT / "xlbuild").rglob("*.py")):
        for line, text in _strings(ast.parse(path.read_text(encoding="utf-8"))):
            if ADDRESS.search(GUID.sub("", text)):
                found.append(f"{path.relative_to(ROOT)}:{line}: {text!r}")
    with open(ROOT / "templates" / "controls.toml", "rb") as f:
        controls = tomllib.load(f)
    found += [f"controls.toml {key} = {v!r}" for key, v in _toml_strings(controls) if ADDRESS.search(v)]
    for bas in sorted((ROOT / "templates" / "vba").glob("*.bas")):
        for n, line in enumerate(bas.read_text(encoding="cp1252").splitlines(), 1):
            if ADDRESS.search(line) or re.search(r"\b(MassSpring|TimeState)\b|\b\d{2,}\b", line):
                found.append(f"{bas.name}:{n}: {line.strip()}")
    assert not found, "\n".join(found)


# -- a changed layout ---------------------------------------------------------------------------

def _product_copy(folder: Path, edits: list[tuple[str, str]]) -> Path:
    """xlbuild/ and templates/ copied into `folder`, layout.toml changed by `edits` (each old
    text must occur once): a product that knows nothing but its own layout file."""
    shutil.copytree(ROOT / "xlbuild", folder / "xlbuild", ignore=shutil.ignore_patterns("__pycache__"))
    shutil.copytree(ROOT / "templates", folder / "templates")
    path = folder / "templates" / "layout.toml"
    text = path.read_text(encoding="utf-8")
    for old, new in edits:
        assert text.count(old) == 1, old
        text = text.replace(old, new)
    path.write_text(text, encoding="utf-8")
    return folder


def _build(product: Path, out: Path, *args: str) -> Path:
    """Build with the copy (not the installed xlbuild): run from its folder, first on the path."""
    env = dict(os.environ, PYTHONPATH=str(product))
    code = ("import sys, xlbuild, xlbuild.cli; assert xlbuild.__file__.startswith(sys.argv[1]), "
            "xlbuild.__file__; sys.argv = sys.argv[1:]; sys.exit(xlbuild.cli.main(sys.argv[1:]))")
    run = subprocess.run([sys.executable, "-c", code, str(product), "-o", str(out), *args],
                         cwd=product, env=env, capture_output=True, text=True, timeout=120)
    assert run.returncode == 0, run.stderr
    return out


SHORT = [("rows = 501\n", "rows = 301\n")]
ENERGY_MOVED = [
    ('kinetic = "Q"\npotential = "R"\nenergy = "S"', 'kinetic = "AO"\npotential = "AP"\nenergy = "AQ"'),
    ('Q12 = "½mv²"\nR12 = "½ku²"', 'AO12 = "½mv²"\nAP12 = "½ku²"'),
    ('energy = "Q11"\ntotal = "S12"', 'energy = "AO11"\ntotal = "AQ12"'),
    ('label_left = ["B3", "I3", "I6", "K11", "K12", "Q3", "Q11"]',
     'label_left = ["B3", "I3", "I6", "K11", "K12", "Q3", "AO11"]'),
]
MACRO = "vnd.sun.star.script:VBAProject.Animation.Animate?language=Basic&location=document"
FIGURE3 = ("--m", "1.9", "--c", "0.4", "--k", "51", "--u0", "5", "--v0", "1.6")


@pytest.fixture(scope="module")
def changed(tmp_path_factory):
    """Layout name -> (its layout, {file name: (path, stored values, LibreOffice's values)})."""
    require_programs("soffice")
    out = {}
    for name, edits in (("short", SHORT), ("energy moved", ENERGY_MOVED)):
        folder = tmp_path_factory.mktemp(name.replace(" ", "_"))
        product = _product_copy(folder / "product", edits)
        files = [_build(product, folder / "default.xlsx"), _build(product, folder / "figure3.xlsm", *FIGURE3)]
        out[name] = (layout.load(product / "templates" / "layout.toml"), files)
    paths = [p for _, files in out.values() for p in files]
    recalculated = dict(zip(paths, libreoffice_batch(paths)))
    return {name: (lay, {p.name: (p, stored_values(p), recalculated[p]) for p in files})
            for name, (lay, files) in out.items()}


def test_the_copy_builds_from_its_own_layout(changed):
    """The harness: the short layout's workbook really is short (not the installed layout's)."""
    lay, files = changed["short"]
    tab = lay["mass_spring"].tables["table"]
    assert tab.rows == 301 and tab.last_row == 313
    for _, stored, _ in files.values():
        t = [row[1] for row in stored[MS.name][12:]]  # column B from row 13
        assert isinstance(t[300], float) and (len(t) < 302 or t[301] in (None, "")), t[299:303]


@pytest.mark.parametrize("name", ["short", "energy moved"])
def test_changed_layout_recalculates_with_no_error_cell(changed, name):
    lay, files = changed[name]
    for file, (_, stored, lo) in files.items():
        assert not error_cells(lo), (name, file, error_cells(lo)[:5])
        p = dict(m=1.9, c=0.4, k=51, u0=5, v0=1.6) if "figure3" in file else {}
        bad = differences_from_cache(lo, stored, {**vars(Params()), **p})
        assert not bad, (name, file, bad[:5])


@pytest.mark.parametrize("name", ["short", "energy moved"])
def test_charts_follow_the_layout(changed, name):
    tab = changed[name][0]["mass_spring"].tables["table"]
    for file, (path, _, lo) in changed[name][1].items():
        found, tables = charts(path), 0
        energy = [s["y"] for s in found["Energy"]["series"]]
        assert energy == [f"'{MS.name}'!{tab.span(c)}" for c in ("kinetic", "potential", "energy")], (
            file, energy)
        for title, chart in found.items():
            for s in chart["series"]:
                rows = {int(r) for r in re.findall(r"(?<=[A-Z])\d+", s["x"] + s["y"])}
                assert max(rows) <= tab.last_row, (title, s)
                if title != "Spring" and min(rows) == tab.first_row:  # a table series, not an axis
                    assert max(rows) == tab.last_row and s["count"] == tab.rows, (title, s)
                    tables += 1
        # time and state curves (2 each), 3 energies, the time-state curve (2), and on Numerics
        # u and energy of the exact motion and of its three methods (8)
        assert tables == 17, file
        # the energy columns hold ½mv² + ½ku² of the table's own u, v, where LibreOffice put them
        m, k = (1.9, 51) if "figure3" in file else (Params().m, Params().k)
        rows = range(tab.first_row, tab.last_row + 1)
        col = tab.columns
        u, v, total = (np.array([cell(lo[MS.name], f"{col[n]}{r}") for r in rows])
                       for n in ("u", "v", "energy"))
        np.testing.assert_allclose(total, 0.5 * m * v * v + 0.5 * k * u * u, rtol=1e-12)


def test_short_table_projection_and_macro_end_at_its_last_row(changed):
    lay, files = changed["short"]
    ts_lay = lay["time_state"]
    last = lay["mass_spring"].tables["table"].last_row
    assert last == 313
    for _, _, lo in files.values():
        rows = lo[ts_lay.name]
        x = [row[0] for row in rows[12:]]  # column x' from row 13
        assert all(isinstance(v, float) for v in x[:301]) and all(v in (None, "") for v in x[301:])
        # the projection of the last row is [t u v]·S·T of MassSpring's last row, as LibreOffice computes
        ms_rows, ms_tab = lo[lay["mass_spring"].name], lay["mass_spring"].tables["table"]
        tuv = np.array([cell(ms_rows, ms_tab.cell(c, 300)) for c in "tuv"])
        S = np.diag([cell(rows, ts_lay.cells["scale"]), 1, 1])
        T = np.array([[cell(rows, offset(ts_lay.cells["T"], i, j)) for j in range(3)] for i in range(3)])
        xyz = [cell(rows, ts_lay.tables["table"].cell(c, 300)) for c in "xyz"]
        np.testing.assert_allclose(xyz, tuv @ S @ T,
                                   rtol=1e-12, atol=1e-12 * float(np.abs(tuv @ S).max()))
    path = files["figure3.xlsm"][0]
    parser = VBA_Parser(str(path))
    source = "\n".join(code for _, _, name, code in parser.extract_macros()
                       if name.startswith("Animation"))
    parser.close()
    assert "For Line = 13 To 313" in source
    assert "513" not in source
    for span in ("F13:F313", "H13:I313", "E13:G313"):
        assert f'Range("{span}").ClearContents' in source, span


def test_short_table_macro_runs_to_its_last_row(changed, tmp_path):
    """LibreOffice runs the short .xlsm's Animate: it fills the animation columns to row 313
    with the table's own values, and the current time ends at the table's last time."""
    require_programs("soffice")
    path = changed["short"][1]["figure3.xlsm"][0]
    ms, ts = (f"{MS.name}!", f"{TS.name}!")
    refs = [ms + "B13:D313", ms + "F13:F314", ms + "H13:I313", ts + "A13:C313", ts + "E13:G313", ms + "C9"]
    script = ROOT / "tests" / "support" / "uno_run_macro.py"
    run = subprocess.run([uno_python(), str(script), str(path), MACRO, str(tmp_path / "profile"),
                          json.dumps(refs)], capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stderr[-3000:]
    got = json.loads(run.stdout.strip().splitlines()[-1])
    table = got[ms + "B13:D313"]
    assert len(table) == 301 and table[-1][0] == pytest.approx(12.0)  # 300 steps of 0.04 s
    assert got[ms + "F13:F314"] == [[row[1]] for row in table] + [[""]]  # row 314 stays empty
    assert got[ms + "H13:I313"] == [row[1:] for row in table]
    assert got[ts + "E13:G313"] == got[ts + "A13:C313"]
    assert got[ms + "C9"] == table[-1][0]
