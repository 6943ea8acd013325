"""Each student's parameters for a class set: drawn from (seed, student id)
alone, so adding or removing a student changes nobody else's; inside the ranges and the regime
of a config (templates/class.toml by default), rounded to steps a student can type; a roster's
own m, c, k, u0, v0 or dt columns override them. Every variant is checked before it is used.
"""
from __future__ import annotations

import hashlib
import math
import random
import tomllib
from dataclasses import dataclass
from pathlib import Path

from ..build import sliders
from ..core import model
from ..core.errors import ParameterError, VariantError
from ..core.layout import MASS_SPRING
from ..core.params import Params, check
from ..core.strangers import shown
from ..core.templates import TEMPLATES
from ..core.texts import EN

INPUTS = ("m", "c", "k", "u0", "v0", "dt")
DRAWN = ("m", "k", "zeta", "u0", "v0", "dt")  # in this order: c follows from ζ, m and k


@dataclass(frozen=True)
class Config:
    """Ranges and steps by input name, and the regime every variant must have."""

    regime: model.Regime
    ranges: dict[str, tuple[float, float, float]]  # name -> (min, max, step)
    key_times: tuple[float, ...] = (0.2, 0.4, 1.0, 2.0)  # s: where key.csv gives u and v


def load_config(path: str | Path | None = None) -> Config:
    """The config at `path` (a TOML file like templates/class.toml), or the default."""
    path = Path(path) if path else TEMPLATES / "class.toml"
    try:
        with open(path, "rb") as f:
            raw = tomllib.load(f)
    except (OSError, tomllib.TOMLDecodeError) as e:
        raise VariantError(f"{path}: cannot read the config: {e}") from None
    names = {EN.regime(r): r for r in model.Regime}  # the config's words: English
    if raw.get("regime") not in names:
        raise VariantError(f"{path}: regime must be one of {', '.join(names)}")
    ranges = {}
    for name in DRAWN:
        spec = raw.get(name, {})
        try:
            lo, hi, step = float(spec["min"]), float(spec["max"]), float(spec["step"])
        except (KeyError, TypeError, ValueError):
            raise VariantError(f"{path}: [{name}] needs min, max and step numbers") from None
        if not (math.isfinite(lo) and math.isfinite(hi) and lo <= hi and step > 0):
            raise VariantError(f"{path}: [{name}] must have min <= max and step > 0")
        ranges[name] = (lo, hi, step)
    c_step = float(raw.get("c", {}).get("step", 0.1))
    if not c_step > 0:
        raise VariantError(f"{path}: [c] step must be > 0")
    ranges["c"] = (0.0, math.inf, c_step)
    times = raw.get("key_times", Config.key_times)
    if not (isinstance(times, list | tuple) and 1 <= len(times) <= 10
            and all(isinstance(t, int | float) and 0 <= t <= 1e6 for t in times)):
        raise VariantError(f"{path}: key_times must be a list of 1 to 10 times in seconds, 0 or more")
    return Config(names[raw["regime"]], ranges, tuple(float(t) for t in times))


def _grid(rng: random.Random, lo: float, hi: float, step: float) -> float:
    """A value of lo, lo + step, … ≤ hi, uniformly, rounded to the step's decimals."""
    n = int(math.floor((hi - lo) / step + 1e-9))
    decimals = max(0, -math.floor(math.log10(step)) + (0 if float(step).is_integer() else 1))
    return round(lo + rng.randint(0, n) * step, decimals)


def _rng(seed: int, student_id: str) -> random.Random:
    digest = hashlib.sha256(f"{seed}\x00{student_id}".encode()).digest()
    return random.Random(int.from_bytes(digest[:16], "big"))


def draw(seed: int, student_id: str, config: Config) -> Params:
    """The student's parameters: the same for the same (seed, id, config), whoever else is in
    the roster. A draw with a problem (a mass at rest, a Δt too coarse for its period, the
    wrong regime) is drawn again from the same stream, so the result stays determined."""
    rng = _rng(seed, student_id)
    for _ in range(ATTEMPTS):
        value = {name: _grid(rng, *config.ranges[name]) for name in DRAWN}
        c = 2 * value["zeta"] * math.sqrt(value["m"] * value["k"])
        c_step = config.ranges["c"][2]
        p = Params(m=value["m"], c=round(round(c / c_step) * c_step, 6), k=value["k"],
                   u0=value["u0"], v0=value["v0"], dt=value["dt"])
        if (p.u0 or p.v0) and not problems(p, config):
            return p
    raise VariantError(f"student {student_id!r}: no valid parameters in {ATTEMPTS} draws: "
                       "widen the config's ranges")


ATTEMPTS = 1000


def with_overrides(p: Params, overrides: dict[str, str], where: str) -> Params:
    """`p` with a roster row's own m, c, k, u0, v0, dt (an empty cell keeps the drawn value);
    `where` names the row in the message of a bad one."""
    values = {}
    for name in INPUTS:
        text = (overrides.get(name) or "").strip()
        if text:
            try:
                values[name] = check(name, text)
            except ParameterError as e:
                raise VariantError(f"{where}: column {name}: {e}") from None
    return Params(**{**vars(p), **values})


def problems(p: Params, config: Config) -> list[str]:
    """Why a variant cannot be handed out (empty when it can): its regime, a scroll bar that
    could not hold a value, a Δt that cannot show the motion, a spring that cannot be drawn at
    some time of the table, an input outside the CLI's range."""
    out = []
    for name in INPUTS:
        try:
            check(name, getattr(p, name))
        except ParameterError as e:
            out.append(str(e))
    if out:
        return out
    for name in ("m", "c", "k", "u0", "v0"):
        bar = sliders.SPEC["mass_spring"][name]
        if not bar["min"] <= getattr(p, name) <= bar["max"]:
            out.append(f"{name} = {shown(getattr(p, name))} is outside its scroll bar's "
                       f"{shown(bar['min'])} to {shown(bar['max'])}")
    regime = model.regime(p.m, p.c, p.k)
    if regime != config.regime:
        out.append(f"regime {EN.regime(regime)}, not {EN.regime(config.regime)}")
    held = sliders.plan("mass_spring", {**vars(p), "time": 0})
    out += [f"{s.key} = {shown(getattr(p, s.key))} has no scroll-bar position" for s in held if not s.holds]
    t = model.times(p.dt, MASS_SPRING.tables["table"].rows)
    problem = model.sampling_problem(p.m, p.c, p.k, p.dt, float(t[-1]))
    if problem:
        out.append(EN.warning(problem))
    return out + _spring_problems(model.motion(p.m, p.c, p.k, p.u0, p.v0, t)[0])


def _spring_problems(u) -> list[str]:
    """The spring of figure 9 is drawn while its coiled length Ls is positive (the mass has not
    passed the fixed end) and its pitch Sy at most the wire's S (not pulled straight)."""
    geo = MASS_SPRING.constants["spring"]
    top, bottom = (model.spring(float(x), geo["L0"], geo["S"], geo["N"]) for x in (u.max(), u.min()))
    if top.Ls <= 0:
        return [f"u reaches {top.u:.3g} m: the mass would pass the spring's fixed end"]
    if bottom.Sy > bottom.S:
        return [f"u reaches {bottom.u:.3g} m: the spring would be pulled straight"]
    return []
