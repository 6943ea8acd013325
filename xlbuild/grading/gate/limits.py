"""The limits one inspection reads, as one value: gate/__init__.py states them (and why) and
hands them down at each inspect(), so a limit changed there holds everywhere."""
from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Limits:
    """The gate's MAX_*, RATIO_FLOOR and CHUNK, in lower case without MAX_; not MAX_FILE_BYTES
    (read where the file is read), MAX_SHOWN and MAX_FORMULA (kept with what they bound)."""

    entries: int
    central_bytes: int
    total_bytes: int
    entry_bytes: int
    ratio: int
    ratio_floor: int
    small_part: int
    rows: int
    cells: int
    elements: int
    sheets: int
    depth: int
    chunk: int
