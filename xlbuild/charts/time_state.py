"""The time-state chart of sheet 2 (paper figures 18, 19). Placeholder until that issue lands."""
from __future__ import annotations

SHEET = "TimeState"


def add(workbook, worksheet, sheet) -> None:
    """Insert the x'y' projection chart into TimeState."""
