"""Where each quantity lives in the workbook, read from templates/layout.toml.

The layout knows cells, not physics: sheet modules ask it for an address by name
(``MASS_SPRING.ref("m")`` is ``"$C$4"``) so that moving a cell is a one-line change of data.
"""
from __future__ import annotations

import tomllib
from dataclasses import dataclass

from .address import absolute
from .templates import TEMPLATES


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
    """One sheet's places: named cells, labels (symbols) and the cells of its words and notes,
    label styles, tables, the cells each scroll bar covers, the print area, column widths, and
    constants (the spring's geometry)."""

    name: str
    cells: dict[str, str]
    labels: dict[str, str]  # cell -> symbol, the same in every language ("m=")
    texts: dict[str, str | list[str]]  # name -> cell(s) of a word, texts.Texts gives its text
    notes: dict[str, str]  # name -> cell of an italic note
    tables: dict[str, Table]
    constants: dict[str, dict]
    scroll_bars: dict[str, str]  # name of the driven cell -> the range the bar covers
    print_area: str
    column_widths: dict[str, float]
    label_styles: dict[str, str]  # label cell -> a styles.STYLES key, where not "label"

    def ref(self, name: str) -> str:
        """Absolute address of a named cell, as formulas quote it: '$C$4'."""
        return absolute(self.cells[name])

    def qualified(self, name: str) -> str:
        """Sheet-qualified absolute address, for formulas on other sheets: 'MassSpring!$C$4'."""
        return f"{self.name}!{self.ref(name)}"

    def label_style(self, cell: str) -> str:
        return self.label_styles.get(cell, "label")


SECTIONS = ("cells", "labels", "texts", "notes", "scroll_bars", "page", "column_widths", "styles")


def _sheet(d: dict) -> SheetLayout:
    tables, constants = {}, {}
    for sub, v in d.items():
        if isinstance(v, dict) and "first_row" in v:
            cols = {k: c for k, c in v.items() if isinstance(c, str) and k != "same_rows_as"}
            tables[sub] = Table(v.get("header_row", v["first_row"] - 1), v["first_row"],
                                v.get("rows", 0), cols)
        elif isinstance(v, dict) and sub not in SECTIONS:
            constants[sub] = v
    styles = {cell: style for style, cells in d.get("styles", {}).items() for cell in cells}
    return SheetLayout(d["name"], d.get("cells", {}), d.get("labels", {}), d.get("texts", {}),
                       d.get("notes", {}), tables, constants,
                       d.get("scroll_bars", {}), d["page"]["print_area"],
                       d.get("column_widths", {}), styles)


def load(path=None) -> dict[str, SheetLayout]:
    """The sheets of templates/layout.toml (or of another layout file), by key."""
    with open(path or TEMPLATES / "layout.toml", "rb") as f:
        raw = tomllib.load(f)
    for d in raw.values():  # a table running beside another: same_rows_as = "sheet.table"
        for v in d.values():
            if isinstance(v, dict) and "same_rows_as" in v:
                sheet, table = v["same_rows_as"].split(".")
                v["rows"] = raw[sheet][table]["rows"]
    return {key: _sheet(d) for key, d in raw.items()}


SHEETS = load()
MASS_SPRING = SHEETS["mass_spring"]
