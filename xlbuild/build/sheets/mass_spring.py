"""The paper's sheet 1, MassSpring: parameters, ω and α, the t/u(t)/v(t) table, the animation
columns and the spring's geometry, each formula with the value the model computes for it.

The formulas are the lesson: they are written as a student would type them, with the paper's
eq. 13 verbatim as the under-damped branch and the other regimes branching on c² − 4mk (R4).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from ...core import model
from ...core.layout import MASS_SPRING as L
from ...core.layout import SHEETS, absolute
from ...core.params import Params
from ...core.texts import EN, Texts
from .. import sliders
from . import Cell, Sheet, col_index

NA = "#N/A"  # the cached value of NA(): charts leave the point out


@dataclass(frozen=True)
class Energy:
    """½mv², ½ku² and their total at every row (the beyond-the-paper columns Q:S)."""

    kinetic: np.ndarray
    potential: np.ndarray
    total: np.ndarray


@dataclass(frozen=True)
class Held:
    """The table's t, u, v as its cells hold them; an empty (to-do) cell counts as 0, as a
    formula that refers to it reads it."""

    t: np.ndarray
    u: np.ndarray
    v: np.ndarray


@dataclass(kw_only=True)
class MassSpringSheet(Sheet):
    """Sheet 1 as built: its cells, and what the charts, TimeState and the CLI read of it."""

    params: Params  # the values the sheet holds (a scroll bar's, to its last bit)
    warning: str | None  # the Δt warning the sheet shows, if any, in its language
    t: np.ndarray  # the table, as the sheet computes it
    u: np.ndarray
    v: np.ndarray
    energy: Energy
    now: float  # the current time (C9) and the animation flag (F9)
    flag: int
    spring: model.Spring  # the spring at the current time
    held: Held  # t, u, v as the cells hold them: the model's, or 0 where the exercise left them empty
    axes: object = None  # charts.Axes, fixed by workbook.build; None: from the parameters


def _branches(t: str, velocity: bool) -> str:
    """u(t), or v(t) = u'(t) with `velocity`, in every regime; `t` is the row's time cell ('B13').

    Under-damped: eq. 13 verbatim. Critical: its limit ω → 0. Over-damped: eq. 13 with cos →
    cosh, sin → sinh and ω → β while βt < 1, where the two exponentials would cancel; beyond,
    the exponentials e^(λ1 t), e^(λ2 t), where cosh and sinh would overflow.
    """
    m, k, u0, v0 = (L.ref(n) for n in ("m", "k", "u0", "v0"))
    w, a, d, b, l1, l2 = (L.ref(n) for n in ("omega", "alpha", "disc", "beta", "lambda1", "lambda2"))
    if velocity:  # v0·cos − (k/m·u0 + α·v0)/ω·sin, and the same with cosh, sinh
        first, second, sign = v0, f"({k}/{m}*{u0}+{a}*{v0})", "-"
        critical = f"({v0}-({u0}*{a}+{v0})*{a}*{t})*EXP(-{a}*{t})"
    else:  # u0·cos + (u0·α + v0)/ω·sin (eq. 13)
        first, second, sign = u0, f"({u0}*{a}+{v0})", "+"
        critical = f"({u0}+({u0}*{a}+{v0})*{t})*EXP(-{a}*{t})"
    under = f"({first}*COS({w}*{t}){sign}{second}/{w}*SIN({w}*{t}))*EXP(-{a}*{t})"
    hyperbolic = f"({first}*COSH({b}*{t}){sign}{second}/{b}*SINH({b}*{t}))*EXP(-{a}*{t})"
    exponential = (f"{first}*(EXP({l1}*{t})+EXP({l2}*{t}))/2"
                   f"{sign}{second}*(EXP({l1}*{t})-EXP({l2}*{t}))/(2*{b})")
    over = f"IF({b}*{t}<{model.HYPERBOLIC_LIMIT:g},{hyperbolic},{exponential})"
    return f"=IF({d}<0,{under},IF({d}=0,{critical},{over}))"


def _u_formula(t: str) -> str:
    """u(t) in every regime; `t` is the time cell of the row, e.g. 'B13'."""
    return _branches(t, velocity=False)


def _v_formula(t: str) -> str:
    """v(t) = u'(t), the same branches differentiated."""
    return _branches(t, velocity=True)


