"""Sheet modules: each turns parameters into cells, a formula text and its cached value apiece."""
from __future__ import annotations

from dataclasses import dataclass, field

from ..layout import split_cell


def col_index(col: str) -> int:
    """'A' -> 0, 'AB' -> 27."""
    n = 0
    for ch in col:
        n = n * 26 + ord(ch) - 64
    return n - 1


def rc(cell: str) -> tuple[int, int]:
    """'C4' -> (3, 2), XlsxWriter's zero-based (row, col)."""
    col, row = split_cell(cell)
    return row - 1, col_index(col)


@dataclass(frozen=True, slots=True)
class Cell:
    """One cell to write: a number, a text, or a formula ('=…') with the value it computes."""

    row: int
    col: int
    content: float | str
    value: float | str | None = None  # the cached result of a formula
    style: str | None = None  # a key of workbook.STYLES

    @property
    def is_formula(self) -> bool:
        return isinstance(self.content, str) and self.content.startswith("=")


@dataclass
class Sheet:
    """The cells of one worksheet plus the arrays charts and other sheets need."""

    name: str
    cells: list[Cell] = field(default_factory=list)
    data: dict = field(default_factory=dict)

    def put(self, cell: str, content, value=None, style=None) -> None:
        r, c = rc(cell)
        self.cells.append(Cell(r, c, content, value, style))
