"""The gate for returned workbooks: a file a student hands back is hostile input.

inspect() reads the raw bytes (bounded: never more than the limits below, whatever the file
declares), runs nothing, touches no network, parses XML only after checking it holds no DTD or
entity declaration, and either refuses the file with one printable line saying why, or returns
what the checker needs: the kind, the sheet names, the custom document properties (the
student's identity) and the sha256 of the very bytes inspected (give LibreOffice those bytes,
or check the hash again: the file may change after the gate).

Every entry of the zip is inflated in chunks, its declared size enforced and its CRC checked,
and byte-scanned for markup declarations, since LibreOffice reads parts this package does not
need (a bomb or a DTD in a chart would reach it); only the parts that say what the file is are
parsed. Decisions worth knowing:

- a sheet is refused when it *declares* (``<dimension ref>``) or *holds* (a ``<row>``; in an
  .ods a row with a non-empty cell, repeats multiplied out) rows beyond MAX_ROWS: a declared
  1,048,576-row used range is refused even if the sheet is tiny, since no exercise goes past
  row ~600. Trailing empty rows of an .ods (LibreOffice writes
  ``table:number-rows-repeated="1048062"``) are not held rows;
- clickable hyperlinks (an .xlsx hyperlink relationship, an .ods ``text:a``) pass: nothing
  fetches them on load. Every other reference out of the package is refused as an external
  link, and so are WEBSERVICE and DDE formulas, which reach out when recalculated;
- macros pass, never run by the checker (an .xlsm's VBA; an .ods's Basic libraries and controls
  bound to location=document), but not an .ods binding one of LibreOffice's installed macros;
  the DOCTYPE LibreOffice writes atop its Basic libraries is the only one allowed, only there;
- XML must be UTF-8 (Excel and LibreOffice write nothing else): another encoding could hide a
  declaration from the byte scan, so it is refused as hostile XML.

Here: the file, the limits, the verdict. The rest, each its own module: container (the zip: a
raw survey, then zipfile; bounded reading; the byte scan), xmlparse (expat, declarations
refused), ooxml (.xlsx, .xlsm), ods (.ods), ole (an OLE compound file: password-protected or an
old .xls), book (what an inspector hands back, the checks both formats share), reasons (the
refusal and how a message shows text from the file), limits (the limits handed down).

May import the standard library, xlbuild.core (the layout's sheet names, strangers' text) and
build.controls.parts (a part's relationships name); nothing else of xlbuild's.
"""
from __future__ import annotations

import hashlib
import os
import stat
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path

from . import archive, container, ods, ole, ooxml
from .book import MAX_FORMULA
from .limits import Limits
from .reasons import MAX_SHOWN, Refusal, shown, size

__all__ = ["Package", "Refused", "inspect", "find", "unpack", "MAX_FILE_BYTES", "MAX_ENTRIES",
           "MAX_CENTRAL_BYTES",
           "MAX_TOTAL_BYTES", "MAX_ENTRY_BYTES", "MAX_RATIO", "RATIO_FLOOR", "MAX_SMALL_PART", "MAX_ROWS",
           "MAX_CELLS", "MAX_ELEMENTS", "MAX_SHEETS", "MAX_DEPTH", "MAX_SHOWN", "MAX_FORMULA", "CHUNK",
           "SUFFIXES", "OLE_MAGIC"]

MAX_FILE_BYTES = 20_000_000  # a returned file (xlbuild's workbooks are ~130-530 kB)
MAX_ENTRIES = 2000  # zip entries (ours: ~42; an .ods from LibreOffice: ~43)
MAX_CENTRAL_BYTES = 2_000_000  # the zip's central directory (ours: ~3 kB), checked before it is read
MAX_TOTAL_BYTES = 100_000_000  # all entries, uncompressed
MAX_ENTRY_BYTES = 50_000_000  # one entry, uncompressed (ours: sheet3.xml ~0.9 MB, content.xml ~4.7 MB)
MAX_RATIO = 200  # uncompressed / compressed, for an entry above RATIO_FLOOR (ours: below 20)
RATIO_FLOOR = 1_000_000  # smaller entries may compress as well as they like
MAX_SMALL_PART = 4_000_000  # [Content_Types].xml, .rels, workbook.xml, custom.xml, meta.xml, manifest
MAX_ROWS = 100_000  # rows a sheet may declare or hold (ours: 513)
MAX_CELLS = 500_000  # non-empty cells in all sheets (ours: ~17,000 with Numerics)
MAX_ELEMENTS = 1_000_000  # XML elements in all the sheets, in content.xml, in styles.xml (ours: ~51,000)
MAX_SHEETS = 1000  # sheets a workbook.xml may list (ours: 3 or 4)
MAX_DEPTH = 1000  # XML nesting kept on a stack (content.xml)
CHUNK = 64 * 1024  # bytes inflated (and fed to a parser) at a time
# and, kept where they are used: MAX_SHOWN (reasons: characters of the file a message echoes),
# MAX_FORMULA (book: characters of one formula checked)

