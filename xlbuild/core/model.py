"""The physics of the paper, in plain NumPy: the damped oscillator m·u'' + c·u' + k·u = 0.

Nothing here knows about spreadsheets. Every expression is written in the same order of
operations as the worksheet formula that mirrors it (sheets/mass_spring.py), so the values
the writer caches agree with what Excel or LibreOffice compute to the last bit or two.
"""
from __future__ import annotations

import enum
from dataclasses import dataclass

import numpy as np


class Regime(enum.Enum):
    """The damping regime, by the sign of c² − 4mk; its value is the key of its words in
    templates/lang/<code>.toml [regime]."""

    UNDER = "under"  # c² < 4mk: the mass oscillates (the paper's case)
    CRITICAL = "critical"
    OVER = "over"


class Sampling(enum.Enum):
    """Why a Δt cannot show the motion; its value is the key of its words in [warning]."""

    COARSE = "coarse"  # too few rows a period (or a decay time)
    SHORT = "short"  # the table ends before the motion shows

CRITICAL_BAND = 1e-12
"""c² − 4mk counts as 0 (critical damping) when |c² − 4mk| ≤ CRITICAL_BAND·4mk.

Inside the band the sign of c² − 4mk is round-off: Gnumeric, which computes in extended
precision, and LibreOffice, Excel and NumPy, which compute in double, can get opposite signs
for the same inputs (2.2e-19 against 0 for m = 1000, c = 2, k = 0.001). The band puts every
program on the same side; the critical form then differs from the exact motion by at most about
CRITICAL_BAND·(αt)²·e^(−αt) ≤ 0.6·CRITICAL_BAND of the motion's scale.
"""


def discriminant(m: float, c: float, k: float) -> float:
    """c² − 4mk, taken as 0 within CRITICAL_BAND of 4mk: negative when the mass oscillates (the
    paper's case), zero at critical damping. Written c·c, not c², as the sheet writes it:
    LibreOffice's c^2 is #NUM! when the square underflows."""
    d = c * c - 4 * m * k
    return 0.0 if abs(d) <= CRITICAL_BAND * 4 * m * k else d


def regime(m: float, c: float, k: float) -> Regime:
    """The damping regime: the sign of c² − 4mk."""
    d = discriminant(m, c, k)
    return Regime.UNDER if d < 0 else Regime.CRITICAL if d == 0 else Regime.OVER


def omega(m: float, c: float, k: float) -> float:
    """Damped angular frequency ω = √(4mk − c²)/(2m) (eq. 8); 0 when the mass does not oscillate."""
    return float(np.sqrt(4 * m * k - c * c) / (2 * m)) if discriminant(m, c, k) < 0 else 0.0


def alpha(m: float, c: float) -> float:
    """Decay rate α = c/(2m) (eq. 8)."""
    return c / (2 * m)


def omega0(m: float, k: float) -> float:
    """Undamped natural frequency √(k/m)."""
    return np.sqrt(k / m)


def zeta(m: float, c: float, k: float) -> float:
    """Damping ratio c/(2√(mk)): below 1 oscillates, 1 critical, above 1 over-damped."""
    return c / (2 * np.sqrt(m * k))


def beta(m: float, c: float, k: float) -> float:
    """β = √(c² − 4mk)/(2m), half the gap between the two real roots; 0 unless over-damped."""
    return np.sqrt(max(discriminant(m, c, k), 0)) / (2 * m)


def roots(m: float, c: float, k: float) -> tuple[float, float]:
    """The real roots λ1 = −α + β and λ2 = −α − β, both negative when over-damped.

    λ1 is written −2k/(c + 2mβ), equal to −α + β but free of cancellation when β ≈ α, and
    λ2 = −(c + 2mβ)/(2m): from m, c, k and β alone, as the sheet writes them.
    Defined only when c² ≥ 4mk (under-damped roots are complex).
    """
    if discriminant(m, c, k) < 0:
        raise ValueError("under-damped: the roots are complex")
    s = c + 2 * m * beta(m, c, k)
    return -2 * k / s, -s / (2 * m)


def decay_time(m: float, c: float, k: float) -> float:
    """1/|λ1|, the time the slower exponential takes to fall by e (critical or over-damped)."""
    return -1 / roots(m, c, k)[0]


def period(m: float, c: float, k: float) -> float | None:
    """2π/ω = 4πm/√(4mk − c²) when the mass oscillates, else None."""
    d = discriminant(m, c, k)
    return float(4 * np.pi * m / np.sqrt(-d)) if d < 0 else None


ROWS_PER_PERIOD = 10  # fewer rows a period draw a false curve (aliasing)
ROWS_PER_DECAY = 2  # a decay faster than two rows is gone by the third
TABLE_FRACTION = 4  # a table shorter than a quarter of a period (or decay time) shows no motion
DECAYED = 3  # … unless it outlasts the decay: e^(−3) is 5 % of the start


