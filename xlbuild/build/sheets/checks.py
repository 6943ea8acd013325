"""The self-checks of the MassSpring and TimeState tasks, each a formula and its NumPy mirror
(the cached value it computes from the cells' cached values); see sheets/tasks.py for what a
check may and may not hold."""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ...core.address import block, offset
from ...core.layout import MASS_SPRING as MS
from ...core.layout import SHEETS
from .mass_spring import MassSpringSheet
from .time_state import TimeStateSheet

TS = SHEETS["time_state"]
NU = SHEETS["numerics"]
EXACT = 1e-9  # round-off allowance, relative, of the checks that involve no finite difference
EMPTY = ""


@dataclass(frozen=True)
class Check:
    """A check's formula (braces included: an array formula) and its cached value."""

    formula: str
    value: float | str



@dataclass(frozen=True)
class Parameters:
    """The Tasks sheet's check parameters: their cells (absolute) and values."""

    step: float
    rate: float
    grid: float
    tolerance: float
    u_scale: float
    v_scale: float
    refs: dict[str, str]


# -- the checks: each a formula and its NumPy mirror -----------------------------------------

def _wrap(spans: list[str], conditions: list[str]) -> str:
    """'' while every cell of `spans` is empty, else 1 when all `conditions` hold, 0 when one
    fails or anything is an error."""
    empty = "+".join(f"SUM(IFERROR(LEN({s}),1))" for s in spans)
    return f'{{=IFERROR(IF({empty}=0,"",IF(AND({",".join(conditions)}),1,0)),0)}}'


def _empty(values: list) -> bool:
    return all(v is None or v == "" for v in values)


def _numbers(values: list) -> np.ndarray | None:
    """The values as floats, or None when one is not a number (COUNT falls short)."""
    if any(isinstance(v, str) or v is None for v in values):
        return None
    return np.array(values, dtype=float)


def _formulas(name: str, first: int) -> list[str]:
    """The column's first formula row and its last hold formulas, not typed numbers (which
    would pass until a scroll bar moves). _xlfn.: ISFORMULA is an Excel 2013 function."""
    tab = MS.tables["table"]
    return [f"_xlfn.ISFORMULA({_ms(tab.cell(name, i))})" for i in (first, tab.rows - 1)]


def _has_formulas(ms: MassSpringSheet, name: str, first: int) -> bool:
    """The mirror of _formulas: what ISFORMULA says of those two cells."""
    tab = MS.tables["table"]
    return all(str(ms.content(tab.cell(name, i))).startswith("=") for i in (first, tab.rows - 1))


def _ms(span: str) -> str:
    return f"{MS.name}!{span}"


def _column(name: str, first: int = 0, last: int | None = None) -> str:
    """MassSpring's table column `name` from row index `first` to `last` (default: the end)."""
    tab = MS.tables["table"]
    return _ms(f"{tab.cell(name, first)}:{tab.cell(name, tab.rows - 1 if last is None else last)}")


def omega_alpha(ms: MassSpringSheet, ts: TimeStateSheet, pr: Parameters) -> Check:
    """λ = −α ± iω (under-damped) or −α ± β solves mλ² + cλ + k = 0: the real part
    m(α² − ω² + β²) − cα + k and (ω + β)(c − 2mα) vanish; ω > 0 exactly when c² < 4mk."""
    q = MS.qualified
    m, c, k, w, a, b, d = (q(n) for n in ("m", "c", "k", "omega", "alpha", "beta", "disc"))
    conditions = [
        f"ISNUMBER({w})", f"ISNUMBER({a})", f"IF({d}<0,{w}>0,{w}=0)",
        f"ABS({m}*({a}*{a}-{w}*{w}+{b}*{b})-{c}*{a}+{k})<={EXACT:g}*({k}+{m}*({a}*{a}+{w}*{w}+{b}*{b})"
        f"+{c}*ABS({a}))",
        f"ABS(({w}+{b})*({c}-2*{m}*{a}))<={EXACT:g}*({w}+{b})*({c}+2*{m}*ABS({a}))",
    ]
    formula = _wrap([w, a], conditions)
    held = ms.cached(MS.cells["omega"]) + ms.cached(MS.cells["alpha"])
    if _empty(held):
        return Check(formula, EMPTY)
    nums = _numbers(held)
    if nums is None:
        return Check(formula, 0.0)
    W, A = nums
    p = ms.params
    D = float(ms.cached(MS.cells["disc"])[0])
    B = float(ms.cached(MS.cells["beta"])[0])
    real = p.m * (A * A - W * W + B * B) - p.c * A + p.k
    ok = (((W > 0) if D < 0 else (W == 0))
          and abs(real) <= EXACT * (p.k + p.m * (A * A + W * W + B * B) + p.c * abs(A))
          and abs((W + B) * (p.c - 2 * p.m * A)) <= EXACT * (W + B) * (p.c + 2 * p.m * abs(A)))
    return Check(formula, 1.0 if ok else 0.0)


