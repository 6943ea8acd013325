"""The texts the workbook shows, by name, from templates/lang/en.toml (labels are the layout's,
the exercise's texts exercise.toml's): no sentence a student reads is written in the code."""
from __future__ import annotations

import tomllib

from .params import TEMPLATES


def _load(lang: str = "en") -> dict[str, dict[str, str]]:
    with open(TEMPLATES / "lang" / f"{lang}.toml", "rb") as f:
        return tomllib.load(f)


TEXT = _load()
REGIME, WARNING, CHARTS = TEXT["regime"], TEXT["warning"], TEXT["charts"]
