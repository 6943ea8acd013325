"""Sheet 3, Numerics (beyond the paper): the equation of motion m·u″ + c·u′ + k·u = 0
marched row by row by explicit Euler, Euler–Cromer and classical RK4, beside MassSpring's exact
u, each with its error and its energy, and the Δt scroll bar that sets Δt for every sheet.

Each formula does the operations of xlbuild.model's step in the same order, so its cached value
is the model's to the bit. Each step is kept within ±1E+100 (model.CAP), so a method that grows
never overflows to #NUM!: it reaches the cap, and the summary and the note say "unstable at
this Δt". No cell holds an error for any input.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...core import model
from ...core.address import absolute
from ...core.layout import MASS_SPRING as MS
from ...core.layout import SHEETS
from ...core.params import Params
from .. import sliders
from . import Cell, Sheet, col_index
from .mass_spring import MassSpringSheet

L = SHEETS["numerics"]
NAME = L.name
METHODS = ("euler", "euler_cromer", "rk4")
STAGES = ("rk4_k1", "rk4_k2", "rk4_k3", "rk4_k4")
CAP = f"{model.CAP:.0E}"  # 1E+100, as Excel shows it (and `formulas` parses it)
# what an exercise may leave empty: each method's u and v, RK4's stages
EMPTIABLE = frozenset(f"table.{name}_{x}" for name in METHODS for x in ("u", "v")) | {
    f"table.{s}" for s in STAGES}
MOTION = 1e-300  # a first energy below this is "no motion": ½mv² + ½ku² of u₀ = 1e-200 is 1e-400,
# 0 in double but not in Gnumeric's extended precision, where F13 > 0 would divide
GROWN = 1e200  # an energy drift beyond this is "unstable" too: from a tiny start the quotient
# of two capped-range energies could overflow


@dataclass(kw_only=True)
class NumericsSheet(Sheet):
    """Sheet 3 as built: each method's table as the sheet computes it (model.March), the exact
    u and energy it is compared with, and the summary's values."""

    params: Params
    marches: dict[str, model.March]  # by method ("euler", "euler_cromer", "rk4"), as held
    t: np.ndarray  # MassSpring's t as its cells hold it (0 where the exercise left it empty)
    exact: np.ndarray  # MassSpring's u as its cells hold it
    exact_energy: np.ndarray
    finished: dict[str, model.March]  # the methods and the exact energy of the finished workbook:
    finished_energy: np.ndarray  # the charts' axes, so a student's filled-in curves appear on them
    t_end: float
    max_error: dict[str, float | str]
    drift: dict[str, float | str]
    unstable: bool
    axes: object = None  # charts.Axes: sheet 1's, set by workbook.build


def build(p: Params, mass_spring: MassSpringSheet, empty: frozenset[str] = frozenset()) -> NumericsSheet:
    """All cells of Numerics for parameters `p` (as MassSpring holds them), given the built
    MassSpring sheet. `empty` names the table columns the exercise leaves for the student
    ('table.euler_u'); what reads them is cached as it computes with them empty (as 0)."""
    unknown = empty - EMPTIABLE
    if unknown:
        raise ValueError(f"Numerics cannot leave {sorted(unknown)} empty")
    sh = Sheet(NAME, mass_spring.texts)
    tab = L.tables["table"]
    assert tab.rows == MS.tables["table"].rows, "layout.toml: Numerics' table must span MassSpring's rows"
    _inputs(sh, p)
    held = mass_spring.held
    rows = tab.rows
    finished = {"euler": model.euler(p.m, p.c, p.k, p.u0, p.v0, p.dt, rows),
                "euler_cromer": model.euler_cromer(p.m, p.c, p.k, p.u0, p.v0, p.dt, rows),
                "rk4": model.rk4(p.m, p.c, p.k, p.u0, p.v0, p.dt, rows)}
    marches = {name: _held(march, name, p, empty) for name, march in finished.items()}
    exact_energy = mass_spring.energy.total
    _table(sh, held.t, held.u, marches, empty)
    max_error, drift = _summary(sh, held.u, marches)
    unstable = any(m.capped for m in marches.values())
    sh.scientific.extend(tab.span(n) for n in tab.columns if _style(n) == "numerics")
    note = sh.texts["numerics"]["unstable"]
    sh.put(L.cells["unstable"], _unstable_formula(note), note if unstable else "", "warning")
    for name, column in L.constants["names"].items():
        first, last = tab.cell(column, 0), tab.cell(column, rows - 1)
        sh.defined_names[name] = f"{NAME}!{absolute(first)}:{absolute(last)}"
    u, v = mass_spring.u, mass_spring.v  # the finished table's
    return sh.result(NumericsSheet, params=p, marches=marches, t=held.t, exact=held.u,
                     exact_energy=exact_energy, finished=finished,
                     finished_energy=0.5 * p.m * v * v + 0.5 * p.k * u * u,
                     t_end=float(mass_spring.t[-1]), max_error=max_error, drift=drift,
                     unstable=unstable)


