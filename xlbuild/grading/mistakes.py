"""The catalogue of likely mistakes: for a wrong column, the mistake whose own values it matches
(computed from the same inputs), said in plain words (results.Said)."""
from __future__ import annotations

import math

import numpy as np

from ..core import model
from ..core.address import col_index, rc
from ..core.params import Params
from .expected import MARCHES, MS, NU, Inputs, number
from .results import Said


def likely(task: str, got: dict, spots: list[tuple[int, int]], inputs: Inputs) -> str | None:
    """The mistake of the catalogue the wrong values match, in plain words, if one does: each
    mistake's own values computed from the same inputs (under-damped motion only)."""
    p = inputs.params
    if task in MARCHES:
        return _likely_march(task, got, spots, p)
    if model.regime(p.m, p.c, p.k) is not model.Regime.UNDER:
        return None
    values = [number(got.get(spot)) for spot in spots]
    if values and values[-1] is None and len(values) > 2:  # a last row reading past the table
        values = values[:-1]
    if any(v is None for v in values):
        return None
    mine = np.array(values)
    for name, theirs in _mistakes(task, p, spots, len(mine)):
        theirs = np.asarray(theirs, dtype=float)[:len(mine)]
        if theirs.shape != mine.shape:
            continue
        upto = len(mine) - 1 if len(mine) > 2 else len(mine)  # a shift's last row reads past the table
        scale = max(float(np.max(np.abs(theirs[:upto]))), 1e-300)
        if np.max(np.abs(mine[:upto] - theirs[:upto])) <= 1e-6 * scale:
            return Said(name)
    return None


def _mistakes(task: str, p: Params, spots: list[tuple[int, int]], n: int):
    """(text key, the values a mistake gives) for the task's catalogue mistakes, on `spots`."""
    w, a = model.omega(p.m, p.c, p.k), model.alpha(p.m, p.c)
    if task == "OMEGA_ALPHA":
        if spots == [rc(MS.cells["omega"])]:
            yield "likely_omega0", [math.sqrt(p.k / p.m)]
        if spots == [rc(MS.cells["alpha"])]:
            yield "likely_alpha", [p.c / p.m]
        return
    if task not in ("U", "V"):
        return
    t = model.times(p.dt, MS.tables["table"].rows)[:n]
    cos, sin = np.cos(w * t), np.sin(w * t)
    if task == "U":
        coefficient = (p.u0 * a + p.v0) / w
        yield "likely_sign", (p.u0 * cos + coefficient * sin) * np.exp(a * t)
        yield "likely_coefficient", (p.u0 * cos + sin) * np.exp(-a * t)
        yield "likely_not_divided", (p.u0 * cos + coefficient * w * sin) * np.exp(-a * t)
    else:
        u, _ = model.motion(p.m, p.c, p.k, p.u0, p.v0, model.times(p.dt, n + 1))
        yield "likely_shifted", u[1:]
        yield "likely_u", u[:-1]


def _likely_march(task: str, got: dict, spots: list[tuple[int, int]], p: Params) -> str | None:
    """The catalogue mistake a Numerics column's values match (its rows below the cap)."""
    tab = NU.tables["table"]
    names = {col_index(c): n for n, c in tab.columns.items()}
    column = names.get(spots[0][1]) if spots else None
    mine = np.array([number(got.get(spot)) if number(got.get(spot)) is not None else np.nan
                     for spot in spots])
    rows = [r - (tab.first_row - 1) for r, _ in spots]
    for name, theirs in _march_mistakes(task, p, tab.rows):
        if column not in theirs:
            continue
        x = theirs[column][rows]
        keep = np.isfinite(mine) & (np.abs(x) < model.CAP)
        if keep.sum() < 2:
            continue
        scale = max(float(np.max(np.abs(x[keep]))), 1e-300)
        if np.max(np.abs(mine[keep] - x[keep])) <= 1e-6 * scale:
            return Said(name)
    return None


def _march_mistakes(task: str, p: Params, rows: int):
    """(text key, {column name: values}) for a Numerics task's catalogue mistakes, each
    marched as a student's wrong formula marches it (capped)."""
    m, c, k, u0, v0, dt = p.m, p.c, p.k, p.u0, p.v0, p.dt
    if task == "EULER":
        march = model.euler(-m, c, k, u0, v0, dt, rows)  # a = +(c·v + k·u)/m: the sign lost
        yield "likely_acceleration_sign", {"euler_u": march.u, "euler_v": march.v}
    elif task == "EULER_CROMER":
        march = model.euler(m, c, k, u0, v0, dt, rows)  # u from the v of the row above
        yield "likely_explicit", {"euler_cromer_u": march.u, "euler_cromer_v": march.v}
    elif MARCHES.get(task) == "rk4":
        for steps in ((dt, dt / 2), (dt / 2, dt), (dt, dt)):  # Δt where k2's, k3's half step belongs
            yield "likely_full_step", _rk4_with(m, c, k, u0, v0, dt, rows, *steps)


def _rk4_with(m, c, k, u0, v0, dt, rows, h2, h3) -> dict[str, np.ndarray]:
    """RK4's columns (capped) with steps h2 in the second stage, h3 in the third (Δt/2 both is
    RK4): k2 = a(u + h2·v, v + h2·k1), k3 = a(u + h3·(v + h·k1), v + h3·k2)."""
    h = dt / 2

    def a(u, v):
        return -(c * v + k * u) / m

    out = {n: np.zeros(rows) for n in ("rk4_u", "rk4_v", "rk4_k1", "rk4_k2", "rk4_k3", "rk4_k4")}
    u, v = u0, v0
    with np.errstate(all="ignore"):
        for i in range(rows):
            k1 = a(u, v)
            k2 = a(u + h2 * v, v + h2 * k1)
            k3 = a(u + h3 * (v + h * k1), v + h3 * k2)
            k4 = a(u + dt * (v + h * k2), v + dt * k3)
            for n, x in zip(out, (u, v, k1, k2, k3, k4)):
                out[n][i] = x
            u, v = (model.capped(u + dt * (v + dt / 6 * (k1 + k2 + k3))),
                    model.capped(v + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)))
    return out

