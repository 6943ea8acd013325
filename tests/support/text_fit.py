"""Which texts of a workbook file would be cut off, measured with the real glyphs: Carlito's
advance widths (the font with Calibri's metrics that LibreOffice draws Calibri with) against the
column widths the file stores. Reads the file alone (openpyxl), none of xlbuild's estimates.

A text runs past its cell into empty neighbours: rightwards when left-aligned, leftwards when
right-aligned, and stops at a cell that holds anything (a formula that shows "" too), at a chart
(which would hide it) or at the print area's edge. A formula's texts are every string literal
it holds, so a warning that appears only when a scroll bar moves is measured too. A wrapped
text is broken into lines at spaces within its column and must fit its row's height (Carlito's
line: its Windows ascent and descent, 1.22 em).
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
    unit: str = "px"  # "pt" for a wrapped text's height

    def __str__(self) -> str:
        where = f"{self.sheet}!{self.cell} {self.text!r}"
        return f"{where}: {self.need:.0f} {self.unit} in {self.room:.0f} {self.unit}"


DEFAULT_ROW_PT = 15


@functools.cache
def line_pt(size: float = 11) -> float:
    """The height of one line of Carlito at `size` points."""
    font = TTFont(FONTS / "Carlito-Regular.ttf")
    os2 = font["OS/2"]
    return (os2.usWinAscent + os2.usWinDescent) / font["head"].unitsPerEm * size


def wrapped_lines(text: str, width_px: float, size: float = 11, bold: bool = False,
                  italic: bool = False) -> int:
    """How many lines `text` takes wrapped at spaces in `width_px` (a word wider than the line
    takes as many lines as its width needs)."""
    space = text_px(" ", size, bold, italic)
    lines, used = 0, None
    for paragraph in text.split("\n"):
        lines, used = lines + 1, 0.0
        for word in paragraph.split():
            w = text_px(word, size, bold, italic)
            if used and used + space + w > width_px:
                lines, used = lines + 1, 0.0
            if w > width_px:
                lines += int(w // width_px)
                w = w % width_px
            used = used + (space if used else 0) + w
    return lines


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
        for chart in ws._charts:  # openpyxl reads each chart's anchor: 0-based from and to cells
            start, end = chart.anchor._from, chart.anchor.to
            taken |= {(r + 1, k + 1) for r in range(start.row, end.row + 1)
                      for k in range(start.col, end.col + 1)}

        def px(col: int, widths=widths) -> float:
            return column_px(widths.get(get_column_letter(col), DEFAULT_WIDTH))

        for row in ws.iter_rows():
            for c in row:
                value = c.value
                if not isinstance(value, str):
                    continue
                if c.alignment.wrap_text:
                    font = c.font
                    size = font.sz or 11
                    inside = px(c.column) - 2 * SLACK_PX
                    lines = wrapped_lines(value, inside, size, bool(font.b), bool(font.i))
                    height = ws.row_dimensions[c.row].height or DEFAULT_ROW_PT
                    if lines * line_pt(size) > height:
                        out.append(Cut(ws.title, c.coordinate, value, lines * line_pt(size), height, "pt"))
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