SUFFIXES = (".xlsx", ".xlsm", ".ods")
OLE_MAGIC = b"\xd0\xcf\x11\xe0\xa1\xb1\x1a\xe1"


@dataclass(frozen=True)
class Package:
    """A returned file that passed the gate: what it is, its sheets in workbook order, its custom
    document properties as stored (text), and the sha256 of the bytes inspected."""

    path: Path
    kind: str  # "xlsx", "xlsm" or "ods", from the content
    sheets: tuple[str, ...]
    properties: dict[str, str]
    sha256: str


@dataclass(frozen=True)
class Refused:
    """A file the checker will not open, and why, in one printable line."""

    path: Path
    reason: str


def inspect(path: str | os.PathLike) -> Package | Refused:
    """Package or Refused for the file at `path`; reads at most MAX_FILE_BYTES, never raises
    on a bad file."""
    p = Path(path)
    try:
        data = _read(p)
        return _inspect(p, data)
    except Refusal as e:
        return Refused(p, str(e))
    except MemoryError:
        return Refused(p, "too large: out of memory")
    except Exception as e:  # a case the checks missed: still a verdict, never a crash
        return Refused(p, f"damaged: unreadable ({type(e).__name__})")


def unpack(path: str | os.PathLike, folder: Path) -> tuple[list[archive.Unpacked], list[Refused]] | Refused:
    """The spreadsheets of a platform's all-submissions zip at `path`, each written into `folder`
    for inspect() to read on its own, and a Refused (named 'zip/entry') for every other entry;
    or a Refused for the zip itself. Never raises on a bad file."""
    p = Path(path)
    try:
        data = _read(p, archive.MAX_ARCHIVE_BYTES)
        if not data.startswith(b"PK\x03\x04"):
            raise Refusal(f"not a zip of submissions ({_what(data)})")
        kept, skipped = archive.unpack(data, folder, _limits(), SUFFIXES, MAX_FILE_BYTES)
    except Refusal as e:
        return Refused(p, str(e))
    except MemoryError:
        return Refused(p, "too large: out of memory")
    except Exception as e:  # a case the checks missed: still a verdict, never a crash
        return Refused(p, f"damaged: unreadable ({type(e).__name__})")
    return kept, [Refused(p / s.entry, s.reason) for s in skipped]


def find(paths: Iterable[str | os.PathLike] | str | os.PathLike) -> tuple[list[Path], list[Refused]]:
    """The spreadsheet files (.xlsx, .xlsm, .ods) among `paths`, folders expanded (their hidden
    files and folders skipped, symbolic links out of the folder or to folders not followed),
    and every other file refused; both sorted by path."""
    if isinstance(paths, (str, os.PathLike)):
        paths = [paths]
    kept: set[Path] = set()
    refused: dict[Path, str] = {}
    for given in paths:
        p = Path(given)
        if p.is_dir():
            _walk(p, kept, refused)
        elif os.path.lexists(p):
            _consider(p, kept, refused)
        else:
            refused[p] = "no such file or folder"
    return sorted(kept, key=str), [Refused(p, r) for p, r in sorted(refused.items(), key=lambda i: str(i[0]))]


def _walk(top: Path, kept: set[Path], refused: dict[Path, str]) -> None:
    root = os.path.realpath(top)
    stack = [top]
    while stack:
        folder = stack.pop()
        try:
            with os.scandir(folder) as it:
                entries = sorted(it, key=lambda e: e.name)
        except OSError as e:
            refused[folder] = f"cannot read the folder: {shown(e.strerror or type(e).__name__)}"
            continue
        for e in entries:
            if e.name.startswith("."):
                continue  # hidden: .DS_Store, .~lock.*#, .git
            path = Path(e.path)
            if e.is_symlink():
                target = os.path.realpath(path)
                if os.path.commonpath([root, target]) != root:
                    refused[path] = "a link out of the folder: not followed"
                elif os.path.isdir(target):
                    refused[path] = "a link to a folder: not followed"
                else:
                    _consider(path, kept, refused)
            elif e.is_dir(follow_symlinks=False):
                stack.append(path)
            else:
                _consider(path, kept, refused)


