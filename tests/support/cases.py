"""Parameter sets the tests run through: every damping regime, the paper's figures, the edges.

Each case is (id, params); params are keyword arguments of xlbuild.core.params.Params. The
figures' inputs are the paper's (tests/data/figures.toml); the over-damped case is the one the
parameter studies show (templates/studies.toml, checked against the paper by test_paper_figures.py).
"""
import tomllib
from pathlib import Path

from xlbuild.core.studies import studies

FIGURES = tomllib.loads((Path(__file__).resolve().parents[1] / "data" / "figures.toml").read_text())
FIG2 = dict(FIGURES["figure2"]["inputs"])
FIG3 = dict(FIGURES["figure3"]["inputs"])
OVER_DAMPED = studies()["overdamped_c3sqrtmk"]


CASES = {
    "figure2": FIG2,
    "figure3": FIG3,
    "undamped c=0": dict(m=1.9, c=0, k=51, u0=5, v0=1.6, dt=0.04),
    "critical exact m=1 c=2 k=1": dict(m=1, c=2, k=1, u0=1.5, v0=-2, dt=0.04),
    "critical exact m=2 c=8 k=8": dict(m=2, c=8, k=8, u0=-1, v0=3, dt=0.02),
    "just under critical": dict(m=1, c=2 * (1 - 1e-6), k=1, u0=1.5, v0=-2, dt=0.04),
    "just over critical": dict(m=1, c=2 * (1 + 1e-6), k=1, u0=1.5, v0=-2, dt=0.04),
    "over c=3*sqrt(mk)": dict(FIG2, c=OVER_DAMPED["c"]),
    "strongly over m=0.1 c=10 k=1": dict(m=0.1, c=10, k=1, u0=1.9, v0=1.6, dt=0.04),
    "stiff fast m=0.001 k=1e5 dt=1": dict(m=0.001, c=0.001, k=100000, u0=1, v0=1, dt=1),
    "heaviest over m=0.001 c=1000 k=0.001": dict(m=0.001, c=1000, k=0.001, u0=100, v0=-1000, dt=1),
}

# which regime each case must land in, checked against c² vs 4mk by hand
REGIMES = {
    "figure2": "under-damped",
    "figure3": "under-damped",
    "undamped c=0": "under-damped",
    "critical exact m=1 c=2 k=1": "critically damped",
    "critical exact m=2 c=8 k=8": "critically damped",
    "just under critical": "under-damped",
    "just over critical": "over-damped",
    "over c=3*sqrt(mk)": "over-damped",
    "strongly over m=0.1 c=10 k=1": "over-damped",
    "stiff fast m=0.001 k=1e5 dt=1": "under-damped",
    "heaviest over m=0.001 c=1000 k=0.001": "over-damped",
}
