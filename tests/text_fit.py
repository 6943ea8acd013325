"""Which texts of a workbook file would be cut off, measured with the real glyphs: Carlito's
advance widths (the font with Calibri's metrics that LibreOffice draws Calibri with) against the
column widths the file stores. Reads the file alone (openpyxl), none of xlbuild's estimates.

A text runs past its cell into empty neighbours: rightwards when left-aligned, leftwards when
right-aligned, and stops at a cell that holds anything (a formula that shows "" too) or at the
print area's edge. A formula's texts are every string literal it holds, so a warning that
appears only when a scroll bar moves is measured too.
"""
from __future__ import annotations

import functools
import re
from dataclasses import dataclass
from pathlib import Path

import openpyxl
from fontTools.ttLib import TTFont
from openpyxl.utils import get_column_letter, range_boundaries

FONTS = Path("/usr/share/fonts/truetype/crosextra")
DIGIT_PX = 7  # Calibri 11's widest digit at 96 dpi: one unit of column width
PADDING_PX = 5  # a column's margins, in pixels beside its digits (Excel's width formula)
SLACK_PX = 3  # a cell's inner margin, that a text does not fill
DEFAULT_WIDTH = 8.43
LITERAL = re.compile(r'"([^"]*)"')


@functools.cache
def _font(bold: bool, italic: bool):
    name = {(False, False): "Regular", (True, False): "Bold", (False, True): "Italic",
            (True, True): "BoldItalic"}[bold, italic]
    font = TTFont(FONTS / f"Carlito-{name}.ttf")
    return font.getBestCmap(), font["hmtx"], font["head"].unitsPerEm


def text_px(text: str, size: float = 11, bold: bool = False, italic: bool = False) -> float:
    """The width in pixels (96 dpi) of `text` set in Carlito at `size` points."""
    cmap, hmtx, units = _font(bold, italic)
    missing = cmap[ord("?")]
    return sum(hmtx[cmap.get(ord(ch), missing)][0] for ch in text) / units * size * 96 / 72


def column_px(width: float) -> float:
    """A column's width in pixels from the file's width in characters."""
    return int(width * DIGIT_PX + PADDING_PX)


@dataclass(frozen=True)
class Cut:
    """A text that does not fit: where, what, how wide it is and how much room it has."""

    sheet: str
    cell: str
    text: str
    need: float
    room: float

    def __str__(self) -> str:
        return f"{self.sheet}!{self.cell} {self.text!r}: {self.need:.0f} px in {self.room:.0f} px"


def cut_texts(path: Path) -> list[Cut]:
    """Every text of the file at `path` that its cell and its empty neighbours cannot hold."""
    book = openpyxl.load_workbook(path)
    out = []
    for ws in book.worksheets:
        widths = {get_column_letter(i): dim.width for dim in ws.column_dimensions.values() if dim.width
                  for i in range(dim.min, dim.max + 1)}  # XlsxWriter writes equal neighbours as one range
        area = ws.print_area
        last = range_boundaries(area.split("!")[-1].replace("$", ""))[2] if area else ws.max_column
        taken = {(c.row, c.column) for row in ws.iter_rows() for c in row if c.value is not None}

        def px(col: int) -> float:
            return column_px(widths.get(get_column_letter(col), DEFAULT_WIDTH))

        for row in ws.iter_rows():
            for c in row:
                value = c.value
                if not isinstance(value, str) or c.alignment.wrap_text:
                    continue
                texts = LITERAL.findall(value) if value.startswith("=") else [value]
                font = c.font
                need = max((text_px(t, font.sz or 11, bool(font.b), bool(font.i)) for t in texts if t),
                           default=0) + SLACK_PX
                step = -1 if c.alignment.horizontal == "right" else 1
                room, col = px(c.column), c.column + step
                while room < need and 1 <= col <= last and (c.row, col) not in taken:
                    room, col = room + px(col), col + step
                if room < need:
                    out.append(Cut(ws.title, c.coordinate, texts[0] if len(texts) == 1 else " | ".join(texts),
                                   need, room))
    return out