def _warning_formula(last_t: str, words) -> str:
    """The live Δt warning: the tests of model.sampling_problem as one formula, its texts the
    [warning] `words` of the workbook's language."""
    c = L.ref
    T, dt, tau = c("period"), c("dt"), f"-1/{c('lambda1')}"
    coarse, short = f'"{words["coarse"]}"', f'"{words["short"]}"'
    under = (f"IF({T}<{model.ROWS_PER_PERIOD}*{dt},{coarse},"
             f"IF(AND({last_t}<{T}/{model.TABLE_FRACTION},{last_t}*{c('c')}<{model.DECAYED}*2*{c('m')}),"
             f'{short},""))')
    decaying = (f"IF({tau}<{model.ROWS_PER_DECAY}*{dt},{coarse},"
                f'IF({last_t}<{tau}/{model.TABLE_FRACTION},{short},""))')
    disc = c("disc")
    return f'=IF({last_t}=0,"",IF({disc}<0,{under},{decaying}))'  # 0: the exercise's empty t


def current_row(time: float, dt: float, rows: int) -> int:
    """Index of the table row nearest the current time, kept inside the table.

    Mirrors INDEX(…, MAX(1, MIN(rows, ROUND(time/Δt, 0) + 1))); ROUND rounds halves away from 0.
    """
    x = time / dt
    r = math.floor(abs(x) + 0.5) * (1 if x >= 0 else -1)
    return max(1, min(rows, r + 1)) - 1


def build(p: Params, empty: frozenset[str] = frozenset(), time_row: int | None = None,
          texts: Texts = EN) -> MassSpringSheet:
    """All cells of MassSpring for parameters `p`, block by block as a student reads them, with
    the t scroll bar at row `time_row` of the table (by default its last: the whole curve).

    `empty` names what the exercise leaves for the student: cells ('omega'), table columns
    ('table.u') and vertex columns ('vertices.x'). Those cells are written empty, marked to do,
    and every formula that reads them is cached as it computes with them empty (as 0). Its
    words are in `texts`' language."""
    unknown = empty - EMPTIABLE
    if unknown:
        raise ValueError(f"MassSpring cannot leave {sorted(unknown)} empty")
    if {"omega", "alpha"} & empty and not {"table.u", "table.v"} <= empty:
        raise ValueError("u(t) and v(t) divide by ω: they are left empty with ω and α")
    sh = Sheet(L.name, texts)
    tab = L.tables["table"]
    bars, p = _inputs(sh, p, tab.rows - 1 if time_row is None else time_row)
    _derived(sh, p, empty)
    t = model.times(p.dt, tab.rows)
    u, v = model.motion(p.m, p.c, p.k, p.u0, p.v0, t)
    held_t, held_u, held_v = t, u, v
    if "table.t" in empty:  # every row's u and v computed at t = 0
        held_t = np.zeros(tab.rows)
        held_u, held_v = model.motion(p.m, p.c, p.k, p.u0, p.v0, held_t)
    held = Held(held_t, np.zeros(tab.rows) if "table.u" in empty else held_u,
                np.zeros(tab.rows) if "table.v" in empty else held_v)
    now, flag, warning = _current_time(sh, p, bars["time"], held.t)
    energy = _table(sh, held, p, now, flag, empty)
    spring = _spring(sh, p, held.u, now, empty)
    _column_widths(sh, t, u, v, energy)
    return sh.result(MassSpringSheet, params=p, warning=warning, t=t, u=u, v=v, energy=energy,
                     now=now, flag=flag, spring=spring, held=held)