def sampling_problem(m: float, c: float, k: float, dt: float, t_end: float) -> Sampling | None:
    """COARSE when Δt cannot show the motion, SHORT when the table ends before it shows,
    else None; None too for a table that ends at 0 (the exercise's empty t column). The sheet's
    warning cell writes the same tests as a formula (sheets/mass_spring.py)."""
    if t_end == 0:
        return None
    T = period(m, c, k)
    if T is not None:
        if T < ROWS_PER_PERIOD * dt:
            return Sampling.COARSE
        if t_end < T / TABLE_FRACTION and t_end * c < DECAYED * 2 * m:  # α·t_end < DECAYED
            return Sampling.SHORT
        return None
    tau = decay_time(m, c, k)
    if tau < ROWS_PER_DECAY * dt:
        return Sampling.COARSE
    if t_end < tau / TABLE_FRACTION:
        return Sampling.SHORT
    return None


def energy_bounds(m: float, k: float, u0: float, v0: float) -> tuple[float, float]:
    """|u(t)| ≤ √(u0² + m·v0²/k) and |v(t)| ≤ √(v0² + k·u0²/m) in every regime: the energy
    ½mv² + ½ku² never grows, so neither term exceeds its value at t = 0."""
    return np.sqrt(u0 * u0 + m * v0 * v0 / k), np.sqrt(v0 * v0 + k * u0 * u0 / m)


def times(dt: float, rows: int) -> np.ndarray:
    """t = 0, Δt, 2Δt, … (`rows` times) accumulated row by row, as the sheet fills the t column
    down (each row the one above plus Δt)."""
    return np.concatenate(([0.0], np.cumsum(np.full(rows - 1, dt))))


HYPERBOLIC_LIMIT = 1.0
"""Over-damped rows with βt below this use cosh/sinh (no cancellation as β → 0), the others the
two exponentials (no overflow as βt grows): each form where it is accurate."""


def motion(m, c, k, u0, v0, t) -> tuple[np.ndarray, np.ndarray]:
    """Displacement u(t) and velocity v(t) = u'(t) for u(0) = u0, u'(0) = v0, in every regime.

    Under-damped: eq. 13, u = [u0 cos ωt + (u0α + v0)/ω · sin ωt] e^(−αt).
    Critical:     u = [u0 + (u0α + v0) t] e^(−αt).
    Over-damped:  eq. 13 with cos → cosh, sin → sinh and ω → β while βt < 1; beyond, the same
                  written with e^(λ1 t) and e^(λ2 t), whose exponents are both negative, so
                  nothing overflows.
    """
    t = np.asarray(t, dtype=float)
    a = alpha(m, c)
    d = discriminant(m, c, k)
    w02 = k / m
    if d < 0:
        w = omega(m, c, k)
        cos, sin, decay = np.cos(w * t), np.sin(w * t), np.exp(-a * t)
        u = (u0 * cos + (u0 * a + v0) / w * sin) * decay
        v = (v0 * cos - (w02 * u0 + a * v0) / w * sin) * decay
    elif d == 0:
        decay = np.exp(-a * t)
        u = (u0 + (u0 * a + v0) * t) * decay
        v = (v0 - (u0 * a + v0) * a * t) * decay
    else:
        b = beta(m, c, k)
        l1, l2 = roots(m, c, k)
        near = b * t < HYPERBOLIC_LIMIT
        bt = np.where(near, b * t, 0.0)  # cosh/sinh only where they are used: no overflow
        ch, sh, decay = np.cosh(bt), np.sinh(bt), np.exp(-a * t)
        e1, e2 = np.exp(l1 * t), np.exp(l2 * t)  # (e1 + e2)/2 = cosh(βt)·e^(−αt)
        u = np.where(near, (u0 * ch + (u0 * a + v0) / b * sh) * decay,
                     u0 * (e1 + e2) / 2 + (u0 * a + v0) * (e1 - e2) / (2 * b))
        v = np.where(near, (v0 * ch - (w02 * u0 + a * v0) / b * sh) * decay,
                     v0 * (e1 + e2) / 2 - (w02 * u0 + a * v0) * (e1 - e2) / (2 * b))
    return u, v


@dataclass(frozen=True)
class Spring:
    """The spring drawing of paper section 4 at displacement u (figures 8–11)."""

    u: float
    L0: float
    S: float
    N: int
    Ls: float
    Sy: float
    theta: float
    Sx: float
    x: np.ndarray  # the N + 5 vertices n = 0..N+4
    y: np.ndarray