def time_column(ms: MassSpringSheet, ts: TimeStateSheet, pr: Parameters) -> Check:
    """t starts at 0 and each row adds Δt (to round-off)."""
    tab, h = MS.tables["table"], MS.qualified("dt")
    t0 = _ms(tab.cell("t", 0))
    conditions = [f"COUNT({_column('t')})={tab.rows}", f"{t0}=0", *_formulas("t", 1),
                  f"MAX(ABS({_column('t', 1)}-{_column('t', 0, tab.rows - 2)}-{h}))<={EXACT:g}*{h}"]
    formula = _wrap([_column("t")], conditions)
    held = ms.cached(tab.span("t"))
    if _empty(held):
        return Check(formula, EMPTY)
    t = _numbers(held)
    dt = ms.params.dt
    ok = (t is not None and t[0] == 0 and _has_formulas(ms, "t", 1)
          and np.max(np.abs(t[1:] - t[:-1] - dt)) <= EXACT * dt)
    return Check(formula, 1.0 if ok else 0.0)


def _motion(ms: MassSpringSheet, pr: Parameters, name: str, start: str, slope: str,
            scale: str, start_value: float, slope_value: float, scale_value: float) -> Check:
    """A column that must solve m·x″ + c·x′ + k·x = 0 with x(0) = `start` and x′(0) ≈ `slope`:
    the start to round-off, the slope by a one-sided difference and the equation by central
    differences, each within the tolerance of its scale."""
    tab, q = MS.tables["table"], MS.qualified
    m, c, k = q("m"), q("c"), q("k")
    h, r, tol = pr.refs["step"], pr.refs["rate"], pr.refs["tolerance"]
    x0, x1, x2 = (_ms(tab.cell(name, i)) for i in range(3))
    hi, mid, lo = _column(name, 2), _column(name, 1, tab.rows - 2), _column(name, 0, tab.rows - 3)
    conditions = [
        f"COUNT({_column(name)})={tab.rows}", *_formulas(name, 0),
        f"ABS({x0}-{start})<={EXACT:g}*{scale}",
        f"ABS((4*{x1}-3*{x0}-{x2})/(2*{h})-({slope}))<=({tol}+{EXACT:g})*{r}*{scale}",
        f"MAX(ABS({m}*({hi}-2*{mid}+{lo})/({h}*{h})+{c}*({hi}-{lo})/(2*{h})+{k}*{mid}))"
        f"<=({tol}+{EXACT:g})*({m}*{r}*{r}+{c}*{r}+{k})*{scale}",
    ]
    formula = _wrap([_column(name)], conditions)
    held = ms.cached(tab.span(name))
    if _empty(held):
        return Check(formula, EMPTY)
    x = _numbers(held)
    if x is None:
        return Check(formula, 0.0)
    p, hv = ms.params, pr.step
    slack = pr.tolerance + EXACT
    residual = (p.m * (x[2:] - 2 * x[1:-1] + x[:-2]) / (hv * hv) + p.c * (x[2:] - x[:-2]) / (2 * hv)
                + p.k * x[1:-1])
    terms = p.m * pr.rate * pr.rate + p.c * pr.rate + p.k
    ok = (_has_formulas(ms, name, 0) and abs(x[0] - start_value) <= EXACT * scale_value
          and abs((4 * x[1] - 3 * x[0] - x[2]) / (2 * hv) - slope_value) <= slack * pr.rate * scale_value
          and np.max(np.abs(residual)) <= slack * terms * scale_value)
    return Check(formula, 1.0 if ok else 0.0)