# what an exercise may leave empty: ω and α, the table's formula columns, the spring's geometry
EMPTIABLE = frozenset({"omega", "alpha", "Ls", "Sy", "theta", "Sx", "vertices.x", "vertices.y"} |
                      {f"table.{n}" for n in ("t", "u", "v", "anim_u", "anim_state_u", "anim_state_v")})


def _inputs(sh: Sheet, p: Params, time_row: int) -> tuple[dict[str, sliders.Slider], Params]:
    """The note, the scroll bars with their helper block, the labels, and the parameter cells
    (scroll-bar formulas such as C4 = L41/10; Δt a plain value). Returns the bars and the
    parameters as the sheet holds them (a bar's value, to its last bit)."""
    c = L.cells
    sh.put(c["note"], sh.texts["mass_spring"]["note"], style="text")
    bars = sliders.put(sh, "mass_spring", {**vars(p), "time": time_row})
    p = replace(p, **{k: b.value() for k, b in bars.items() if not b.rows})
    # Δt's bar is on Numerics (one Δt for the whole workbook): J7 scales its position there
    dt_bar = next((b for b in sliders.plan("numerics", {"dt": p.dt}) if b.holds), None)
    if dt_bar:
        p = replace(p, dt=dt_bar.value())
    sh.put_labels("mass_spring", L)
    for name in ("m", "c", "k", "u0", "v0", "dt"):
        if name in bars:
            sh.put(c[name], bars[name].formula(), getattr(p, name), "input")
        elif name == "dt" and dt_bar:
            sh.put(c[name], dt_bar.formula(sheet=SHEETS["numerics"].name), p.dt, "input")
        else:
            sh.put(c[name], getattr(p, name), style="input")
    return bars, p


def _derived(sh: Sheet, p: Params, empty: frozenset[str]) -> None:
    """ω and α (C7, E7), and beyond the paper the block that branches every formula: c² − 4mk,
    ω₀, ζ, the period, the regime, β, λ₁ and λ₂."""
    c = L.cells
    m_, c_, k_ = (c[n] for n in ("m", "c", "k"))
    d = model.discriminant(p.m, p.c, p.k)
    if "omega" in empty:
        sh.put(c["omega"], None, style="todo")
    else:
        sh.put(c["omega"], f"=IF({c['disc']}<0,SQRT(4*{m_}*{k_}-{c_}*{c_})/(2*{m_}),0)",
               model.omega(p.m, p.c, p.k), "omega")
    if "alpha" in empty:
        sh.put(c["alpha"], None, style="todo")
    else:
        sh.put(c["alpha"], f"={c_}/(2*{m_})", model.alpha(p.m, p.c), "alpha")
    band = f"{model.CRITICAL_BAND:.0E}"  # round-off: every program on the same side of 0
    sh.put(c["disc"], f"=IF(ABS({c_}*{c_}-4*{m_}*{k_})<={band}*4*{m_}*{k_},0,{c_}*{c_}-4*{m_}*{k_})",
           d, "derived")
    sh.put(c["omega0"], f"=SQRT({k_}/{m_})", model.omega0(p.m, p.k), "derived")
    sh.put(c["zeta"], f"={c_}/(2*SQRT({m_}*{k_}))", model.zeta(p.m, p.c, p.k), "derived")
    period = model.period(p.m, p.c, p.k)
    # period, λ₁, λ₂ and the Δt warning from c² − 4mk, not from ω and α (C7, E7): in the
    # exercise those cells are the student's, empty at first, and nothing else may turn #DIV/0!
    none, complex_ = sh.texts["derived"]["none"], sh.texts["derived"]["complex"]
    regimes = sh.texts["regime"]
    sh.put(c["period"], f'=IF({c["disc"]}<0,4*PI()*{m_}/SQRT(-{c["disc"]}),"{none}")',
           none if period is None else period, "derived")
    sh.put(c["regime"],
           f'=IF({c["disc"]}<0,"{regimes["under"]}",IF({c["disc"]}=0,"{regimes["critical"]}",'
           f'"{regimes["over"]}"))', sh.texts.regime(model.regime(p.m, p.c, p.k)), "text")
    sh.put(c["beta"], f"=SQRT(MAX({c['disc']},0))/(2*{m_})", model.beta(p.m, p.c, p.k), "derived")
    l1, l2 = model.roots(p.m, p.c, p.k) if d >= 0 else (complex_, complex_)
    sh.put(c["lambda1"], f'=IF({c["disc"]}<0,"{complex_}",-2*{k_}/({c_}+2*{m_}*{c["beta"]}))',
           l1, "derived")
    sh.put(c["lambda2"], f'=IF({c["disc"]}<0,"{complex_}",-({c_}+2*{m_}*{c["beta"]})/(2*{m_}))',
           l2, "derived")


