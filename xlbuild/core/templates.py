"""Where templates/ is (the layout, the ranges, the languages, the VBA source: data, not code),
installed beside the package as xlbuild/templates or, in a source checkout, beside xlbuild/."""
from __future__ import annotations

import tomllib
from pathlib import Path

_PACKAGE = Path(__file__).resolve().parents[1]
TEMPLATES = _PACKAGE / "templates"
if not TEMPLATES.is_dir():  # source checkout / editable install: templates/ beside the package
    TEMPLATES = _PACKAGE.parent / "templates"


def read_toml(name: str) -> dict:
    """The TOML file templates/`name` ('layout.toml', 'lang/en.toml')."""
    with open(TEMPLATES / name, "rb") as f:
        return tomllib.load(f)
