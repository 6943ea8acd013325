"""The model's inputs: defaults, units and allowed ranges, read from templates/parameters.toml.

Validation lives here so the CLI, the library API and the class-set builder all refuse the same
inputs with the same one-line message.
"""
from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, fields
from pathlib import Path

TEMPLATES = Path(__file__).resolve().parent / "templates"
if not TEMPLATES.is_dir():  # source checkout / editable install: templates/ beside the package
    TEMPLATES = Path(__file__).resolve().parent.parent / "templates"


@dataclass(frozen=True)
class Spec:
    """One input: its option name, meaning, default, unit and closed range [min, max]."""

    name: str
    label: str
    default: float
    unit: str
    min: float
    max: float

    def describe_range(self) -> str:
        if math.isinf(self.min) and math.isinf(self.max):
            return "any finite value"
        return f"{_fmt(self.min)} to {_fmt(self.max)} {self.unit}".rstrip()

    def requirement(self) -> str:
        """What a value must be, as the error message says it: 'a number from 0 to 1000 kg'."""
        if math.isinf(self.min) and math.isinf(self.max):
            return f"a finite number of {self.unit}" if self.unit else "a finite number"
        return f"a number from {self.describe_range()}"


def _fmt(x: float) -> str:
    return f"{x:g}"


def _load_specs() -> dict[str, Spec]:
    with open(TEMPLATES / "parameters.toml", "rb") as f:
        raw = tomllib.load(f)
    return {name: Spec(name=name, **{k: v for k, v in d.items()}) for name, d in raw.items()}


SPECS: dict[str, Spec] = _load_specs()


class ParameterError(ValueError):
    """A value outside its allowed range; the message is one line naming the option and range."""


@dataclass(frozen=True)
class Params:
    """Mass m, damping c, stiffness k, initial conditions u0, v0 and time step dt (SI units);
    the TimeState view: angles θv, θu, θt in degrees and the time-scale factor s."""

    m: float = SPECS["m"].default
    c: float = SPECS["c"].default
    k: float = SPECS["k"].default
    u0: float = SPECS["u0"].default
    v0: float = SPECS["v0"].default
    dt: float = SPECS["dt"].default
    theta_v: float = SPECS["theta_v"].default  # the TimeState view, in degrees
    theta_u: float = SPECS["theta_u"].default
    theta_t: float = SPECS["theta_t"].default
    time_scale: float = SPECS["time_scale"].default  # 0: automatic (sheets/time_state.py)

    def __post_init__(self) -> None:
        for f in fields(self):
            object.__setattr__(self, f.name, check(f.name, getattr(self, f.name)))


def check(name: str, value: object) -> float:
    """Return `value` as a float if it is a finite number inside SPECS[name]'s range."""
    spec = SPECS[name]
    want = f"--{name.replace('_', '-')} ({spec.label}) must be {spec.requirement()}"
    try:
        x = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise ParameterError(f"{want}; got {value!r}") from None
    if not math.isfinite(x) or not spec.min <= x <= spec.max:
        raise ParameterError(f"{want}; got {value}")
    return x