def _inputs(sh: Sheet, p: Params) -> None:
    """The title, the notes, the labels, MassSpring's inputs copied (local cells the formulas
    read), ω₀·Δt and Δt/2, and the Δt scroll bar with its helper block."""
    c = L.cells
    words = sh.texts["numerics"]
    sh.put(c["note"], words["note"], style="text")
    sh.put(c["order_note"], words["order"], style="text")
    sh.put_labels("numerics", L)
    for name in ("m", "c", "k", "u0", "v0", "dt"):
        sh.put(c[name], f"={MS.qualified(name)}", getattr(p, name), "input" if name == "dt" else "derived")
    sh.put(c["omega_dt"], f"={MS.qualified('omega0')}*{L.ref('dt')}", float(model.omega0(p.m, p.k)) * p.dt,
           "derived")
    sh.put(c["half"], f"={L.ref('dt')}/2", p.dt / 2, "derived")
    sliders.put(sh, "numerics", {"dt": p.dt})


def _held(march: model.March, name: str, p: Params, empty: frozenset[str]) -> model.March:
    """The method's table as its cells hold it: the student's empty columns read as 0, and the
    energy and RK4's stages computed from what is held."""
    u = np.zeros_like(march.u) if f"table.{name}_u" in empty else march.u
    v = np.zeros_like(march.v) if f"table.{name}_v" in empty else march.v
    if u is march.u and v is march.v:
        return march
    return model.March(u, v, 0.5 * p.m * v * v + 0.5 * p.k * u * u,
                       _stages(p, u, v) if march.stages else ())


def cap(expression: str) -> str:
    """A step kept within ±1E+100, as model.capped keeps it."""
    return f"MAX(-{CAP},MIN({CAP},{expression}))"


def _acceleration(u: str, v: str) -> str:
    """a = −(c·v + k·u)/m (eq. 4 solved for u″), over local cells or expressions."""
    m, c, k = (L.ref(n) for n in ("m", "c", "k"))
    return f"-({c}*{v}+{k}*{u})/{m}"


def _formulas() -> dict[str, str]:
    """One formula text per column, {r} for the row and {p} for the row above: each method's
    step as model's does it, operation for operation."""
    col = L.tables["table"].columns
    dt, h = L.ref("dt"), L.ref("half")

    def at(name: str, row: str) -> str:
        return f"{col[name]}{{{row}}}"

    out = {"t": f"={MS.name}!{MS.tables['table'].columns['t']}{{r}}",
           "exact": f"={MS.name}!{MS.tables['table'].columns['u']}{{r}}"}
    eu, ev = at("euler_u", "p"), at("euler_v", "p")
    out["euler_u"] = f"={cap(f'{eu}+{dt}*{ev}')}"
    out["euler_v"] = f"={cap(f'{ev}+{dt}*({_acceleration(eu, ev)})')}"
    cu, cv = at("euler_cromer_u", "p"), at("euler_cromer_v", "p")
    out["euler_cromer_v"] = f"={cap(f'{cv}+{dt}*({_acceleration(cu, cv)})')}"
    out["euler_cromer_u"] = f"={cap(f'{cu}+{dt}*' + at('euler_cromer_v', 'r'))}"
    u, v = at("rk4_u", "r"), at("rk4_v", "r")
    k1, k2, k3 = at("rk4_k1", "r"), at("rk4_k2", "r"), at("rk4_k3", "r")
    out["rk4_k1"] = f"={_acceleration(u, v)}"
    out["rk4_k2"] = f"={_acceleration(f'({u}+{h}*{v})', f'({v}+{h}*{k1})')}"
    out["rk4_k3"] = f"={_acceleration(f'({u}+{h}*({v}+{h}*{k1}))', f'({v}+{h}*{k2})')}"
    out["rk4_k4"] = f"={_acceleration(f'({u}+{dt}*({v}+{h}*{k2}))', f'({v}+{dt}*{k3})')}"
    pu, pv = at("rk4_u", "p"), at("rk4_v", "p")
    q1, q2, q3, q4 = (at(s, "p") for s in STAGES)
    out["rk4_u"] = f"={cap(f'{pu}+{dt}/6*({pv}+2*({pv}+{h}*{q1})+2*({pv}+{h}*{q2})+({pv}+{dt}*{q3}))')}"
    out["rk4_v"] = f"={cap(f'{pv}+{dt}/6*({q1}+2*{q2}+2*{q3}+{q4})')}"
    m, k = L.ref("m"), L.ref("k")
    exact = at("exact", "r")
    for name in METHODS:
        mu, mv = at(f"{name}_u", "r"), at(f"{name}_v", "r")
        out[f"{name}_error"] = f"={mu}-{exact}"
        # v*v, not v^2: LibreOffice's ^ is #NUM! when the square underflows (as on MassSpring)
        out[f"{name}_energy"] = f"=0.5*{m}*{mv}*{mv}+0.5*{k}*{mu}*{mu}"
    return out