def _current_time(sh: Sheet, p: Params, bar: sliders.Slider, t: np.ndarray):
    """The current time (the t row's scroll bar; by default the last row), the animation flag,
    and beside Δt the live warning when Δt cannot show the motion. Returns the three values."""
    c, tab = L.cells, L.tables["table"]
    last = tab.cell("t", tab.rows - 1)
    now = t[int(bar.position)]
    sh.put(c["time"], bar.formula(tab.span("t")), now, "time")
    flag = 1 if now < t[-1] else 0
    sh.put(c["flag"], f"=IF({c['time']}<{last},1,0)", flag, "flag")
    key = model.sampling_problem(p.m, p.c, p.k, p.dt, float(t[-1]))
    warning = sh.texts.warning(key) if key else None
    sh.put(c["dt_warning"], _warning_formula(absolute(last), sh.texts["warning"]), warning or "", "warning")
    return now, flag, warning


def _table(sh: Sheet, held: Held, p: Params, now: float, flag: int, empty: frozenset[str]) -> Energy:
    """The rows t, u(t), v(t), the animated copies (#N/A beyond the current time or while the
    flag is 0) and the energies: one formula text per column, filled down; a column the
    exercise leaves empty is written as empty to-do cells."""
    tab = L.tables["table"]
    t, u, v = held.t, held.u, held.v
    tref, fref, dtref = L.ref("time"), L.ref("flag"), L.ref("dt")
    show = t <= now if flag == 1 else np.zeros(tab.rows, dtype=bool)
    # one formula text per column, with {r} for the row (and {p} for the row above)
    cols = dict(tab.columns)
    tcol, ucol, vcol = cols["t"], cols["u"], cols["v"]
    cond = f"AND({fref}=1,{tcol}{{r}}<={tref})"
    text = {
        "t": f"={tcol}{{p}}+{dtref}",
        "u": _u_formula(f"{tcol}{{r}}"),
        "v": _v_formula(f"{tcol}{{r}}"),
        "anim_u": f"=IF({cond},{ucol}{{r}},NA())",
        "anim_state_u": f"=IF({cond},{ucol}{{r}},NA())",
        "anim_state_v": f"=IF({cond},{vcol}{{r}},NA())",
        # v*v, not v^2: LibreOffice's ^ is #NUM! when the square underflows (|v| < 1.5e-154)
        "kinetic": f"=0.5*{L.ref('m')}*{vcol}{{r}}*{vcol}{{r}}",
        "potential": f"=0.5*{L.ref('k')}*{ucol}{{r}}*{ucol}{{r}}",
        "energy": f"={cols['kinetic']}{{r}}+{cols['potential']}{{r}}",
    }
    ek, ep = 0.5 * p.m * v * v, 0.5 * p.k * u * u
    energy = ek + ep
    index = {n: col_index(c) for n, c in cols.items()}
    cells = sh.cells
    for i in range(tab.rows):
        r = tab.first_row + i
        row = r - 1
        shown = bool(show[i])
        values = {"t": t[i], "u": u[i], "v": v[i], "anim_u": u[i] if shown else NA,
                  "anim_state_u": u[i] if shown else NA, "anim_state_v": v[i] if shown else NA,
                  "kinetic": ek[i], "potential": ep[i], "energy": energy[i]}
        for name, tpl in text.items():
            if f"table.{name}" in empty:
                cells.append(Cell(row, index[name], None, None, "todo"))
                continue
            if name == "t" and i == 0:
                cells.append(Cell(row, index["t"], 0.0, None, "table"))
                continue
            cells.append(Cell(row, index[name], tpl.format(r=r, p=r - 1), values[name], "table"))
    sh.na_ranges.extend(tab.span(n) for n in ("anim_u", "anim_state_u", "anim_state_v"))
    return Energy(ek, ep, energy)


