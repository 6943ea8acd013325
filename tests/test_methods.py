"""The marching methods of the coming Numerics sheet (issue 15): explicit Euler, Euler–Cromer
and RK4 in xlbuild.model, row by row as a sheet fills down.

The references share no code with them: for the linear equation m·u″ + c·u′ + k·u = 0 each
method's step is a fixed 2×2 matrix acting on (u, v) (Euler I + hM; Euler–Cromer its own
product; RK4 the Taylor polynomial I + hM + (hM)²/2 + (hM)³/6 + (hM)⁴/24), so row n is Aⁿ·(u₀, v₀);
the exact motion is tests/support/exact.py's (mpmath, 50 digits).
"""
from __future__ import annotations

import math

import numpy as np
import pytest
from exact import motion as exact_motion

from xlbuild.core import model

FIG2 = dict(m=5.1, c=2.3, k=250.0, u0=1.9, v0=1.6)  # the paper's figure 2, Δt = 0.04 s
ROWS = 501


def step_matrix(method: str, m: float, c: float, k: float, h: float) -> np.ndarray:
    M = np.array([[0.0, 1.0], [-k / m, -c / m]])
    eye = np.eye(2)
    if method == "euler":
        return eye + h * M
    if method == "euler_cromer":  # v first (a row of I + hM), then u with the new v
        v_row = np.array([-h * k / m, 1 - h * c / m])
        return np.array([np.array([1.0, 0.0]) + h * v_row, v_row])
    hM = h * M
    return eye + hM + hM @ hM / 2 + hM @ hM @ hM / 6 + hM @ hM @ hM @ hM / 24


def by_matrix(method: str, m, c, k, u0, v0, dt, rows) -> np.ndarray:
    A = step_matrix(method, m, c, k, dt)
    out = np.empty((rows, 2))
    x = np.array([u0, v0])
    for n in range(rows):
        out[n] = x
        x = A @ x
    return out


METHODS = {"euler": model.euler, "euler_cromer": model.euler_cromer, "rk4": model.rk4}
CASES = [FIG2, dict(FIG2, c=0.0), dict(m=1.9, c=0.4, k=51.0, u0=5.0, v0=1.6), dict(FIG2, c=107.1),
         dict(m=2.0, c=8.0, k=8.0, u0=1.0, v0=-3.0)]


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("case", range(len(CASES)))
def test_each_method_is_its_step_matrix_applied_row_after_row(method, case):
    p = CASES[case]
    got = METHODS[method](**p, dt=0.04, rows=ROWS)
    want = by_matrix(method, **p, dt=0.04, rows=ROWS)
    ok = np.isfinite(got.u)
    scale = np.abs(want[ok]).max()
    assert np.allclose(got.u[ok], want[ok, 0], rtol=1e-9, atol=1e-12 * scale)
    assert np.allclose(got.v[ok], want[ok, 1], rtol=1e-9, atol=1e-12 * scale)
    assert np.allclose(got.energy[ok], 0.5 * p["m"] * want[ok, 1] ** 2 + 0.5 * p["k"] * want[ok, 0] ** 2,
                       rtol=1e-9)


def _error(method: str, dt: float, until: float) -> float:
    """Largest |u − exact u| over the rows with t ≤ until."""
    got = METHODS[method](**FIG2, dt=dt, rows=ROWS)
    t = model.times(dt, ROWS)
    rows = int(round(until / dt)) + 1
    exact_u, _ = exact_motion(*FIG2.values(), [float(x) for x in t[:rows]])
    return float(np.max(np.abs(got.u[:rows] - np.array(exact_u))))


def test_rk4_at_figure_2_is_within_2e_3_and_falls_16_fold_at_half_the_step():
    """Issue 15's numbers: about 1e-3 over the table at Δt = 0.04 s (ω·Δt ≈ 0.28), and about 16
    times less at Δt = 0.02 s over the same 10 s (the shorter table's span)."""
    coarse, fine = _error("rk4", 0.04, 10.0), _error("rk4", 0.02, 10.0)
    assert 5e-4 < coarse < 2e-3, coarse
    assert 12 < coarse / fine < 20, coarse / fine
    assert _error("rk4", 0.04, 20.0) < 2e-3  # the whole table


@pytest.mark.parametrize("method,order", [("euler", 1), ("euler_cromer", 1), ("rk4", 4)])
def test_the_observed_order_from_dt_and_half_dt(method, order):
    """Over the first 0.4 s (before Euler's growth swamps its truncation error)."""
    observed = math.log2(_error(method, 0.04, 0.4) / _error(method, 0.02, 0.4))
    assert abs(observed - order) < 0.2, observed


def test_without_damping_euler_energy_explodes_and_euler_cromer_stays_within_20_percent():
    p = dict(FIG2, c=0.0)
    euler = model.euler(**p, dt=0.04, rows=ROWS).energy
    cromer = model.euler_cromer(**p, dt=0.04, rows=ROWS).energy
    assert euler[-1] / euler[0] > 1e6  # orders of magnitude
    assert np.all(np.abs(cromer / cromer[0] - 1) < 0.2), (cromer.min(), cromer.max())
    rk4 = model.rk4(**p, dt=0.04, rows=ROWS).energy
    assert abs(rk4[-1] / rk4[0] - 1) < 0.01  # RK4 loses a little, slowly


@pytest.mark.parametrize("method", [model.euler, model.euler_cromer, model.rk4])
def test_a_march_that_blows_up_is_capped_never_overflows(method):
    """The largest ω·Δt and damping rate the CLI accepts (ω₀ = 1e4 rad/s, c/m = 1e6 1/s, Δt =
    1 s): each method grows by orders of magnitude a row, and its u and v stop at ±model.CAP
    instead of reaching inf; the energies and RK4's stages stay finite."""
    for c in (0.0, 1000.0):
        with np.errstate(all="raise"):  # no overflow, no invalid operation along the way
            got = method(m=0.001, c=c, k=1e5, u0=5.0, v0=10.0, dt=1.0, rows=ROWS)
        assert got.capped and max(np.max(np.abs(got.u)), np.max(np.abs(got.v))) == model.CAP
        assert np.all(np.abs(got.u) <= model.CAP) and np.all(np.abs(got.v) <= model.CAP)
        assert np.all(np.isfinite(got.energy)) and all(np.isfinite(s).all() for s in got.stages)
    assert not method(**FIG2, dt=0.01, rows=ROWS).capped


def test_rk4_stages_are_the_accelerations_of_its_four_points():
    got = model.rk4(**FIG2, dt=0.04, rows=ROWS)
    k1 = got.stages[0]
    a = -(FIG2["c"] * got.v + FIG2["k"] * got.u) / FIG2["m"]
    assert np.allclose(k1, a, rtol=1e-12)
    assert len(got.stages) == 4 and all(np.isfinite(s).all() for s in got.stages)
