"""A platform's all-submissions zip, opened as the gate opens any stranger's zip (the raw survey,
then zipfile, every entry vetted before anything is inflated) within the limits of a zip of a
whole class; each spreadsheet in it is then written out, bounded, for the gate to inspect on its
own, and every other entry (online text, a PDF, a folder's marker) is reported, not graded."""
from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

from .container import Container
from .limits import Limits
from .reasons import Refusal, shown, size

MAX_ARCHIVE_BYTES = 300_000_000  # a class's submissions zip (30 returned workbooks: ~10 MB)
MAX_ARCHIVE_ENTRIES = 20_000
MAX_ARCHIVE_TOTAL = 2_000_000_000  # all entries, uncompressed
MAX_ARCHIVE_ENTRY = 200_000_000  # one entry: a spreadsheet must also pass MAX_FILE_BYTES
SKIPPED = ("__MACOSX/",)  # what an archiver adds beside the files


@dataclass(frozen=True)
class Unpacked:
    """A spreadsheet of the zip, written out: its entry's name and where it now is."""

    entry: str
    path: Path


@dataclass(frozen=True)
class Skipped:
    """An entry that is not graded, and why in one line."""

    entry: str
    reason: str


def limits(file_limits: Limits) -> Limits:
    """The limits of a class's zip: more and larger entries than one workbook has, the same
    ratio (a bomb is a bomb) and chunk."""
    return Limits(entries=MAX_ARCHIVE_ENTRIES, central_bytes=MAX_ARCHIVE_ENTRIES * 400,
                  total_bytes=MAX_ARCHIVE_TOTAL, entry_bytes=MAX_ARCHIVE_ENTRY,
                  ratio=file_limits.ratio, ratio_floor=file_limits.ratio_floor,
                  small_part=file_limits.small_part, rows=file_limits.rows, cells=file_limits.cells,
                  elements=file_limits.elements, sheets=file_limits.sheets, depth=file_limits.depth,
                  chunk=file_limits.chunk)


def unpack(data: bytes, folder: Path, file_limits: Limits, suffixes: tuple[str, ...],
           max_file: int) -> tuple[list[Unpacked], list[Skipped]]:
    """Each spreadsheet entry of the zip `data` (a suffix of `suffixes`) written into `folder`
    as '<n><suffix>' (no name of the zip's reaches the file system), at most `max_file` bytes
    each; every other file entry skipped with its reason. Refusal for the zip as a whole."""
    z = Container(data, limits(file_limits))
    kept, skipped = [], []
    for n, entry in enumerate(z.names):
        if entry.endswith("/") or entry.startswith(SKIPPED) or entry.rpartition("/")[2].startswith("."):
            continue  # a folder, or what an archiver or a system adds (.DS_Store)
        suffix = os.path.splitext(entry)[1].lower()
        if suffix not in suffixes:
            skipped.append(Skipped(entry, f"not a spreadsheet ({shown(suffix) if suffix else 'no suffix'}): "
                                          "not graded"))
            continue
        if z.entries[entry].file_size > max_file:
            skipped.append(Skipped(entry, f"too large: {size(z.entries[entry].file_size)} "
                                          f"(limit {size(max_file)})"))
            continue
        try:
            body = b"".join(z.read(entry, max_file))
        except Refusal as e:
            skipped.append(Skipped(entry, str(e)))
            continue
        path = folder / f"{n:05d}{suffix}"
        with open(path, "xb") as f:
            f.write(body)
        kept.append(Unpacked(entry, path))
    return kept, skipped
