"""Cell addresses, one convention for the whole package: "C4" <-> zero-based (row, col), as
XlsxWriter counts (tests/test_address.py holds it to xlsxwriter.utility, so writer and reader
agree).

    rc("C4") == (3, 2); cell(3, 2) == "C4"; absolute("C4") == "$C$4"; col_index("AB") == 27
"""
from __future__ import annotations

import re
from functools import cache

CELL = re.compile(r"\$?([A-Z]{1,3})\$?([1-9][0-9]*)")


def is_cell(text: str) -> bool:
    """Whether `text` is one A1 cell ("C4", "$C$4"), upper case."""
    return CELL.fullmatch(text) is not None


@cache
def rc(text: str) -> tuple[int, int]:
    """'C4' -> (3, 2): zero-based row and column; a ValueError for anything but one cell."""
    if not is_cell(text):
        raise ValueError(f"not a cell address: {text!r}")
    letters, digits = CELL.fullmatch(text).groups()
    return int(digits) - 1, col_index(letters)


def cell(row: int, col: int) -> str:
    """(3, 2) -> 'C4', the inverse of rc."""
    return f"{col_name(col)}{row + 1}"


@cache
def split(text: str) -> tuple[str, int]:
    """'C4' -> ('C', 4): the column letters and the row number as written."""
    rc(text)  # a ValueError for anything but one cell
    letters, digits = CELL.fullmatch(text).groups()
    return letters, int(digits)


@cache
def absolute(text: str) -> str:
    """'C4' -> '$C$4'."""
    col, row = split(text)
    return f"${col}${row}"


def col_name(index: int) -> str:
    """0 -> 'A', 27 -> 'AB' (bijective base 26)."""
    name, n = "", index + 1
    while n:
        n, r = divmod(n - 1, 26)
        name = chr(ord("A") + r) + name
    return name


def col_index(name: str) -> int:
    """'A' -> 0, 'AB' -> 27 (the inverse of col_name)."""
    n = 0
    for letter in name:
        n = n * 26 + ord(letter) - ord("A") + 1
    return n - 1


def offset(text: str, rows: int = 0, cols: int = 0) -> str:
    """The cell `rows` below and `cols` right of `text`: offset('H2', 1, 2) == 'J3'."""
    row, col = rc(text)
    return cell(row + rows, col + cols)


def block(first: str, rows: int = 3, cols: int = 3) -> str:
    """The range of a block from its top-left cell: block('H2') is 'H2:J4'."""
    return f"{first}:{offset(first, rows - 1, cols - 1)}"
