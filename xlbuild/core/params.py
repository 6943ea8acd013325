"""The model's inputs: defaults, units and allowed ranges, read from templates/parameters.toml.

Validation lives here so the CLI, the library API and the class-set builder all refuse the same
inputs with the same one-line message.
"""
from __future__ import annotations

import math
import numbers
import re
from dataclasses import dataclass, fields

from .errors import ParameterError
from .strangers import shown
from .templates import read_toml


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
    raw = read_toml("parameters.toml")
    return {name: Spec(name=name, **{k: v for k, v in d.items()}) for name, d in raw.items()}


SPECS: dict[str, Spec] = _load_specs()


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
    x = number(value)
    if x is None or not math.isfinite(x) or not spec.min <= x <= spec.max:
        raise ParameterError(f"{want}; got {shown(value)}")
    return x


# Plain ASCII decimal or exponent form. float() also takes '５', '٣', '1_0', ' 5 ', 'nan' and
# 'infinity'; [0-9], not \d, which matches any Unicode digit.
NUMBER = re.compile(r"[+-]?([0-9]+\.?[0-9]*|\.[0-9]+)([eE][+-]?[0-9]+)?")


def number(value: object) -> float | None:
    """`value` as a float, or None: a real number (not a bool) as it is, a string only if it
    matches NUMBER, so the CLI and the library accept the same spellings."""
    if isinstance(value, str):
        return float(value) if NUMBER.fullmatch(value) else None
    if isinstance(value, numbers.Real) and not isinstance(value, bool):
        try:
            return float(value)
        except OverflowError:  # an int too large for a float: out of every range
            return math.inf
    return None