def displacement(ms: MassSpringSheet, ts: TimeStateSheet, pr: Parameters) -> Check:
    """u(0) = u₀, u′(0) ≈ v₀, m·u″ + c·u′ + k·u ≈ 0 (eq. 4)."""
    q, p = MS.qualified, ms.params
    return _motion(ms, pr, "u", q("u0"), q("v0"), pr.refs["u_scale"], p.u0, p.v0, pr.u_scale)


def velocity(ms: MassSpringSheet, ts: TimeStateSheet, pr: Parameters) -> Check:
    """v(0) = v₀, v′(0) = u″(0) ≈ −(c·v₀ + k·u₀)/m, and v solves the same equation."""
    q, p = MS.qualified, ms.params
    slope = f"-({q('c')}*{q('v0')}+{q('k')}*{q('u0')})/{q('m')}"
    return _motion(ms, pr, "v", q("v0"), slope, pr.refs["v_scale"], p.v0,
                   -(p.c * p.v0 + p.k * p.u0) / p.m, pr.v_scale)


def spring(ms: MassSpringSheet, ts: TimeStateSheet, pr: Parameters) -> Check:
    """The geometry of section 4 from the student's own Ls, Sy, θ, Sx: the mass at (0, u), the
    fixed end at (0, L0), each zig-zag vertex Sy above and ∓ its neighbour's x (so every
    segment is S long)."""
    vert, q = MS.tables["vertices"], MS.qualified
    L0, S, N, u = q("L0"), q("S"), q("N"), q("u_now")
    Ls, Sy, th, Sx = (q(n) for n in ("Ls", "Sy", "theta", "Sx"))
    n = vert.rows
    x = [_ms(vert.cell("x", j)) for j in range(n)]
    y = [_ms(vert.cell("y", j)) for j in range(n)]
    zig = (lambda col, a, b: _ms(f"{vert.cell(col, a)}:{vert.cell(col, b)}"))
    ex, ey = f"{EXACT:g}*{S}", f"{EXACT:g}*{L0}"
    conditions = [
        f"COUNT({Ls},{Sy},{th},{Sx})=4", f"COUNT({zig('x', 0, n - 1)},{zig('y', 0, n - 1)})={2 * n}",
        f"ABS({Ls}-(({L0}-{u})-3*{L0}/20))<={ey}", f"ABS({Sy}*({N}+1)-{Ls})<={ey}",
        f"ABS(SIN({th})*{S}-MAX(-{S},MIN({S},{Sy})))<={ex}", f"ABS({Sx}-{S}*COS({th}))<={ex}",
        f"ABS({x[0]})<={ex}", f"ABS({y[0]}-{u})<={ey}", f"ABS({x[1]})<={ex}",
        f"ABS({y[1]}-({L0}/10+{u}))<={ey}", f"ABS({x[2]}-{Sx}/2)<={ex}",
        f"ABS({y[2]}-({L0}/10+{u}+{Sy}/2))<={ey}",
        f"MAX(ABS({zig('x', 3, n - 3)}+{zig('x', 2, n - 4)}))<={ex}",
        f"MAX(ABS({zig('y', 3, n - 3)}-{zig('y', 2, n - 4)}-{Sy}))<={ey}",
        f"ABS({x[n - 2]})<={ex}", f"ABS({y[n - 2]}-0.95*{L0})<={ey}",
        f"ABS({x[n - 1]})<={ex}", f"ABS({y[n - 1]}-{L0})<={ey}",
    ]
    spans = [Ls, Sy, th, Sx, zig("x", 0, n - 1), zig("y", 0, n - 1)]
    formula = _wrap(spans, conditions)
    names = ("Ls", "Sy", "theta", "Sx")
    held_geo = [ms.cached(MS.cells[n_])[0] for n_ in names]
    held_x, held_y = ms.cached(vert.span("x")), ms.cached(vert.span("y"))
    if _empty(held_geo + held_x + held_y):
        return Check(formula, EMPTY)
    g, X, Y = _numbers(held_geo), _numbers(held_x), _numbers(held_y)
    if g is None or X is None or Y is None:
        return Check(formula, 0.0)
    geo = MS.constants["spring"]
    l0, s_, nn = geo["L0"], geo["S"], geo["N"]
    un = float(ms.cached(MS.cells["u_now"])[0])
    ls, sy, th_, sx = g
    e_x, e_y = EXACT * s_, EXACT * l0
    ok = all([
        abs(ls - ((l0 - un) - 3 * l0 / 20)) <= e_y, abs(sy * (nn + 1) - ls) <= e_y,
        abs(math.sin(th_) * s_ - max(-s_, min(s_, sy))) <= e_x, abs(sx - s_ * math.cos(th_)) <= e_x,
        abs(X[0]) <= e_x, abs(Y[0] - un) <= e_y, abs(X[1]) <= e_x, abs(Y[1] - (l0 / 10 + un)) <= e_y,
        abs(X[2] - sx / 2) <= e_x, abs(Y[2] - (l0 / 10 + un + sy / 2)) <= e_y,
        np.max(np.abs(X[3:n - 2] + X[2:n - 3])) <= e_x,
        np.max(np.abs(Y[3:n - 2] - Y[2:n - 3] - sy)) <= e_y,
        abs(X[n - 2]) <= e_x, abs(Y[n - 2] - 0.95 * l0) <= e_y, abs(X[n - 1]) <= e_x,
        abs(Y[n - 1] - l0) <= e_y,
    ])
    return Check(formula, 1.0 if ok else 0.0)


