"""The parameter sets of the sweep over everything the CLI accepts (issue 9): seeded random draws
over the whole range, the near-critical band on both sides, c = 0, the corners of the CLI's
ranges and of the scroll bars' ranges, Δt at both ends, and the reproducers of issue 9.

Each case is (id, params), params keyword arguments of xlbuild.params.Params. Nothing here is
computed by xlbuild: ranges are restated from templates/parameters.toml and controls.toml.
"""
from __future__ import annotations

import math
import random

M, C, K, U0, V0, DT = (0.001, 1000), (0, 1000), (0.001, 100000), (-100, 100), (-1000, 1000), (1e-4, 1)

# issue 9's reproducers, by what each one showed
REPRODUCERS = {
    "LibreOffice #NUM! in the energy (u, v underflow)":
        dict(m=0.1, c=1, k=100, u0=1.9, v0=1.6, dt=0.2),
    "Gnumeric turned exact critical over-damped (m=1000)":
        dict(m=1000, c=2, k=0.001, u0=0, v0=1000, dt=0.0001),
    "Gnumeric turned exact critical over-damped (m=0.001)":
        dict(m=0.001, c=20, k=100000, u0=-100, v0=0, dt=0.0001),
    "just over critical cancelled (c=2.000000002)":
        dict(m=1000, c=2.000000002, k=0.001, u0=0, v0=1000, dt=0.0001),
    "LibreOffice critical, cache over-damped (c=71.414...)":
        dict(m=5.1, c=71.41428428542858, k=250, u0=1.9, v0=1.6, dt=0.04),
    "c=1.999999998 moved onto critical":
        dict(m=1000, c=1.999999998, k=0.001, u0=0, v0=1000, dt=0.0001),
    "c=1e-11 moved to 0": dict(m=5.1, c=1e-11, k=250, u0=1.9, v0=1.6, dt=0.04),
    "m=5.1000000001 moved to 5.1": dict(m=5.1000000001, c=2.3, k=250, u0=1.9, v0=1.6, dt=0.04),
    "Δt coarser than the period": dict(m=1, c=0, k=1000, u0=1.9, v0=1.6, dt=0.2),
    "u0=10, the spring chart's edge": dict(m=5.1, c=2.3, k=250, u0=10, v0=1.6, dt=0.04),
}

OFFSETS = [10.0 ** -n for n in range(15, 2, -1)]  # 1e-15 … 1e-3
NEAR_BASES = [  # (m, k, u0, v0, dt): c_crit = 2√(mk) runs from 2 to 71
    (1000, 0.001, 0, 1000, 0.0001),
    (0.001, 100000, -100, 0, 0.0001),
    (5.1, 250, 1.9, 1.6, 0.04),
    (1, 1, 1.5, -2, 0.04),
    (0.37, 42, -3, 25, 0.01),
]


def _typed(x: float, rng: random.Random) -> float:
    """x as a teacher might type it: 2 to 6 significant digits, or all 17."""
    digits = rng.choice([2, 3, 4, 6, 17])
    return float(f"{x:.{digits}g}")


def _log_uniform(rng, lo, hi):
    return 10 ** rng.uniform(math.log10(lo), math.log10(hi))


def random_cases(n: int = 40, seed: int = 9) -> dict[str, dict]:
    rng = random.Random(seed)
    out = {}
    for i in range(n):
        m = _typed(_log_uniform(rng, *M), rng)
        k = _typed(_log_uniform(rng, *K), rng)
        if i % 2:  # damping by its ratio ζ, so every regime is drawn often
            c = min(2 * _log_uniform(rng, 1e-3, 30) * math.sqrt(m * k), C[1])
        else:
            c = rng.uniform(*C)
        p = dict(m=m, c=_typed(c, rng), k=k, u0=_typed(rng.uniform(*U0), rng),
                 v0=_typed(rng.uniform(*V0), rng), dt=_typed(_log_uniform(rng, *DT), rng))
        p = {key: min(max(v, lo), hi) for (key, v), (lo, hi) in
             zip(p.items(), (M, C, K, U0, V0, DT))}
        out[f"random {i}"] = p
    return out


def near_critical_cases() -> dict[str, dict]:
    out = {}
    for i, delta in enumerate(OFFSETS):
        for sign in (-1, 1):
            m, k, u0, v0, dt = NEAR_BASES[(2 * i + (sign > 0)) % len(NEAR_BASES)]
            c = 2 * math.sqrt(m * k) * (1 + sign * delta)
            out[f"critical{sign * delta:+.0e} m={m:g} k={k:g}"] = dict(m=m, c=c, k=k, u0=u0,
                                                                      v0=v0, dt=dt)
    return out


def corner_cases() -> dict[str, dict]:
    out = {}
    for m in M:
        for k in K:
            for c in C:
                for dt in DT:
                    u0, v0 = (U0[1], V0[0]) if (m == M[0]) ^ (dt == DT[0]) else (U0[0], V0[1])
                    out[f"corner m={m:g} c={c:g} k={k:g} dt={dt:g}"] = dict(
                        m=m, c=c, k=k, u0=u0, v0=v0, dt=dt)
    # the scroll bars' own corners (templates/controls.toml): m 0.1–20, c 0–150, k 0.1–500,
    # u0 ±10, v0 ±20, at the default Δt
    for m in (0.1, 20):
        for c in (0, 150):
            for k in (0.1, 500):
                out[f"bar corner m={m:g} c={c:g} k={k:g}"] = dict(
                    m=m, c=c, k=k, u0=10 if k == 500 else -10, v0=-20 if m == 20 else 20, dt=0.04)
    return out


def exact_cases() -> dict[str, dict]:
    return {
        "critical exact m=1 c=2 k=1": dict(m=1, c=2, k=1, u0=1.5, v0=-2, dt=0.04),
        "critical exact m=2 c=8 k=8": dict(m=2, c=8, k=8, u0=-1, v0=3, dt=0.02),
        "undamped c=0 fastest m=0.001 k=1e5 dt=1": dict(m=0.001, c=0, k=100000, u0=100, v0=1000, dt=1),
        "undamped c=0 slowest m=1000 k=0.001": dict(m=1000, c=0, k=0.001, u0=-100, v0=1, dt=1),
        "undamped c=0 figure 2": dict(m=5.1, c=0, k=250, u0=1.9, v0=1.6, dt=0.04),
        "at rest u0=0 v0=0": dict(m=5.1, c=2.3, k=250, u0=0, v0=0, dt=0.04),
        "tiny damping c=1e-300": dict(m=5.1, c=1e-300, k=250, u0=1.9, v0=1.6, dt=0.04),
        "tiny start u0=1e-200 v0=-1e-200": dict(m=5.1, c=2.3, k=250, u0=1e-200, v0=-1e-200, dt=0.04),
        "figure 2 dt=1e-4": dict(m=5.1, c=2.3, k=250, u0=1.9, v0=1.6, dt=0.0001),
        "figure 2 dt=1": dict(m=5.1, c=2.3, k=250, u0=1.9, v0=1.6, dt=1),
    }


SWEEP: dict[str, dict] = {**REPRODUCERS, **exact_cases(), **near_critical_cases(),
                          **corner_cases(), **random_cases()}
