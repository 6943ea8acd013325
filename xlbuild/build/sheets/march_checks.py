"""The self-checks of the Numerics tasks (Euler, Euler–Cromer, RK4): one step of the method,
row by row, on the student's own columns."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .checks import EMPTY, EXACT, NU, Check, Parameters, _empty, _wrap
from .numerics import CAP, METHODS, NumericsSheet

# -- the Numerics tasks: one step of the method, row by row, on the student's own columns --------
#
# Row r+1 must be the method's step from row r (and RK4's stages of each row its own u, v), to
# round-off relative to the terms of that step. A step whose value reaches ±1E+100 is not
# judged, nor is anything after a row whose u or v is ±1E+100 or beyond (or an error: an
# uncapped column overflows to #NUM! there): so a column with the finished sheet's cap
# MAX(-1E+100,MIN(1E+100,…)) and one without it both pass. A row's error elsewhere fails
# (IFERROR → 1 in the row's residual).

CAP_VALUE = float(CAP)


def _nu(span: str) -> str:
    return f"{NU.name}!{span}"


def _rows(name: str, first: int, last: int) -> str:
    tab = NU.tables["table"]
    return _nu(f"{tab.cell(name, first)}:{tab.cell(name, last)}")


def _below_cap(x: str) -> str:
    """1 where |x| is a number below the cap, else 0 (an error included)."""
    return f"(IFERROR(ABS({x}),{CAP})<{CAP})"


def _steps(live: str, pairs: list[tuple[str, str, str]]) -> list[str]:
    """For each (cell range, what the method gives, the terms' scale): in the rows where `live`
    and the method's value is below the cap, the cell within round-off of it."""
    return [f"MAX(IF({live}*{_below_cap(want)},IFERROR(ABS({got}-({want}))-{EXACT:g}*({scale}),1),-1))<=0"
            for got, want, scale in pairs]


@dataclass(frozen=True)
class _Refs:
    """The Numerics cells a march check reads, as formula texts: m, c, k, Δt and h = Δt/2
    (sheet-qualified absolute references)."""

    m: str
    c: str
    k: str
    dt: str
    h: str


def _par() -> _Refs:
    q = NU.qualified
    return _Refs(q("m"), q("c"), q("k"), q("dt"), q("half"))


def _acc(r: _Refs, u: str, v: str) -> str:
    return f"(-({r.c}*{v}+{r.k}*{u})/{r.m})"


def _march_conditions(names: tuple[str, ...], pr: Parameters) -> list[str]:
    """What every march check starts with: formulas in each column's first, second and last
    rows (not typed numbers, which would pass until a scroll bar moves), the first row u₀, v₀."""
    tab, q = NU.tables["table"], NU.qualified
    u, v = names[0], names[1]
    out = [f"_xlfn.ISFORMULA({_nu(tab.cell(n, i))})" for n in names
           for i in ((0, 1, tab.rows - 1) if n in (u, v) else (0, tab.rows - 1))]
    u_first, v_first = _nu(tab.cell(u, 0)), _nu(tab.cell(v, 0))
    out += [f"ISNUMBER({u_first})", f"ISNUMBER({v_first})",
            f"ABS({u_first}-{q('u0')})<={EXACT:g}*{pr.refs['u_scale']}",
            f"ABS({v_first}-{q('v0')})<={EXACT:g}*{pr.refs['v_scale']}"]
    return out


def _march_formula(method: str, pr: Parameters) -> tuple[str, tuple[str, ...]]:
    """The check's formula for `method` ('euler', 'euler_cromer', 'rk4') and its columns."""
    tab, r = NU.tables["table"], _par()
    n = tab.rows
    stages = tuple(f"rk4_k{i}" for i in range(1, 5)) if method == "rk4" else ()
    names = (f"{method}_u", f"{method}_v", *stages)
    prev = {x: _rows(x, 0, n - 2) for x in names}
    nxt = {x: _rows(x, 1, n - 1) for x in names}
    u, v, un, vn = prev[names[0]], prev[names[1]], nxt[names[0]], nxt[names[1]]
    live = f"{_below_cap(u)}*{_below_cap(v)}"
    # Euler's and Euler–Cromer's v step: v₊ = v + Δt·a(u, v), the terms' scale beside it
    v_step = (vn, f"{v}+{r.dt}*{_acc(r, u, v)}", f"ABS({v})+{r.dt}*({r.c}*ABS({v})+{r.k}*ABS({u}))/{r.m}")
    if method == "euler":
        steps = _steps(live, [(un, f"{u}+{r.dt}*{v}", f"ABS({u})+{r.dt}*ABS({v})"), v_step])
    elif method == "euler_cromer":
        steps = _steps(live, [v_step, (un, f"{u}+{r.dt}*{vn}", f"ABS({u})+{r.dt}*ABS({vn})")])
    else:
        k1, k2, k3, k4 = (prev[f"rk4_k{i}"] for i in range(1, 5))
        h, dt = r.h, r.dt
        ks = f"ABS({k1})+ABS({k2})+ABS({k3})+ABS({k4})"
        pairs = [(un, f"{u}+{dt}/6*({v}+2*({v}+{h}*{k1})+2*({v}+{h}*{k2})+({v}+{dt}*{k3}))",
                  f"ABS({u})+{dt}*ABS({v})+{dt}*{dt}*({ks})"),
                 (vn, f"{v}+{dt}/6*({k1}+2*{k2}+2*{k3}+{k4})", f"ABS({v})+{dt}*({ks})")]
        steps = _steps(live, pairs)
        # each row's stages from its own u, v (every row, the last included)
        a = {x: _rows(x, 0, n - 1) for x in names}
        u, v = a["rk4_u"], a["rk4_v"]
        k1, k2, k3, k4 = (a[f"rk4_k{i}"] for i in range(1, 5))
        ks = f"ABS({k1})+ABS({k2})+ABS({k3})+ABS({k4})"
        scale = f"({r.c}*(ABS({v})+{dt}*({ks}))+{r.k}*(ABS({u})+{dt}*ABS({v})+{dt}*{dt}*({ks})))/{r.m}"
        own = [(k1, _acc(r, u, v)), (k2, _acc(r, f"({u}+{h}*{v})", f"({v}+{h}*{k1})")),
               (k3, _acc(r, f"({u}+{h}*({v}+{h}*{k1}))", f"({v}+{h}*{k2})")),
               (k4, _acc(r, f"({u}+{dt}*({v}+{h}*{k2}))", f"({v}+{dt}*{k3})"))]
        steps += _steps(f"{_below_cap(u)}*{_below_cap(v)}", [(k, want, scale) for k, want in own])
    conditions = [*_march_conditions(names, pr), *steps]
    return _wrap([_rows(x, 0, n - 1) for x in names], conditions), names


def _held(nu: NumericsSheet, name: str) -> tuple[np.ndarray, list]:
    """A column as the formulas compute with it: an empty cell 0, an error or a text NaN."""
    raw = nu.cached(NU.tables["table"].span(name))
    return np.array([0.0 if x is None else np.nan if isinstance(x, str) else float(x) for x in raw]), raw


def _below(x: np.ndarray) -> np.ndarray:
    with np.errstate(invalid="ignore"):
        return np.isfinite(x) & (np.abs(x) < CAP_VALUE)


def _steps_hold(live: np.ndarray, pairs) -> bool:
    """The mirror of _steps."""
    ok = True
    with np.errstate(all="ignore"):
        for got, want, scale in pairs:
            judged = live & _below(want)
            residual = np.abs(got - want) - EXACT * scale
            ok &= not np.any(judged & ~(residual <= 0))  # NaN (an error) fails
    return bool(ok)


def _march_value(method: str, nu: NumericsSheet, pr: Parameters, names: tuple[str, ...]) -> float | str:
    """The NumPy mirror of _march_formula's check."""
    tab, p = NU.tables["table"], nu.params
    col = {x: _held(nu, x) for x in names}
    if _empty([v for _, raw in col.values() for v in raw]):
        return EMPTY
    formulas = all(str(nu.content(tab.cell(x, i))).startswith("=") for x in names
                   for i in ((0, 1, tab.rows - 1) if x in names[:2] else (0, tab.rows - 1)))
    u_all, u_raw = col[names[0]]
    v_all, v_raw = col[names[1]]
    first = (isinstance(u_raw[0], float) and isinstance(v_raw[0], float)
             and abs(u_raw[0] - p.u0) <= EXACT * pr.u_scale and abs(v_raw[0] - p.v0) <= EXACT * pr.v_scale)
    m, c, k, dt, h = p.m, p.c, p.k, p.dt, p.dt / 2

    def acc(u_, v_):
        return -(c * v_ + k * u_) / m

    u, v, un, vn = u_all[:-1], v_all[:-1], u_all[1:], v_all[1:]
    live = _below(u) & _below(v)
    with np.errstate(all="ignore"):
        if method == "euler":
            pairs = [(un, u + dt * v, np.abs(u) + dt * np.abs(v)),
                     (vn, v + dt * acc(u, v), np.abs(v) + dt * (c * np.abs(v) + k * np.abs(u)) / m)]
            ok = _steps_hold(live, pairs)
        elif method == "euler_cromer":
            pairs = [(vn, v + dt * acc(u, v), np.abs(v) + dt * (c * np.abs(v) + k * np.abs(u)) / m),
                     (un, u + dt * vn, np.abs(u) + dt * np.abs(vn))]
            ok = _steps_hold(live, pairs)
        else:
            K = [col[f"rk4_k{i}"][0] for i in range(1, 5)]
            k1, k2, k3, k4 = (x[:-1] for x in K)
            ks = np.abs(k1) + np.abs(k2) + np.abs(k3) + np.abs(k4)
            pairs = [(un, u + dt / 6 * (v + 2 * (v + h * k1) + 2 * (v + h * k2) + (v + dt * k3)),
                      np.abs(u) + dt * np.abs(v) + dt * dt * ks),
                     (vn, v + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4), np.abs(v) + dt * ks)]
            ok = _steps_hold(live, pairs)
            u, v = u_all, v_all
            k1, k2, k3, k4 = K
            ks = np.abs(k1) + np.abs(k2) + np.abs(k3) + np.abs(k4)
            scale = (c * (np.abs(v) + dt * ks) + k * (np.abs(u) + dt * np.abs(v) + dt * dt * ks)) / m
            stages = [(k1, acc(u, v)), (k2, acc(u + h * v, v + h * k1)),
                      (k3, acc(u + h * (v + h * k1), v + h * k2)),
                      (k4, acc(u + dt * (v + h * k2), v + dt * k3))]
            ok &= _steps_hold(_below(u) & _below(v), [(got, want, scale) for got, want in stages])
    return 1.0 if formulas and first and ok else 0.0


def _march(method: str):
    def check(nu: NumericsSheet, pr: Parameters) -> Check:
        formula, names = _march_formula(method, pr)
        return Check(formula, _march_value(method, nu, pr, names))
    check.__doc__ = f"The first row u₀, v₀ and every row the {method} step of the row above."
    return check


MARCHES = {method.upper(): _march(method) for method in METHODS}  # EULER, EULER_CROMER, RK4
