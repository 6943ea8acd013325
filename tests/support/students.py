"""Students' workbooks made the way students make them (issues 12, 14 and 15): the exercise
with the finished workbook's formulas copied into its empty cells on MassSpring and TimeState,
and the Numerics columns written as a student writes them (NUMERICS: not the finished sheet's
formula texts; each step capped at ±1E+100 or not, as the student likes), the model student;
and each mistake of the catalogue applied to that copy. openpyxl writes them; charts are
dropped (what is graded is the cells).
"""
from __future__ import annotations

from pathlib import Path

import openpyxl
from openpyxl.worksheet.formula import ArrayFormula

from xlbuild.build import workbook
from xlbuild.core.address import offset
from xlbuild.core.layout import MASS_SPRING as MS
from xlbuild.core.layout import SHEETS
from xlbuild.core.params import Params

TS, NU = SHEETS["time_state"], SHEETS["numerics"]
TAB, NTAB = MS.tables["table"], NU.tables["table"]
FIG3 = dict(m=1.9, c=0.4, k=51, u0=5, v0=1.6)
STUDENTS = {"figure2": {}, "figure3": FIG3, "undamped c=0": dict(FIG3, c=0),
            "over-damped c=107.1": dict(c=107.1)}


def write(path: Path, sheets, macros: bool = False) -> Path:
    path.write_bytes(workbook.package(sheets, macros))
    return path


def model_student(finished: Path, ex: Path, out: Path, mistake=None, cap: bool = True) -> Path:
    """The exercise with every empty cell given the finished workbook's formula (array formulas
    as array formulas), the Numerics columns a student's own (capped at ±1E+100 or not), then
    `mistake` applied; charts dropped (openpyxl would rewrite them)."""
    fin, wb = openpyxl.load_workbook(finished), openpyxl.load_workbook(ex)
    for ws in wb.worksheets:
        if ws.title in fin.sheetnames and ws.title != NU.name:
            for row in ws.iter_rows():
                for c in row:
                    want = fin[ws.title][c.coordinate].value
                    if c.value is None and want is not None:
                        if isinstance(want, ArrayFormula):
                            want = ArrayFormula(want.ref, want.text)
                        ws[c.coordinate] = want
        ws._charts, ws._images = [], []
    if NU.name in wb.sheetnames:
        for column in NUMERICS:
            if wb[NU.name][NTAB.cell(column, 1)].value is None:
                march(wb, column, cap=cap)
    if mistake:
        mistake(wb)
    wb.save(out)
    return out


# The Numerics columns as a student writes them, {r} the row, {p} the row above: the local
# copies of m, c, k ($C$4:$C$6), Δt ($E$6) and Δt/2 ($E$8); u₊ of RK4 in the short form
# u + Δt·(v + Δt/6·(k1 + k2 + k3)), the stages with the acceleration written out.
Q = {n: NU.ref(n) for n in ("m", "c", "k", "u0", "v0", "dt", "half")}
_C = {n: NTAB.columns[n] for n in NTAB.columns}


def _a(u: str, v: str) -> str:
    return f"-({Q['c']}*{v}+{Q['k']}*{u})/{Q['m']}"


def _numerics() -> dict[str, str]:
    c, dt, h = _C, Q["dt"], Q["half"]
    u, v, k1, k2, k3 = (f"{c[n]}{{r}}" for n in ("rk4_u", "rk4_v", "rk4_k1", "rk4_k2", "rk4_k3"))
    pu, pv, q1, q2, q3, q4 = (f"{c[n]}{{p}}" for n in ("rk4_u", "rk4_v", "rk4_k1", "rk4_k2", "rk4_k3",
                                                      "rk4_k4"))
    return {
        "euler_u": f"{c['euler_u']}{{p}}+{dt}*{c['euler_v']}{{p}}",
        "euler_v": f"{c['euler_v']}{{p}}+{dt}*({_a(c['euler_u'] + '{p}', c['euler_v'] + '{p}')})",
        "euler_cromer_v": f"{c['euler_cromer_v']}{{p}}+{dt}*("
                          f"{_a(c['euler_cromer_u'] + '{p}', c['euler_cromer_v'] + '{p}')})",
        "euler_cromer_u": f"{c['euler_cromer_u']}{{p}}+{dt}*{c['euler_cromer_v']}{{r}}",
        "rk4_k1": _a(u, v),
        "rk4_k2": _a(f"({u}+{h}*{v})", f"({v}+{h}*{k1})"),
        "rk4_k3": _a(f"({u}+{h}*({v}+{h}*{k1}))", f"({v}+{h}*{k2})"),
        "rk4_k4": _a(f"({u}+{dt}*({v}+{h}*{k2}))", f"({v}+{dt}*{k3})"),
        "rk4_u": f"{pu}+{dt}*({pv}+{dt}/6*({q1}+{q2}+{q3}))",
        "rk4_v": f"{pv}+{dt}/6*({q1}+2*{q2}+2*{q3}+{q4})",
    }


