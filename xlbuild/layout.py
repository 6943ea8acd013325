"""Where each quantity lives in the workbook, read from templates/layout.toml.

The layout knows cells, not physics: sheet modules ask it for an address by name
(``MASS_SPRING.ref("m")`` is ``"$C$4"``) so that moving a cell is a one-line change of data.
"""
from __future__ import annotations

import tomllib
from dataclasses import dataclass

from .address import absolute
from .params import TEMPLATES


@dataclass(frozen=True)
class Table:
    """A block of columns filled down over a fixed run of rows."""

    header_row: int
    first_row: int
    rows: int
    columns: dict[str, str]

    @property
    def last_row(self) -> int:
        return self.first_row + self.rows - 1

    def cell(self, name: str, i: int) -> str:
        """The cell of column `name` in the table's i-th row (i = 0 is the first row)."""
        return f"{self.columns[name]}{self.first_row + i}"

    def span(self, name: str) -> str:
        """The whole column, e.g. 'B13:B513'."""
        col = self.columns[name]
        return f"{col}{self.first_row}:{col}{self.last_row}"


@dataclass(frozen=True)
class SheetLayout:
    name: str
    cells: dict[str, str]
    labels: dict[str, str]
    tables: dict[str, Table]
    constants: dict[str, dict]

    def ref(self, name: str) -> str:
        """Absolute address of a named cell, as formulas quote it: '$C$4'."""
        return absolute(self.cells[name])

    def qualified(self, name: str) -> str:
        """Sheet-qualified absolute address, for formulas on other sheets: 'MassSpring!$C$4'."""
        return f"{self.name}!{self.ref(name)}"


def _load() -> dict[str, SheetLayout]:
    with open(TEMPLATES / "layout.toml", "rb") as f:
        raw = tomllib.load(f)
    sheets = {}
    for key, d in raw.items():
        tables, constants = {}, {}
        for sub, v in d.items():
            if isinstance(v, dict) and "first_row" in v:
                cols = {k: c for k, c in v.items() if isinstance(c, str)}
                tables[sub] = Table(v["header_row"], v["first_row"], v.get("rows", 0), cols)
            elif isinstance(v, dict) and sub not in ("cells", "labels"):
                constants[sub] = v
        sheets[key] = SheetLayout(d["name"], d.get("cells", {}), d.get("labels", {}), tables, constants)
    return sheets


SHEETS = _load()
MASS_SPRING = SHEETS["mass_spring"]