def _spring(sh: Sheet, p: Params, u: np.ndarray, now: float, empty: frozenset[str]) -> model.Spring:
    """The spring at the current time (figures 9 and 11): its geometry parameters, the
    displacement of the row L21's INDEX(…, ROUND(C9/Δt)+1) picks, and the vertex table."""
    c, tab, vert = L.cells, L.tables["table"], L.tables["vertices"]
    geo = L.constants["spring"]
    dt = c["dt"]
    row = current_row(now, p.dt, tab.rows)
    s = model.spring(float(u[row]), geo["L0"], geo["S"], geo["N"])
    L0, S, N, u_now = c["L0"], c["S"], c["N"], c["u_now"]
    sh.put(L0, geo["L0"], style="input")
    sh.put(S, geo["S"], style="input")
    sh.put(N, geo["N"], style="input")
    geometry = {"Ls": (f"=({L0}-{u_now})-3*{L0}/20", s.Ls), "Sy": (f"={c['Ls']}/({N}+1)", s.Sy),
                "theta": (f"=ASIN(MAX(-1,MIN(1,{c['Sy']}/{S})))", s.theta),
                "Sx": (f"={S}*COS({c['theta']})", s.Sx)}
    for name, (formula, value) in geometry.items():
        if name in empty:
            sh.put(c[name], None, style="todo")
        else:
            sh.put(c[name], formula, value, "geometry")
    col_u = tab.span("u")
    sh.put(u_now, f"=INDEX({col_u},MAX(1,MIN({tab.rows},ROUND({c['time']}/{dt},0)+1)))",
           s.u, "geometry")

    assert vert.rows == geo["N"] + 5, "layout.toml: the vertex table must have N + 5 rows"
    Sy = L.ref("Sy")
    for j in range(vert.rows):
        nj, xj, yj = vert.cell("n", j), vert.cell("x", j), vert.cell("y", j)
        sh.put(nj, j, style="index")
        if j == 0:
            x, y = 0, f"={u_now}"
        elif j == 1:
            x, y = 0, f"={L0}/10+{u_now}"
        elif j == 2:
            x, y = f"={c['Sx']}/2", f"={L0}/10+{u_now}+{c['Sy']}/2"
        elif j <= geo["N"] + 2:
            x, y = f"=-{vert.cell('x', j - 1)}", f"={vert.cell('y', j - 1)}+{Sy}"
        elif j == geo["N"] + 3:
            x, y = 0, f"=0.95*{L0}"
        else:
            x, y = 0, f"={L0}"
        for col, cell, content, value in (("x", xj, x, s.x[j]), ("y", yj, y, s.y[j])):
            if f"vertices.{col}" in empty:
                sh.put(cell, None, style="todo")
            elif isinstance(content, str):
                sh.put(cell, content, float(value), "geometry")
            else:
                sh.put(cell, content, style="geometry")
    return s


def _column_widths(sh: Sheet, t, u, v, energy: Energy) -> None:
    """The table's columns wide enough for their largest number in the "0.00" format, so that a
    large motion shows its digits, not ###."""
    cols = L.tables["table"].columns
    numbers = {"t": t, "u": u, "v": v, "anim_u": u, "anim_state_u": u, "anim_state_v": v,
               "kinetic": energy.kinetic, "potential": energy.potential, "energy": energy.total}
    sh.column_widths.update({cols[n]: max(len(f"{x:.2f}") for x in (np.min(a), np.max(a))) + 1.5
                             for n, a in numbers.items()})
