"""Cell addresses, one convention for the whole package: "C4" <-> zero-based (row, col), as
XlsxWriter counts, built on xlsxwriter.utility so that writer and reader agree.

    rc("C4") == (3, 2); cell(3, 2) == "C4"; absolute("C4") == "$C$4"; col_index("AB") == 27
"""
from __future__ import annotations

import re
from functools import cache

from xlsxwriter.utility import xl_cell_to_rowcol, xl_col_to_name, xl_rowcol_to_cell

CELL = re.compile(r"\$?([A-Z]{1,3})\$?([1-9][0-9]*)")


def is_cell(text: str) -> bool:
    """Whether `text` is one A1 cell ("C4", "$C$4"), upper case."""
    return CELL.fullmatch(text) is not None


@cache
def rc(text: str) -> tuple[int, int]:
    """'C4' -> (3, 2): zero-based row and column; a ValueError for anything but one cell."""
    if not is_cell(text):
        raise ValueError(f"not a cell address: {text!r}")
    return xl_cell_to_rowcol(text.replace("$", ""))


def cell(row: int, col: int) -> str:
    """(3, 2) -> 'C4', the inverse of rc."""
    return xl_rowcol_to_cell(row, col)


@cache
def split(text: str) -> tuple[str, int]:
    """'C4' -> ('C', 4): the column letters and the row number as written."""
    row, col = rc(text)
    return xl_col_to_name(col), row + 1


@cache
def absolute(text: str) -> str:
    """'C4' -> '$C$4'."""
    col, row = split(text)
    return f"${col}${row}"


def col_name(index: int) -> str:
    """0 -> 'A', 27 -> 'AB'."""
    return xl_col_to_name(index)


def col_index(name: str) -> int:
    """'A' -> 0, 'AB' -> 27 (the inverse of col_name)."""
    return rc(f"{name}1")[1]


def offset(text: str, rows: int = 0, cols: int = 0) -> str:
    """The cell `rows` below and `cols` right of `text`: offset('H2', 1, 2) == 'J3'."""
    row, col = rc(text)
    return cell(row + rows, col + cols)