def spring(u: float, L0: float, S: float, N: int) -> Spring:
    """Geometry of the spring whose free end is displaced by u.

    Ls = (L0 − u) − 3·L0/20, Sy = Ls/(N+1), θ = asin(Sy/S), Sx = S·cos θ (θ clamped to ±π/2 when
    |Sy| > S, so a displacement beyond the drawable range draws a straight spring, not an error).
    Vertex 0 is the mass at (0, u), vertex 1 (0, L0/10 + u), vertices 2..N+2 zig-zag at x = ±Sx/2, Sy apart,
    vertex N+3 (0, 0.95·L0) and vertex N+4 (0, L0), the fixed end.
    """
    Ls = (L0 - u) - 3 * L0 / 20
    Sy = Ls / (N + 1)
    theta = float(np.arcsin(max(-1.0, min(1.0, Sy / S))))  # clamped: a straight spring, not #NUM!
    Sx = S * np.cos(theta)
    x = np.zeros(N + 5)
    y = np.zeros(N + 5)
    y[0] = u
    y[1] = L0 / 10 + u
    x[2] = Sx / 2
    y[2] = L0 / 10 + u + Sy / 2
    for j in range(3, N + 3):  # filled down like the sheet: each row from the one above
        x[j] = -x[j - 1]
        y[j] = y[j - 1] + Sy
    y[N + 3] = 0.95 * L0
    y[N + 4] = L0
    return Spring(u, L0, S, N, Ls, Sy, theta, float(Sx), x, y)


# -- marching methods: each a row-to-row recurrence a student can write ---------------

CAP = 1e100
"""Each step's u and v are kept within ±CAP, as the sheet's MAX(-1E+100, MIN(1E+100, …)) keeps
them: explicit Euler grows by √(1 + (ωΔt)²) a step and would overflow to #NUM! in a 501-row
table. Below the cap nothing changes; a method that reached it is flagged "unstable"."""


@dataclass(frozen=True)
class March:
    """One method's table: u, v and the energy ½mv² + ½ku² at each row; for RK4 also its four
    stages' accelerations (k1…k4 of v; those of u are v-values)."""

    u: np.ndarray
    v: np.ndarray
    energy: np.ndarray
    stages: tuple[np.ndarray, ...] = ()

    @property
    def capped(self) -> bool:
        """Whether u or v reached ±CAP: the method is unstable at this Δt."""
        return bool(np.max(np.abs(self.u)) >= CAP or np.max(np.abs(self.v)) >= CAP)


def capped(x: float) -> float:
    """x kept within ±CAP, as MAX(-CAP, MIN(CAP, x)) computes it."""
    return max(-CAP, min(CAP, x))


def _acceleration(m, c, k, u, v):
    """a = −(c·v + k·u)/m, eq. 4 solved for u″."""
    return -(c * v + k * u) / m


def _march(u0, v0, rows, step) -> tuple[np.ndarray, np.ndarray, list]:
    """Fill the rows as the sheet fills down, each from the row above; a row's stages (RK4's)
    are its own, the last row's included."""
    u, v = np.zeros(rows), np.zeros(rows)
    u[0], v[0] = u0, v0
    stages = []
    for n in range(rows):
        u_next, v_next, ks = step(u[n], v[n])
        stages.append(ks)
        if n + 1 < rows:
            u[n + 1], v[n + 1] = u_next, v_next
    return u, v, stages


def _table(m, k, u, v, stages=()) -> March:
    energy = 0.5 * m * v * v + 0.5 * k * u * u  # at most ~1e205 J: u, v are capped at 1e100
    return March(u, v, energy, stages)


def euler(m, c, k, u0, v0, dt, rows) -> March:
    """Explicit Euler: u₊ = u + Δt·v, v₊ = v + Δt·a(u, v), both from the row above."""
    def step(u, v):
        return capped(u + dt * v), capped(v + dt * _acceleration(m, c, k, u, v)), ()
    u, v, _ = _march(u0, v0, rows, step)
    return _table(m, k, u, v)


def euler_cromer(m, c, k, u0, v0, dt, rows) -> March:
    """Semi-implicit Euler (Euler–Cromer): v₊ = v + Δt·a(u, v) first, then u₊ = u + Δt·v₊."""
    def step(u, v):
        v_next = capped(v + dt * _acceleration(m, c, k, u, v))
        return capped(u + dt * v_next), v_next, ()
    u, v, _ = _march(u0, v0, rows, step)
    return _table(m, k, u, v)


def rk4(m, c, k, u0, v0, dt, rows) -> March:
    """Classical Runge–Kutta: four stages a row, k1…k4 (u's stages are v-values, v's the
    accelerations), then u₊ = u + Δt/6·(k1u + 2k2u + 2k3u + k4u) and likewise v₊."""
    h = dt / 2

    def step(u, v):
        k1u, k1v = v, _acceleration(m, c, k, u, v)
        k2u, k2v = v + h * k1v, _acceleration(m, c, k, u + h * k1u, v + h * k1v)
        k3u, k3v = v + h * k2v, _acceleration(m, c, k, u + h * k2u, v + h * k2v)
        k4u, k4v = v + dt * k3v, _acceleration(m, c, k, u + dt * k3u, v + dt * k3v)
        return (capped(u + dt / 6 * (k1u + 2 * k2u + 2 * k3u + k4u)),
                capped(v + dt / 6 * (k1v + 2 * k2v + 2 * k3v + k4v)), (k1v, k2v, k3v, k4v))

    u, v, stages = _march(u0, v0, rows, step)
    ks = np.array(stages, dtype=float).T
    return _table(m, k, u, v, tuple(ks))