def _table(sh: Sheet, t: np.ndarray, exact: np.ndarray, marches: dict[str, model.March],
           empty: frozenset[str]) -> None:
    """The rows: t and the exact u copied from MassSpring, then each method's columns; a
    method's first row is u₀ and v₀ (RK4's stages are computed in every row); a column the
    exercise leaves empty is written as empty to-do cells."""
    tab = L.tables["table"]
    text = _formulas()
    values: dict[str, np.ndarray] = {"t": t, "exact": exact}
    for name, march in marches.items():
        values[f"{name}_u"], values[f"{name}_v"] = march.u, march.v
        values[f"{name}_error"] = march.u - exact
        values[f"{name}_energy"] = march.energy
    values.update(zip(STAGES, marches["rk4"].stages))
    sh.column_widths.update(_widths(values, sh))
    first = {f"{name}_{x}": L.ref(f"{x}0") for name in METHODS for x in ("u", "v")}
    index = {n: col_index(c) for n, c in tab.columns.items()}
    cells = sh.cells
    for i in range(tab.rows):
        r = tab.first_row + i
        for name, tpl in text.items():
            col = index[name]
            if f"table.{name}" in empty:
                cells.append(Cell(r - 1, col, None, None, "todo"))
                continue
            value = float(values[name][i])
            if i == 0 and name in first:
                cells.append(Cell(r - 1, col, f"={first[name]}", value, _style(name)))
            else:
                cells.append(Cell(r - 1, col, tpl.format(r=r, p=r - 1), value, _style(name)))


def _style(name: str) -> str:
    """t as on MassSpring; errors and energies in scientific notation, the rest 0.000."""
    if name == "t":
        return "table"
    return "numerics_small" if name.endswith(("_error", "_energy")) else "numerics"


WIDEST = 14  # characters: beyond ±1e6 the cells turn scientific (workbook.SCIENTIFIC)


def _widths(values: dict[str, np.ndarray], sh: Sheet) -> dict[str, float]:
    """Each column wide enough for its largest number in its format (up to WIDEST) and for its
    header as `sh` holds it."""
    out = {}
    header = L.tables["table"].header_row
    for name, col in L.tables["table"].columns.items():
        x = np.asarray(values[name], dtype=float)
        x = x[np.isfinite(x)]
        big = float(np.max(np.abs(x))) if x.size else 0.0
        digits = 9 if _style(name) == "numerics_small" or big >= 1e6 else len(f"{-big:.3f}")
        out[col] = min(WIDEST, max(digits, len(sh.content(f"{col}{header}") or "")) + 2)
    return out


def _stages(p: Params, u: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, ...]:
    """RK4's stages from u and v as the cells hold them (the student's empty columns as 0),
    in the formulas' order."""
    m, c, k, dt = p.m, p.c, p.k, p.dt
    h = dt / 2

    def a(u_, v_):
        return -(c * v_ + k * u_) / m

    with np.errstate(all="ignore"):
        k1 = a(u, v)
        k2 = a(u + h * v, v + h * k1)
        k3 = a(u + h * (v + h * k1), v + h * k2)
        k4 = a(u + dt * (v + h * k2), v + dt * k3)
    return k1, k2, k3, k4


def _reached_cap(name: str) -> str:
    """The two tests, for an OR(…), of whether a method's u or v reached ±1E+100 somewhere in
    the table (its u and v columns side by side)."""
    tab = L.tables["table"]
    both = f"{tab.cell(f'{name}_u', 0)}:{tab.cell(f'{name}_v', tab.rows - 1)}"
    return f"MAX({both})>={CAP},MIN({both})<=-{CAP}"


def _summary(sh: Sheet, exact: np.ndarray, marches: dict[str, model.March]):
    """Each method's largest |error| over the table and its energy drift (the last row's energy
    over the first's): "unstable" when the method reached the cap (or its energy grew
    1E+200-fold: the quotient could overflow), "no motion" when the first row's energy is 0
    (below MOTION)."""
    tab = L.tables["table"]
    unstable, none = sh.texts["numerics"]["stopped"], sh.texts["numerics"]["no_motion"]
    max_error, drift = {}, {}
    for name, march in marches.items():
        span = tab.span(f"{name}_error")
        e = march.u - exact
        value = unstable if march.capped else float(max(np.max(e), -np.min(e)))
        sh.put(L.cells[f"max_error_{name}"],
               f'=IF(OR({_reached_cap(name)}),"{unstable}",MAX(MAX({span}),-MIN({span})))', value,
               "numerics_small")
        first_e, last_e = tab.cell(f"{name}_energy", 0), tab.cell(f"{name}_energy", tab.rows - 1)
        e0, e1 = float(march.energy[0]), float(march.energy[-1])
        if not e0 > MOTION:
            d = none
        elif march.capped or e1 > GROWN * e0:
            d = unstable
        else:
            d = e1 / e0
        sh.put(L.cells[f"drift_{name}"],
               f'=IF({first_e}>{MOTION:.0E},IF(OR({_reached_cap(name)},{last_e}>{GROWN:.0E}*{first_e}),'
               f'"{unstable}",{last_e}/{first_e}),"{none}")', d, "numerics_small")
        max_error[name], drift[name] = value, d
    return max_error, drift


def _unstable_formula(note: str) -> str:
    """The `note`, shown while any method's u or v reached the cap."""
    return f'=IF(OR({",".join(_reached_cap(n) for n in METHODS)}),"{note}","")'
