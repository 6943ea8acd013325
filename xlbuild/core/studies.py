"""The paper's parameter studies (section 5: figures 13-15, and an over-damped case), as
templates/studies.toml lists them: one list for the example, the docs' pictures and the tests."""
from __future__ import annotations

import math

from .templates import read_toml


def studies() -> dict[str, dict[str, float]]:
    """Name ('figure13a_k8', …) -> the study's inputs m, c, k, u0, v0 (keywords of Params): the
    base's (figure 2) with the study's own; a damping ratio zeta stands for c = 2·zeta·√(mk)."""
    raw = read_toml("studies.toml")
    out = {}
    for name, changes in raw["study"].items():
        p = {**raw["base"], **changes}
        zeta = p.pop("zeta", None)
        if zeta is not None:
            p["c"] = 2 * zeta * math.sqrt(p["m"] * p["k"])
        out[name] = p
    return out
