"""What an inspector hands back (a Book), and what both formats refuse alike: a workbook without
the sheets the checker reads, a formula that reaches out when recalculated."""
from __future__ import annotations

import re
from dataclasses import dataclass

from ...core.layout import SHEETS
from .reasons import Refusal, shown

# Numerics is not required: a file without it (an exercise made before it) is still graded, its
# tasks read as empty; any other sheet a student adds is let be
REQUIRED_SHEETS = (SHEETS["mass_spring"].name, SHEETS["time_state"].name)
EXTERNAL = "links to other files (external link): not opened"
EXTERNAL_FORMULA = re.compile(r"\b(?:_xlfn\.)?(?:WEBSERVICE|DDE)\s*\(|'(?:file|https?|ftp|smb):",
                              re.IGNORECASE)
MAX_FORMULA = 20_000  # characters of one formula kept for that check (Excel's limit: 8192)


@dataclass(frozen=True)
class Book:
    """What a spreadsheet's parts say: its kind ("xlsx", "xlsm" or "ods"), its sheets in
    workbook order, its custom document properties as stored (text)."""

    kind: str
    sheets: tuple[str, ...]
    properties: dict[str, str]


def check_layout(names: tuple[str, ...]) -> None:
    """Refuse a workbook without the sheets the checker reads."""
    missing = [n for n in REQUIRED_SHEETS if n not in names]
    if missing:
        plural = "s" if len(missing) > 1 else ""
        raise Refusal(f"layout not recognised: no sheet{plural} {', '.join(missing)}")


def check_formula(formula: str, sheet: str) -> None:
    """Refuse a formula calling WEBSERVICE or DDE, or naming a sheet by URL ('file:///x'#$A.A1)."""
    low = formula[:MAX_FORMULA].lower()
    if "webservice" in low or "dde" in low or "'" in low:
        m = EXTERNAL_FORMULA.search(low)
        if m:
            call = m.group().split("(")[0].strip().upper().removeprefix("_XLFN.")
            what = "a formula naming a URL" if m.group().startswith("'") else f"a {call} formula"
            raise Refusal(f"links to other files ({what} in sheet {shown(sheet)}): not opened")