NUMERICS = _numerics()
DT_ROW = int(NU.cells["dt"][1:])  # {q} in a text: Δt's row in the table's second row, one more a row
STAGES = ("rk4_k1", "rk4_k2", "rk4_k3", "rk4_k4")


def march(wb, column: str, text: str | None = None, cap: bool = True) -> None:
    """Numerics' `column` filled down as a student does: the first row u₀ or v₀ (stages: their
    formula in every row), then `text` (default NUMERICS') in every row after, wrapped in
    MIN(MAX(…,-1E+100),1E+100) with `cap`."""
    ws, text = wb[NU.name], text or NUMERICS[column]
    for i in range(NTAB.rows):
        r = NTAB.first_row + i
        if i == 0 and column not in STAGES:
            ws[NTAB.cell(column, 0)] = f"={Q['u0' if column.endswith('_u') else 'v0']}"
            continue
        body = text.format(r=r, p=r - 1, q=r - NTAB.first_row - 1 + DT_ROW)
        capped = cap and column not in STAGES
        ws[NTAB.cell(column, i)] = f"=MIN(MAX({body},-1E+100),1E+100)" if capped else f"={body}"


def rows(wb, sheet: str, column: str, edit) -> None:
    """Give every row of MassSpring's table column `column` the formula edit(i, text)."""
    ws = wb[sheet]
    for i in range(TAB.rows):
        ref = TAB.cell(column, i)
        ws[ref] = edit(i, ws[ref].value)


def _u(edit):
    return lambda wb: rows(wb, MS.name, "u", edit)


def _euler_drifting(wb) -> None:
    """Euler's u and v with Δt's cell written E6, not $E$6: on fill-down it reads E7, E8, …"""
    for n in ("euler_u", "euler_v"):
        march(wb, n, NUMERICS[n].replace(Q["dt"], NU.cells["dt"][0] + "{q}"))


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
    "euler: the acceleration's sign lost": (
        lambda wb: march(wb, "euler_v", NUMERICS["euler_v"].replace(f"+{Q['dt']}*(-(", f"+{Q['dt']}*((")),
        "EULER"),
    "euler: Δt without $, drifting on fill-down": (_euler_drifting, "EULER"),
    "euler-cromer: u from the v of the row above (plain Euler)": (
        lambda wb: march(wb, "euler_cromer_u", NUMERICS["euler_cromer_u"].replace(
            f"{_C['euler_cromer_v']}{{r}}", f"{_C['euler_cromer_v']}{{p}}")), "EULER_CROMER"),
    "rk4: Δt in k2 where Δt/2 belongs": (
        lambda wb: march(wb, "rk4_k2", NUMERICS["rk4_k2"].replace(Q["half"], Q["dt"])), "RK4"),
    "T: MMULT in the wrong order": (
        lambda wb: wb[TS.name].__setitem__(TS.cells["T"], ArrayFormula(
            f"{TS.cells['T']}:{offset(TS.cells['T'], 2, 2)}", "=MMULT(MMULT({},{}),{})".format(
                *(f"{TS.cells[n]}:{offset(TS.cells[n], 2, 2)}" for n in ("Rt", "Ru", "Rv"))))),
        "ROTATION"),
}