ANIMATED = (("anim_u", "u"), ("anim_state_u", "u"), ("anim_state_v", "v"))


def animation(ms: MassSpringSheet, ts: TimeStateSheet, pr: Parameters) -> Check:
    """Each animated column holds the table's value in the rows up to the current time while
    the flag is 1, and #N/A in every other row."""
    q = MS.qualified
    show = f"({q('flag')}=1)*({_column('t')}<={q('time')})"
    conditions = [f"SUM(IF({show},IF(IFERROR({_column(a)}-{_column(s)},1)=0,0,1),"
                  f"IF(ISNA({_column(a)}),0,1)))=0" for a, s in ANIMATED]
    formula = _wrap([_column(a) for a, _ in ANIMATED], conditions)
    tab = MS.tables["table"]
    held = {a: ms.cached(tab.span(a)) for a, _ in ANIMATED}
    if _empty([v for col in held.values() for v in col]):
        return Check(formula, EMPTY)
    t = ms.cached(tab.span("t"))
    flag, now = ms.cached(MS.cells["flag"])[0], ms.cached(MS.cells["time"])[0]
    ok = True
    for a, s in ANIMATED:
        source = ms.cached(tab.span(s))
        for i, v in enumerate(held[a]):
            ti = t[i] if isinstance(t[i], float) else 0.0
            shown = flag == 1 and ti <= now
            if shown:
                ok &= isinstance(v, float) and isinstance(source[i], float) and v - source[i] == 0
            else:
                ok &= v == "#N/A"
    return Check(formula, 1.0 if ok else 0.0)


IDENTITY = "{1,0,0;0,1,0;0,0,1}"
# each rotation: its axis entry (1 on the diagonal) and where its cos and sin stand (row, col)
ROTATIONS = {"Rv": ("theta_v", (2, 2), (0, 0), (1, 0)), "Ru": ("theta_u", (1, 1), (0, 0), (2, 0)),
             "Rt": ("theta_t", (0, 0), (1, 1), (2, 1))}


