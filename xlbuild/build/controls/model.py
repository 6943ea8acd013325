"""What a form control is: a scroll bar or a button as the workbook describes it, and a control
placed on its sheet (shape id, cell corners, pixel box), from which every part is written.

Imports the standard library and xlbuild.core (address) only.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

from ...core import address

VALUE_LIMIT = 30000  # Excel's range for Min/Max/Val/Inc/Page
DX = 22  # scroll bar arrow width in px, Excel's default


@dataclass(frozen=True)
class ScrollBar:
    """One form-control scroll bar: where it sits, which cell it drives, its range and steps.

    ``anchor`` is the cell range the bar covers ("D4:G4"); ``link`` a cell on the same sheet
    ("T4"). Excel allows integers 0..30000 only: scale in a formula (``=T4/10``). LibreOffice
    picks the orientation from the shape (wider than tall = horizontal), so give a horizontal
    bar a wide anchor.
    """

    sheet: str
    anchor: str
    link: str
    min: int = 0
    max: int = 100
    inc: int = 1
    page: int = 10
    value: int = 0
    horizontal: bool = True
    name: str = ""
    macro: str = ""       # a macro the bar runs when moved (.xlsm), e.g. "ResetAnimation"

    def __post_init__(self) -> None:
        cells(self.anchor)
        if not address.is_cell(self.link.upper()):
            raise ValueError(f"link must be one cell (column letters, row number), got {self.link!r}")
        for field in ("min", "max", "inc", "page", "value"):
            v = getattr(self, field)
            if not isinstance(v, int) or isinstance(v, bool) or not 0 <= v <= VALUE_LIMIT:
                raise ValueError(f"{field}={v!r}: must be an int in 0..{VALUE_LIMIT}")
        if not self.min <= self.value <= self.max:
            raise ValueError(f"need min <= value <= max, got {self.min}, {self.value}, {self.max}")
        if self.inc < 1 or self.page < 1:
            raise ValueError("inc and page must be >= 1")


@dataclass(frozen=True)
class Button:
    """A form-control command button that runs a macro (.xlsm): its top-left cell, its size in
    pixels, its caption and the macro it runs, e.g. the paper's Animation button."""

    sheet: str
    cell: str
    caption: str
    macro: str
    width: int = 64
    height: int = 20
    name: str = ""

    def __post_init__(self) -> None:
        if not address.is_cell(self.cell.upper()):
            raise ValueError(f"cell must be one cell (column letters, row number), got {self.cell!r}")
        if not self.macro or self.width < 1 or self.height < 1:
            raise ValueError("a button needs a macro and a positive size")


Control = ScrollBar | Button
Corner = tuple[int, int, int, int]  # (column, pixels into it, row, pixels into it), zero-based


@dataclass(frozen=True)
class Placed:
    """A control on its sheet: its VML shape id and z-index, the corners it covers and its box
    (left, top, width, height in pixels from the sheet's top-left) for the VML style."""

    control: Control
    sid: int
    z: int
    start: Corner
    end: Corner
    box: tuple[int, int, int, int]

    @property
    def name(self) -> str:
        """Its name, or Excel's default: the kind and its number in the sheet's id block."""
        kind = "Button" if isinstance(self.control, Button) else "Scroll Bar"
        return self.control.name or f"{kind} {(self.sid - 1) % 1024 + 1}"


def cells(ref: str) -> tuple[tuple[int, int], tuple[int, int]]:
    """'D4:G4' -> ((3, 3), (6, 3)): zero-based (col, row) of the top-left and bottom-right."""
    ends = ref.upper().split(":")
    if len(ends) > 2 or not all(address.is_cell(e) for e in ends):
        raise ValueError(f"anchor must be a cell or a range of two cells, got {ref!r}")
    a, b = (cell(e) for e in (ends if len(ends) == 2 else ends * 2))
    return (min(a[0], b[0]), min(a[1], b[1])), (max(a[0], b[0]), max(a[1], b[1]))


def cell(ref: str) -> tuple[int, int]:
    """'D4' -> (3, 3): zero-based (col, row), the order of VML and DrawingML anchors."""
    row, col = address.rc(ref)
    return col, row


def link(bar: ScrollBar) -> str:
    """The linked cell as Excel writes a formula reference: ``MassSpring!$T$4``, the sheet's
    name quoted only when it needs it."""
    col, row = address.split(bar.link.upper())
    sheet = bar.sheet
    if not re.fullmatch(r"[A-Za-z_][A-Za-z0-9_.]*", sheet) or re.fullmatch(
            r"(?i)[A-Z]{1,3}[0-9]+|R[0-9]*C[0-9]*|R|C|TRUE|FALSE", sheet):
        sheet = "'" + sheet.replace("'", "''") + "'"
    return f"{sheet}!${col}${row}"
