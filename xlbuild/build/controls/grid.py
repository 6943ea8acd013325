"""The sheet's grid in pixels (column widths, row heights, as the sheet stores them) and where a
control lands on it: the cell corners of its anchors and the pixel box of its VML style.

Imports the standard library only (and this package's model).
"""

from __future__ import annotations

from .model import Button, Control, Corner, Placed, ScrollBar, cell, cells

MAX_COLUMNS = 16384


class Grid:
    """Column widths and row heights in pixels, from the attributes of the sheet's
    <sheetFormatPr>, <col> and <row> elements (each a dict, as a parser gives them)."""

    def __init__(self, sheet_format: dict[str, str], cols: list[dict[str, str]],
                 rows: list[dict[str, str]]):
        width = sheet_format.get("defaultColWidth")
        self.col_px = col_px(float(width)) if width else 64
        self.row_px = round(float(sheet_format.get("defaultRowHeight") or 15) * 4 / 3)
        self.cols: dict[int, int] = {}
        for col in cols:
            px = 0 if _hidden(col) else col_px(float(col.get("width") or 0))
            for i in range(int(col["min"]) - 1, min(int(col["max"]), MAX_COLUMNS)):
                self.cols[i] = px
        self.rows: dict[int, int] = {}
        for row in rows:
            if _hidden(row):
                self.rows[int(row["r"]) - 1] = 0
            elif row.get("ht"):
                self.rows[int(row["r"]) - 1] = round(float(row["ht"]) * 4 / 3)

    def x(self, col: int) -> int:
        """Pixels from the sheet's left edge to column ``col``'s."""
        return sum(self.cols.get(i, self.col_px) for i in range(col))

    def y(self, row: int) -> int:
        """Pixels from the sheet's top edge to row ``row``'s."""
        return sum(self.rows.get(i, self.row_px) for i in range(row))

    def col_at(self, x: int) -> tuple[int, int]:
        """(column, pixels into it) of the point x pixels from the sheet's left edge."""
        col = 0
        while self.x(col + 1) <= x:
            col += 1
        return col, x - self.x(col)

    def row_at(self, y: int) -> tuple[int, int]:
        """(row, pixels into it) of the point y pixels from the sheet's top edge."""
        row = 0
        while self.y(row + 1) <= y:
            row += 1
        return row, y - self.y(row)


def col_px(width: float) -> int:
    """Pixels of a stored <col width> (characters of Calibri 11, max digit width 7 px)."""
    return int(((256 * width + int(128 / 7)) / 256) * 7)


def _hidden(attrs: dict[str, str]) -> bool:
    return attrs.get("hidden") in ("1", "true")


def corners(c: Control, grid: Grid) -> tuple[Corner, Corner]:
    """The corners a control covers: a scroll bar its cells, a button its size from its cell."""
    if isinstance(c, ScrollBar):
        (c1, r1), (c2, r2) = cells(c.anchor)
        return (c1, 0, r1, 0), (c2 + 1, 0, r2 + 1, 0)
    assert isinstance(c, Button)
    col, row = cell(c.cell.upper())
    return (col, 0, row, 0), (*grid.col_at(grid.x(col) + c.width),
                              *grid.row_at(grid.y(row) + c.height))


def place(c: Control, sid: int, z: int, grid: Grid) -> Placed:
    """``c`` as shape ``sid`` (z-index ``z``): its corners and its box in pixels."""
    start, end = corners(c, grid)
    left, top = grid.x(start[0]) + start[1], grid.y(start[2]) + start[3]
    box = (left, top, grid.x(end[0]) + end[1] - left, grid.y(end[2]) + end[3] - top)
    return Placed(c, sid, z, start, end, box)
