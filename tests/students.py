"""Students' workbooks made the way students make them (issues 12 and 14): the exercise with
the finished workbook's formulas copied into its empty cells (the model student), and each
mistake of the catalogue applied to that copy. openpyxl writes them; charts are dropped (what
is graded is the cells).
"""
from __future__ import annotations

from pathlib import Path

import openpyxl
from openpyxl.worksheet.formula import ArrayFormula

from xlbuild import workbook
from xlbuild.address import offset
from xlbuild.layout import MASS_SPRING as MS
from xlbuild.layout import SHEETS
from xlbuild.params import Params

TS = SHEETS["time_state"]
TAB = MS.tables["table"]
FIG3 = dict(m=1.9, c=0.4, k=51, u0=5, v0=1.6)
STUDENTS = {"figure2": {}, "figure3": FIG3, "undamped c=0": dict(FIG3, c=0),
            "over-damped c=107.1": dict(c=107.1)}


def write(path: Path, sheets, macros: bool = False) -> Path:
    path.write_bytes(workbook.package(sheets, macros))
    return path


def model_student(finished: Path, ex: Path, out: Path, mistake=None) -> Path:
    """The exercise with every empty cell given the finished workbook's formula (array formulas
    as array formulas), then `mistake` applied; charts dropped (openpyxl would rewrite them)."""
    fin, wb = openpyxl.load_workbook(finished), openpyxl.load_workbook(ex)
    for ws in wb.worksheets:
        if ws.title in fin.sheetnames:
            for row in ws.iter_rows():
                for c in row:
                    want = fin[ws.title][c.coordinate].value
                    if c.value is None and want is not None:
                        if isinstance(want, ArrayFormula):
                            want = ArrayFormula(want.ref, want.text)
                        ws[c.coordinate] = want
        ws._charts, ws._images = [], []
    if mistake:
        mistake(wb)
    wb.save(out)
    return out


def rows(wb, sheet: str, column: str, edit) -> None:
    """Give every row of MassSpring's table column `column` the formula edit(i, text)."""
    ws = wb[sheet]
    for i in range(TAB.rows):
        ref = TAB.cell(column, i)
        ws[ref] = edit(i, ws[ref].value)


def _u(edit):
    return lambda wb: rows(wb, MS.name, "u", edit)


A = {n: MS.ref(n) for n in ("u0", "v0", "omega", "alpha", "m", "k")}
SIN_TERM = f"+({A['u0']}*{A['alpha']}+{A['v0']})/{A['omega']}*SIN("
# each mistake of the catalogue (issue 12), the check it must turn to 0
MISTAKES = {
    "u: u0 without $, drifting on fill-down": (
        _u(lambda i, f: f.replace(A["u0"], offset(MS.cells["u0"], i, 0))), "U"),
    "u: e^(+αt), a sign error in the exponent": (
        _u(lambda i, f: f.replace(f"EXP(-{A['alpha']}*", f"EXP({A['alpha']}*")), "U"),
    "u: the sin term's coefficient missing": (_u(lambda i, f: f.replace(SIN_TERM, "+SIN(")), "U"),
    "u: the sin term's coefficient not divided by ω": (
        _u(lambda i, f: f.replace(SIN_TERM, SIN_TERM.replace(f"/{A['omega']}", ""))), "U"),
    "ω taken as √(k/m)": (
        lambda wb: wb[MS.name].__setitem__(MS.cells["omega"], f"=SQRT({A['k']}/{A['m']})"), "OMEGA_ALPHA"),
    "rotation: degrees passed to COS and SIN": (
        lambda wb: [wb[TS.name].__setitem__(offset(TS.cells["Rv"], i, j), wb[TS.name][offset(
            TS.cells["Rv"], i, j)].value.replace(f"RADIANS({TS.ref('theta_v')})", TS.ref("theta_v")))
            for i in range(2) for j in range(2)], "ROTATION"),
    "v: u shifted by a row": (
        lambda wb: rows(wb, MS.name, "v", lambda i, f: f"={TAB.cell('u', i + 1)}"), "V"),
    "t: typed as numbers": (
        lambda wb: rows(wb, MS.name, "t", lambda i, f: round(i * Params().dt, 10)), "TIME"),
    "spring: a vertex one row off": (
        lambda wb: wb[MS.name].__setitem__(MS.tables["vertices"].cell("y", 7), "={}+{}".format(
            MS.tables["vertices"].cell("y", 5), MS.ref("Sy"))), "SPRING"),
    "T: MMULT in the wrong order": (
        lambda wb: wb[TS.name].__setitem__(TS.cells["T"], ArrayFormula(
            f"{TS.cells['T']}:{offset(TS.cells['T'], 2, 2)}", "=MMULT(MMULT({},{}),{})".format(
                *(f"{TS.cells[n]}:{offset(TS.cells[n], 2, 2)}" for n in ("Rt", "Ru", "Rv"))))),
        "ROTATION"),
}
