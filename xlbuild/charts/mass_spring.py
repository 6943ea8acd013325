"""Sheet 1 charts: time–displacement, state curve, the spring with its mass, and energy."""
from __future__ import annotations

SHEET = "MassSpring"


def add(workbook, worksheet, sheet) -> None:
    """Insert sheet 1's charts."""