def _consider(p: Path, kept: set[Path], refused: dict[Path, str]) -> None:
    suffix = p.suffix.lower()
    if suffix in SUFFIXES:
        kept.add(p)
    else:
        refused[p] = f"not a spreadsheet ({shown(suffix) if suffix else 'no suffix'})"


# -- the file ---------------------------------------------------------------------------------

def _read(p: Path, limit: int | None = None) -> bytes:
    """The file's bytes: a regular file only (a FIFO would block), at most `limit` (by default
    MAX_FILE_BYTES)."""
    limit = MAX_FILE_BYTES if limit is None else limit
    try:
        fd = os.open(p, os.O_RDONLY | os.O_NONBLOCK | getattr(os, "O_CLOEXEC", 0))
    except OSError as e:
        raise Refusal(f"cannot read: {shown(e.strerror or type(e).__name__)}") from None
    try:
        st = os.fstat(fd)
        if not stat.S_ISREG(st.st_mode):
            raise Refusal("not a regular file")
        if st.st_size > limit:
            raise Refusal(f"too large: {size(st.st_size)} (limit {size(limit)})")
        parts, n = [], 0
        while n <= limit:
            block = os.read(fd, min(1 << 20, limit + 1 - n))
            if not block:
                break
            parts.append(block)
            n += len(block)
        if n > limit:  # grew while read
            raise Refusal(f"too large: over {size(limit)}")
        return b"".join(parts)
    except OSError as e:
        raise Refusal(f"cannot read: {shown(e.strerror or type(e).__name__)}") from None
    finally:
        os.close(fd)


def _inspect(p: Path, data: bytes) -> Package:
    digest = hashlib.sha256(data).hexdigest()
    if data.startswith(OLE_MAGIC):
        raise Refusal(ole.verdict(data))
    if not data.startswith(b"PK\x03\x04"):
        raise Refusal(f"not a spreadsheet ({_what(data)})")
    z = container.Container(data, _limits())
    z.scan()
    if "mimetype" in z.entries:
        book = ods.inspect(z)
    elif z.part("[Content_Types].xml"):
        book = ooxml.inspect(z)
    else:
        raise Refusal("not a spreadsheet (a ZIP archive)")
    return Package(p, book.kind, book.sheets, book.properties, digest)


def _limits() -> Limits:
    """The limits as this module holds them now (a test may have lowered one)."""
    return Limits(entries=MAX_ENTRIES, central_bytes=MAX_CENTRAL_BYTES,
                  total_bytes=MAX_TOTAL_BYTES, entry_bytes=MAX_ENTRY_BYTES, ratio=MAX_RATIO,
                  ratio_floor=RATIO_FLOOR, small_part=MAX_SMALL_PART, rows=MAX_ROWS, cells=MAX_CELLS,
                  elements=MAX_ELEMENTS, sheets=MAX_SHEETS, depth=MAX_DEPTH, chunk=CHUNK)


MAGIC = ((b"%PDF", "a PDF"), (b"\x89PNG", "a PNG image"), (b"\xff\xd8\xff", "a JPEG image"),
         (b"GIF8", "a GIF image"), (b"{\\rtf", "an RTF document"), (b"\x1f\x8b", "a gzip file"),
         (b"Rar!", "a RAR archive"), (b"7z\xbc\xaf", "a 7-Zip archive"),
         (b"PK\x05\x06", "an empty ZIP archive"), (b"MZ", "a Windows program"), (b"\x7fELF", "a program"))


def _what(data: bytes) -> str:
    """What a file that is not a zip seems to be, for the message."""
    head = data[:512]
    for magic, what in MAGIC:
        if head.startswith(magic):
            return what
    if not data:
        return "an empty file"
    if head.lstrip(b"\xef\xbb\xbf \t\r\n").startswith(b"<"):
        return "an XML or HTML file"
    text = head.decode("utf-8", "replace")[:-2]  # the last character may be cut
    if all(c.isprintable() or c in "\t\r\n" for c in text) and "\ufffd" not in text:
        return "a text file"
    return "unrecognised content"
