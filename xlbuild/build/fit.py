"""Column widths that keep every text readable: a label that would run into a filled
neighbouring cell widens the last column it reaches, so the columns follow the language's
longest labels."""
from __future__ import annotations

import re

from ..core.address import col_name, rc
from .sheets import Sheet
from .styles import STYLES

DEFAULT_WIDTH = 8.43  # Excel's default column width, in characters

# A text's width in characters of the column-width unit (Calibri 11's digit, 7 px): Carlito's
# (Calibri's metrics) letters average about 0.85 of a digit, bold and capitals more; a title is
# 14 points. tests/test_lang.py measures the real glyphs.
CHAR_WIDTH, TEXT_MARGIN = 0.9, 0.5
SIZES = {key: spec.get("font_size", 11) / 11 for key, spec in STYLES.items()}
UNWRAPPED = {key for key, spec in STYLES.items() if not spec.get("text_wrap")}
LITERAL = re.compile(r'"([^"]*)"')


def text_width(text: str, style: str | None) -> float:
    """About how many characters of column width `text` takes in `style`."""
    return len(text) * CHAR_WIDTH * SIZES.get(style, 1) + TEXT_MARGIN


def fit_texts(sheet: Sheet, widths: dict[str, float], print_area: str) -> dict[str, float]:
    """`widths` widened where a text would be cut off: a label whose text runs past its cell
    into a neighbour that is not empty (a right-aligned label leftwards, the others rightwards,
    within the print area). The last column the text reaches widens (an empty one it runs
    over, else its own), so the labels beside it keep their places. A formula's text is each
    string its formula can give, so the widest warning fits whatever the scroll bars do. The
    column widths follow the language's longest label."""
    out = dict(widths)
    last = rc(print_area.split(":")[1])[1]
    shown = [c for c in sheet.cells if isinstance(c.content, str) and c.style in UNWRAPPED
             and (not c.content.startswith("=") or '"' in c.content)]  # not a formula with no text
    rows = {c.row for c in shown}
    taken = {(c.row, c.col) for c in sheet.cells if c.row in rows and c.content is not None}
    for block in sheet.arrays:
        first, _, end = block.span.partition(":")
        (r0, c0), (r1, c1) = rc(first), rc(end or first)
        taken |= {(r, c) for r in range(r0, r1 + 1) if r in rows for c in range(c0, c1 + 1)}

    def width(col: int) -> float:
        return out.get(col_name(col), DEFAULT_WIDTH)

    for cell in shown:
        texts = LITERAL.findall(cell.content) if cell.is_formula else [cell.content]
        need = max((text_width(t, cell.style) for t in texts if t), default=0)
        step = -1 if STYLES.get(cell.style, {}).get("align") == "right" else 1
        have, col = width(cell.col), cell.col + step
        while have < need and 0 <= col <= last and (cell.row, col) not in taken:
            have, col = have + width(col), col + step
        if have < need:  # col - step: the last column the text reached
            out[col_name(col - step)] = width(col - step) + need - have
    return out

