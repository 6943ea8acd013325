"""The model against references that share none of its code: SciPy's ODE integrator, the ODE
residual by finite differences, and the initial conditions (paper eq. 4)."""
from __future__ import annotations

import numpy as np
import pytest
from cases import CASES, REGIMES
from scipy.integrate import solve_ivp
from workbooks import TABLE_ROWS

from xlbuild.core import model
from xlbuild.core.texts import EN


def _ode_reference(p, t):
    m, c, k = p["m"], p["c"], p["k"]

    def f(_, y):
        return [y[1], -(c * y[1] + k * y[0]) / m]

    def jac(_, y):
        return [[0.0, 1.0], [-k / m, -c / m]]

    stiff = max(abs(c / m), np.sqrt(k / m)) * t[-1] > 1e3
    extra = {"jac": jac, "method": "Radau"} if stiff else {"method": "DOP853"}
    sol = solve_ivp(f, (0, t[-1]), [p["u0"], p["v0"]], t_eval=t, rtol=1e-10, **extra,
                    atol=1e-12 * max(abs(p["u0"]), abs(p["v0"]), 1))
    assert sol.success, sol.message
    return sol.y


# fast oscillation over 500 s (ω·t ≈ 5e6) is beyond what an integrator follows at rtol 1e-10
ODE_CASES = [c for c in CASES if not c.startswith("stiff fast")]


@pytest.mark.parametrize("case", ODE_CASES)
def test_model_matches_scipy_solve_ivp(case):
    p = CASES[case]
    t = model.times(p["dt"], TABLE_ROWS)
    u, v = model.motion(p["m"], p["c"], p["k"], p["u0"], p["v0"], t)
    ru, rv = _ode_reference(p, t)
    assert np.max(np.abs(u - ru)) <= 1e-8 * np.max(np.abs(ru))
    assert np.max(np.abs(v - rv)) <= 1e-8 * np.max(np.abs(rv))


@pytest.mark.parametrize("case", list(CASES))
def test_initial_conditions(case):
    p = CASES[case]
    u, v = model.motion(p["m"], p["c"], p["k"], p["u0"], p["v0"], np.array([0.0]))
    assert u[0] == pytest.approx(p["u0"], rel=1e-12, abs=1e-12)
    assert v[0] == pytest.approx(p["v0"], rel=1e-12, abs=1e-12)


@pytest.mark.parametrize("case", list(CASES))
def test_ode_residual_and_velocity_is_derivative(case):
    """m·u'' + c·u' + k·u ≈ 0, with u' and u'' taken by central differences of the model."""
    p = CASES[case]
    m, c, k = p["m"], p["c"], p["k"]
    rate = max(abs(c / m), np.sqrt(k / m), 1e-3)
    h = 1e-4 / rate
    t = np.linspace(h, 5 / rate, 200)
    f = lambda s: model.motion(m, c, k, p["u0"], p["v0"], s)  # noqa: E731
    (u, v), (up, vp), (um, vm) = f(t), f(t + h), f(t - h)
    du = (up - um) / (2 * h)
    dv = (vp - vm) / (2 * h)
    assert np.max(np.abs(du - v)) <= 1e-5 * np.max(np.abs(v))
    residual = m * dv + c * v + k * u
    scale = np.max(np.abs(m * dv)) + np.max(np.abs(c * v)) + np.max(np.abs(k * u))
    assert np.max(np.abs(residual)) <= 1e-5 * scale


@pytest.mark.parametrize("case", list(CASES))
def test_regime(case):
    p = CASES[case]
    assert EN.regime(model.regime(p["m"], p["c"], p["k"])) == REGIMES[case]


def test_state_curve_is_closed_when_undamped():
    """Figure 14(b): with c = 0 the energy is conserved and (u, v) returns to its start."""
    m, k, u0, v0 = 1.9, 51, 5.0, 1.6
    period = 2 * np.pi / np.sqrt(k / m)
    u, v = model.motion(m, 0, k, u0, v0, np.array([0.0, period, 7 * period]))
    assert np.allclose(u, u0, atol=1e-12) and np.allclose(v, v0, atol=1e-12)
    t = np.linspace(0, 20, 2001)
    u, v = model.motion(m, 0, k, u0, v0, t)
    energy = 0.5 * m * v**2 + 0.5 * k * u**2
    assert np.ptp(energy) <= 1e-12 * energy[0]


def test_state_curve_spirals_in_when_damped():
    """Figure 14(a): with c > 0 the energy falls at every step."""
    t = np.linspace(0, 20, 2001)
    m, c, k = 1.9, 0.3, 51
    u, v = model.motion(m, c, k, 5.0, 1.6, t)
    energy = 0.5 * m * v**2 + 0.5 * k * u**2
    assert np.all(np.diff(energy) <= 0) and energy[-1] < 0.05 * energy[0]


def test_over_damped_never_overflows_where_cosh_would():
    """m = 0.1, c = 10, k = 1: βt reaches ~1000 at t = 20, where cosh(βt) overflows."""
    t = model.times(0.04, TABLE_ROWS)
    with np.errstate(over="ignore"):
        assert np.cosh(model.beta(0.1, 10, 1) * t[-1]) == np.inf  # the hazard being avoided
    with np.errstate(over="raise", invalid="raise", divide="raise"):
        u, v = model.motion(0.1, 10, 1, 1.9, 1.6, t)
    assert np.all(np.isfinite(u)) and np.all(np.isfinite(v))