def rotation(ms: MassSpringSheet, ts: TimeStateSheet, pr: Parameters) -> Check:
    """Each of Rv, Ru, Rt orthogonal with determinant 1, about its own axis, by its own angle
    (the angle of its cos, sin pair, in degrees); T their product in the paper's order."""
    blocks = {n: f"{TS.name}!{block(TS.cells[n])}" for n in ("Rv", "Ru", "Rt", "T")}
    conditions = [f"COUNT({','.join(blocks.values())})=36"]
    for name, (angle, axis, cos_at, sin_at) in ROTATIONS.items():
        R = blocks[name]
        at = lambda ij, name=name: f"{TS.name}!{offset(TS.cells[name], *ij)}"  # noqa: E731
        conditions += [
            f"MAX(ABS(MMULT({R},TRANSPOSE({R}))-{IDENTITY}))<={EXACT:g}",
            f"ABS(MDETERM({R})-1)<={EXACT:g}", f"ABS({at(axis)}-1)<={EXACT:g}",
            f"ABS(MOD(DEGREES(ATAN2({at(cos_at)},{at(sin_at)}))-{TS.qualified(angle)}+180,360)-180)"
            f"<={EXACT:g}",
        ]
    conditions.append(f"MAX(ABS({blocks['T']}-MMULT(MMULT({blocks['Rv']},{blocks['Ru']}),"
                      f"{blocks['Rt']})))<={EXACT:g}")
    formula = _wrap(list(blocks.values()), conditions)
    held = {n: ts.cached(block(TS.cells[n])) for n in ("Rv", "Ru", "Rt")}
    if _empty([v for b in held.values() for v in b]):
        return Check(formula, EMPTY)
    mats = {n: _numbers(v) for n, v in held.items()}
    if any(v is None for v in mats.values()):
        return Check(formula, 0.0)
    ok = True
    for (name, (_, axis, cos_at, sin_at)), angle_value in zip(ROTATIONS.items(), ts.angles):
        R = mats[name].reshape(3, 3)
        turn = math.degrees(math.atan2(R[sin_at], R[cos_at])) - angle_value + 180
        ok &= bool(np.max(np.abs(R @ R.T - np.eye(3))) <= EXACT and abs(np.linalg.det(R) - 1) <= EXACT
                   and abs(R[axis] - 1) <= EXACT and abs(turn - 360 * math.floor(turn / 360) - 180) <= EXACT)
    product = mats["Rv"].reshape(3, 3) @ mats["Ru"].reshape(3, 3) @ mats["Rt"].reshape(3, 3)
    ok &= bool(np.max(np.abs(ts.T - product)) <= EXACT)
    return Check(formula, 1.0 if ok else 0.0)


def projection(ms: MassSpringSheet, ts: TimeStateSheet, pr: Parameters) -> Check:
    """[x' y' z'] × Tᵀ gives back [t u v] × S row by row (T is orthogonal)."""
    ts_tab, ms_tab = TS.tables["table"], MS.tables["table"]
    P = f"{TS.name}!{ts_tab.cell('x', 0)}:{ts_tab.cell('z', ts_tab.rows - 1)}"
    tuv = _ms(f"{ms_tab.cell('t', 0)}:{ms_tab.cell('v', ms_tab.rows - 1)}")
    T, S = (f"{TS.name}!{block(TS.cells[n])}" for n in ("T", "S"))
    conditions = [f"COUNT({P})={3 * ts_tab.rows}",
                  f"MAX(ABS(MMULT({P},TRANSPOSE({T}))-MMULT({tuv},{S})))"
                  f"<={EXACT:g}*MAX(ABS(MMULT({tuv},{S})))"]
    formula = _wrap([P], conditions)
    empty = not any(a.first == ts_tab.cell("x", 0) for a in ts.arrays)
    if empty:
        return Check(formula, EMPTY)
    held = ms.held
    scaled = np.column_stack([held.t, held.u, held.v]) @ ts.S
    ok = bool(np.max(np.abs(ts.projection @ ts.T.T - scaled)) <= EXACT * np.max(np.abs(scaled)))
    return Check(formula, 1.0 if ok else 0.0)


CHECKS = {"OMEGA_ALPHA": omega_alpha, "TIME": time_column, "U": displacement, "V": velocity,
          "SPRING": spring, "ANIMATION": animation, "ROTATION": rotation, "PROJECTION": projection}
