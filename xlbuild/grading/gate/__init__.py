"""The gate for returned workbooks (issue 14): a file a student hands back is hostile input.

inspect() reads the raw bytes (bounded: never more than the limits below, whatever the file
declares), runs nothing, touches no network, parses XML only after checking it holds no DTD or
entity declaration, and either refuses the file with one printable line saying why, or returns
what the checker needs: the kind, the sheet names, the custom document properties (the
student's identity) and the sha256 of the very bytes inspected (give LibreOffice those bytes,
or check the hash again: the file may change after the gate).

Every entry of the zip is inflated in chunks, its declared size enforced and its CRC checked,
and byte-scanned for markup declarations, since LibreOffice reads parts this module does not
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
"""
from __future__ import annotations

import hashlib
import os
import posixpath
import re
import stat
import struct
import zlib
from collections.abc import Iterable, Iterator
from dataclasses import dataclass
from pathlib import Path
from urllib.parse import unquote
from xml.parsers import expat

from ...core.layout import SHEETS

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
MAX_SHOWN = 60  # characters of anything from the file a message may echo
CHUNK = 64 * 1024  # bytes inflated (and fed to a parser) at a time

SUFFIXES = (".xlsx", ".xlsm", ".ods")
# Numerics is not required: a file without it (an exercise made before it) is still graded, its
# tasks read as empty; any other sheet a student adds is let be
REQUIRED_SHEETS = (SHEETS["mass_spring"].name, SHEETS["time_state"].name)

OLE_MAGIC = b"\xd0\xcf\x11\xe0\xa1\xb1\x1a\xe1"
ODS_MIMETYPE = b"application/vnd.oasis.opendocument.spreadsheet"
OOXML_KINDS = {
    "application/vnd.openxmlformats-officedocument.spreadsheetml.sheet.main+xml": "xlsx",
    "application/vnd.ms-excel.sheet.macroenabled.main+xml": "xlsm",
}
OOXML_OTHERS = {  # main part content type (lower case) -> what the file is instead
    "application/vnd.openxmlformats-officedocument.wordprocessingml.document.main+xml":
        "not a spreadsheet (a Word document)",
    "application/vnd.ms-word.document.macroenabled.main+xml": "not a spreadsheet (a Word document)",
    "application/vnd.openxmlformats-officedocument.presentationml.presentation.main+xml":
        "not a spreadsheet (a PowerPoint presentation)",
    "application/vnd.ms-excel.sheet.binary.macroenabled.main": "not an .xlsx (a binary .xlsb)",
    "application/vnd.openxmlformats-officedocument.spreadsheetml.template.main+xml":
        "not an .xlsx (an Excel template)",
    "application/vnd.ms-excel.template.macroenabled.main+xml": "not an .xlsx (an Excel template)",
}
EXTERNAL = "links to other files (external link): not opened"
CONNECTION = "links to other files (data connection): not opened"
FOREIGN_MACRO = "runs a macro that is not the document's own (a LibreOffice macro): not opened"
EXTERNAL_PARTS = ("xl/externallinks/", "xl/connections.xml", "xl/querytables/")  # lower case
EXTERNAL_FORMULA = re.compile(r"\b(?:_xlfn\.)?(?:WEBSERVICE|DDE)\s*\(|'(?:file|https?|ftp|smb):",
                              re.IGNORECASE)
MAX_FORMULA = 20_000  # characters of one formula kept for that check (Excel's limit: 8192)

XLINK = "http://www.w3.org/1999/xlink"
ODF_TABLE = "urn:oasis:names:tc:opendocument:xmlns:table:1.0"
ODF_OFFICE = "urn:oasis:names:tc:opendocument:xmlns:office:1.0"
ODF_TEXT = "urn:oasis:names:tc:opendocument:xmlns:text:1.0"
ODF_META = "urn:oasis:names:tc:opendocument:xmlns:meta:1.0"
ODF_SCRIPT = "urn:oasis:names:tc:opendocument:xmlns:script:1.0"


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


class _Refuse(Exception):
    """Raised anywhere below to refuse the file; its text is the reason."""


def inspect(path: str | os.PathLike) -> Package | Refused:
    """Package or Refused for the file at `path`; reads at most MAX_FILE_BYTES, never raises
    on a bad file."""
    p = Path(path)
    try:
        data = _read(p)
        return _inspect(p, data)
    except _Refuse as e:
        return Refused(p, str(e))
    except MemoryError:
        return Refused(p, "too large: out of memory")
    except Exception as e:  # a case the checks above missed: still a verdict, never a crash
        return Refused(p, f"damaged: unreadable ({type(e).__name__})")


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
            refused[folder] = f"cannot read the folder: {_shown(e.strerror or type(e).__name__)}"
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
        refused[p] = f"not a spreadsheet ({_shown(suffix) if suffix else 'no suffix'})"


# -- the file ---------------------------------------------------------------------------------

def _read(p: Path) -> bytes:
    """The file's bytes: a regular file only (a FIFO would block), at most MAX_FILE_BYTES."""
    try:
        fd = os.open(p, os.O_RDONLY | os.O_NONBLOCK | getattr(os, "O_CLOEXEC", 0))
    except OSError as e:
        raise _Refuse(f"cannot read: {_shown(e.strerror or type(e).__name__)}") from None
    try:
        st = os.fstat(fd)
        if not stat.S_ISREG(st.st_mode):
            raise _Refuse("not a regular file")
        if st.st_size > MAX_FILE_BYTES:
            raise _Refuse(f"too large: {_size(st.st_size)} (limit {_size(MAX_FILE_BYTES)})")
        parts, n = [], 0
        while n <= MAX_FILE_BYTES:
            block = os.read(fd, min(1 << 20, MAX_FILE_BYTES + 1 - n))
            if not block:
                break
            parts.append(block)
            n += len(block)
        if n > MAX_FILE_BYTES:  # grew while read
            raise _Refuse(f"too large: over {_size(MAX_FILE_BYTES)}")
        return b"".join(parts)
    except OSError as e:
        raise _Refuse(f"cannot read: {_shown(e.strerror or type(e).__name__)}") from None
    finally:
        os.close(fd)


def _inspect(p: Path, data: bytes) -> Package:
    digest = hashlib.sha256(data).hexdigest()
    if data.startswith(OLE_MAGIC):
        raise _Refuse(_ole_verdict(data))
    if not data.startswith(b"PK\x03\x04"):
        raise _Refuse(f"not a spreadsheet ({_what(data)})")
    z = _Zip(data)
    z.scan()
    if "mimetype" in z.names:
        kind, sheets, properties = _ods(z)
    elif "[content_types].xml" in z.folded:
        kind, sheets, properties = _ooxml(z)
    else:
        raise _Refuse("not a spreadsheet (a ZIP archive)")
    return Package(p, kind, sheets, properties, digest)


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


def _ole_verdict(data: bytes) -> str:
    """An OLE compound file: password-protected if it holds an EncryptionInfo stream (how Excel
    and LibreOffice store a password-protected .xlsx), else probably an old .xls."""
    try:
        names = _ole_names(data)
    except (struct.error, ValueError, IndexError):
        return "damaged: an unreadable OLE compound file"
    if "EncryptionInfo" in names:
        return "password-protected"
    return "not an .xlsx (an old binary .xls?)"


def _ole_names(data: bytes) -> set[str]:
    """The names in an OLE compound file's directory ([MS-CFB]); every loop is bounded by the
    number of sectors the file has, and the FAT is read only where the directory's chain goes."""
    shift = struct.unpack_from("<H", data, 30)[0]
    if shift not in (9, 12):
        raise ValueError("sector size")
    size = 1 << shift
    per = size // 4  # FAT entries a sector holds
    count = max(0, (len(data) - size) // size)  # sectors in the file
    num_fat, first_dir = struct.unpack_from("<II", data, 44)
    first_difat, num_difat = struct.unpack_from("<II", data, 68)
    wanted = min(num_fat, count)
    fat_sectors = list(struct.unpack_from("<109I", data, 76))
    s, hops = first_difat, 0
    while len(fat_sectors) < wanted and s < count and hops < min(num_difat, count):
        fat_sectors += struct.unpack_from(f"<{per - 1}I", data, (s + 1) * size)
        s = struct.unpack_from("<I", data, (s + 2) * size - 4)[0]
        hops += 1
    fat_sectors = fat_sectors[:wanted]

    def following(s: int) -> int:
        i = s // per
        if i >= len(fat_sectors) or fat_sectors[i] >= count:
            return count  # the end
        return struct.unpack_from("<I", data, (fat_sectors[i] + 1) * size + s % per * 4)[0]

    names, s, seen = set(), first_dir, set()
    while s < count and s not in seen:
        seen.add(s)
        for off in range((s + 1) * size, (s + 2) * size, 128):
            length, kind = struct.unpack_from("<HB", data, off + 64)
            if kind in (1, 2, 5) and 2 <= length <= 64:
                names.add(data[off:off + length - 2].decode("utf-16-le", "replace"))
        s = following(s)
    return names


# -- the zip ----------------------------------------------------------------------------------

_EOCD = struct.Struct("<4s4H2LH")  # end of central directory
_ZIP64_LOCATOR = struct.Struct("<4sLQL")
_ZIP64_EOCD = struct.Struct("<4sQ2H2L4Q")
_CENTRAL = struct.Struct("<4s6H3L5H2L")
_LOCAL = struct.Struct("<4s5H3L2H")


@dataclass
class _Entry:
    name: str
    method: int
    crc: int
    compressed: int
    size: int
    start: int  # where its data starts in the file


class _Zip:
    """A zip read from bytes by its central directory, checked before anything is inflated:
    entry count, names, sizes declared, local headers that agree and do not overlap."""

    def __init__(self, data: bytes):
        self.data = memoryview(data)
        self.entries: dict[str, _Entry] = {}
        self._read_directory(data)
        self.names = list(self.entries)
        self.folded = {n.casefold(): n for n in self.names}

    def _read_directory(self, data: bytes) -> None:
        at = data.rfind(b"PK\x05\x06", max(0, len(data) - _EOCD.size - 65535))
        if at < 0 or at + _EOCD.size > len(data):
            raise _Refuse("damaged: truncated zip (no central directory)")
        _, disk, cd_disk, _, count, cd_size, cd_offset, _ = _EOCD.unpack_from(data, at)
        if 0xFFFF in (count, disk, cd_disk) or 0xFFFFFFFF in (cd_size, cd_offset):
            loc = at - _ZIP64_LOCATOR.size
            if loc < 0 or data[loc:loc + 4] != b"PK\x06\x07":
                raise _Refuse("damaged: truncated zip (no zip64 directory)")
            z64 = _ZIP64_LOCATOR.unpack_from(data, loc)[2]
            if z64 + _ZIP64_EOCD.size > loc or data[z64:z64 + 4] != b"PK\x06\x06":
                raise _Refuse("damaged: truncated zip (no zip64 directory)")
            _, _, _, _, disk, cd_disk, _, count, cd_size, cd_offset = _ZIP64_EOCD.unpack_from(data, z64)
            end = z64
        else:
            end = at
        if disk or cd_disk:
            raise _Refuse("damaged: a split zip")
        if count > MAX_ENTRIES:
            raise _Refuse(f"too large: {count} zip entries (limit {MAX_ENTRIES})")
        if cd_size > MAX_CENTRAL_BYTES:
            raise _Refuse(f"too large: a {_size(cd_size)} zip directory (limit {_size(MAX_CENTRAL_BYTES)})")
        if cd_offset + cd_size > end:
            raise _Refuse("damaged: truncated zip (directory beyond the end)")
        pos, stop, n = cd_offset, cd_offset + cd_size, 0
        total, headers, folded = 0, {}, set()
        while pos < stop:
            if pos + _CENTRAL.size > stop or data[pos:pos + 4] != b"PK\x01\x02":
                raise _Refuse("damaged: a broken zip directory")
            (_, _, _, flags, method, _, _, crc, csize, usize, nlen, xlen, clen, _, _, _,
             offset) = _CENTRAL.unpack_from(data, pos)
            raw = bytes(data[pos + _CENTRAL.size:pos + _CENTRAL.size + nlen])
            extra = bytes(data[pos + _CENTRAL.size + nlen:pos + _CENTRAL.size + nlen + xlen])
            pos += _CENTRAL.size + nlen + xlen + clen
            n += 1
            if n > MAX_ENTRIES:
                raise _Refuse(f"too large: over {MAX_ENTRIES} zip entries")
            usize, csize, offset = _zip64_sizes(extra, usize, csize, offset)
            try:
                name = raw.decode("utf-8" if flags & 0x800 else "cp437")
            except UnicodeDecodeError:
                raise _Refuse("damaged: an entry name that is not UTF-8") from None
            total += usize
            if total > MAX_TOTAL_BYTES:
                declared = total + sum(_zip64_rest(data, pos, stop))
                raise _Refuse(f"too large: {_size(declared)} uncompressed (limit {_size(MAX_TOTAL_BYTES)})")
            if name.casefold() in folded:
                raise _Refuse(f"damaged: two zip entries named {_shown(name)}")
            folded.add(name.casefold())
            self._check_entry(name, flags, method, csize, usize)
            start = self._local(data, offset, raw, csize)
            self.entries[name] = _Entry(name, method, crc, csize, usize, start)
            headers[name] = offset
        if pos != stop:
            raise _Refuse("damaged: a broken zip directory")
        spans = sorted((headers[e.name], e.start + e.compressed) for e in self.entries.values())
        for (_, end_a), (start_b, _) in zip(spans, spans[1:]):
            if end_a > start_b:
                raise _Refuse("damaged: overlapping zip entries")
        if spans and spans[-1][1] > cd_offset:
            raise _Refuse("damaged: zip entries overlap its directory")

    def _check_entry(self, name: str, flags: int, method: int, csize: int, usize: int) -> None:
        shown = _shown(name)
        parts = name.split("/")
        if (not name or name.startswith("/") or "\\" in name or ".." in parts or ":" in parts[0]
                or any(not c.isprintable() for c in name)):
            raise _Refuse(f"damaged: an unsafe entry name {shown}")
        if flags & 0x1:
            raise _Refuse("password-protected (encrypted zip entries)")
        if method not in (0, 8):
            raise _Refuse(f"damaged: unsupported compression (method {method}) in {shown}")
        if usize > MAX_ENTRY_BYTES:
            raise _Refuse(f"too large: {shown} is {_size(usize)} uncompressed "
                          f"(limit {_size(MAX_ENTRY_BYTES)})")
        if usize > RATIO_FLOOR and usize > MAX_RATIO * csize:
            raise _Refuse(f"too large: {shown} inflates {usize // max(csize, 1)} times "
                          f"(limit {MAX_RATIO}; a zip bomb?)")
        if (method == 0 and csize != usize) or (method == 8 and csize > usize + usize // 1000 + 64):
            raise _Refuse(f"damaged: impossible sizes declared for {shown}")

    def _local(self, data: bytes, offset: int, raw: bytes, csize: int) -> int:
        """Where the entry's data starts, after checking its local header names it too."""
        if offset + _LOCAL.size > len(data) or data[offset:offset + 4] != b"PK\x03\x04":
            raise _Refuse("damaged: truncated zip (an entry is missing)")
        nlen, xlen = _LOCAL.unpack_from(data, offset)[9:11]
        if bytes(data[offset + _LOCAL.size:offset + _LOCAL.size + nlen]) != raw:
            raise _Refuse("damaged: a zip entry's names disagree")
        start = offset + _LOCAL.size + nlen + xlen
        if start + csize > len(data):
            raise _Refuse("damaged: truncated zip")
        return start

    # -- reading entries ---------------------------------------------------------------------

    def inflate(self, name: str, limit: int | None = None) -> Iterator[bytes]:
        """The entry's bytes in chunks of at most CHUNK: never more than it declares (nor than
        `limit`), checked against its CRC at the end."""
        e = self.entries[name]
        if limit is not None and e.size > limit:
            raise _Refuse(f"too large: {_shown(name)} is {_size(e.size)} (limit {_size(limit)})")
        raw = self.data[e.start:e.start + e.compressed]
        crc, produced = 0, 0
        if e.size == 0 and e.compressed == 0:
            pass
        elif e.method == 0:
            for i in range(0, len(raw), CHUNK):
                block = bytes(raw[i:i + CHUNK])
                crc = zlib.crc32(block, crc)
                produced += len(block)
                yield block
        else:
            d, pos = zlib.decompressobj(-15), 0
            while not d.eof:
                if d.unconsumed_tail:
                    block = d.decompress(d.unconsumed_tail, CHUNK)
                elif pos < len(raw):
                    block = d.decompress(raw[pos:pos + CHUNK], CHUNK)
                    pos += CHUNK
                else:
                    block = d.decompress(b"", CHUNK)  # output zlib still holds
                    if not block:
                        break
                if block:
                    produced += len(block)
                    if produced > e.size:
                        raise _Refuse(f"too large: {_shown(name)} inflates beyond its declared "
                                      f"{_size(e.size)} (a zip bomb?)")
                    crc = zlib.crc32(block, crc)
                    yield block
            if not d.eof:
                raise _Refuse(f"damaged: {_shown(name)} is cut short")
        if produced != e.size:
            raise _Refuse(f"damaged: {_shown(name)} is not the size it declares")
        if crc != e.crc:
            raise _Refuse(f"damaged: {_shown(name)} fails its CRC check")

    def scan(self) -> None:
        """Inflate every entry (LibreOffice may read any of them) and refuse markup declarations
        and XML in an encoding other than UTF-8."""
        for name in self.names:
            head, tail = b"", b""
            for block in self.inflate(name):
                if len(head) < 256:
                    head += block[:256]
                    if len(head) >= 256:
                        _check_encoding(name, head)
                hay = tail + block
                _check_markup(name, hay)
                tail = hay[-24:]
            if len(head) < 256:
                _check_encoding(name, head)

    def part(self, name: str) -> str | None:
        """The entry named `name`, matched as OPC does, ignoring case."""
        return self.folded.get(name.casefold())


def _zip64_sizes(extra: bytes, usize: int, csize: int, offset: int) -> tuple[int, int, int]:
    """Sizes and offset from the zip64 extra field, where the central record holds 0xFFFFFFFF."""
    i = 0
    while i + 4 <= len(extra):
        tag, length = struct.unpack_from("<HH", extra, i)
        if tag == 1:
            values = list(struct.unpack_from(f"<{min(length, len(extra) - i - 4) // 8}Q", extra, i + 4))
            wanted = [usize == 0xFFFFFFFF, csize == 0xFFFFFFFF, offset == 0xFFFFFFFF]
            if sum(wanted) > len(values):
                raise _Refuse("damaged: a broken zip64 field")
            if wanted[0]:
                usize = values.pop(0)
            if wanted[1]:
                csize = values.pop(0)
            if wanted[2]:
                offset = values.pop(0)
            break
        i += 4 + length
    return usize, csize, offset


def _zip64_rest(data: bytes, pos: int, stop: int) -> Iterator[int]:
    """The declared sizes of the entries after `pos`, for the message only."""
    while pos + _CENTRAL.size <= stop and data[pos:pos + 4] == b"PK\x01\x02":
        fields = _CENTRAL.unpack_from(data, pos)
        nlen, xlen, clen = fields[10:13]
        extra = bytes(data[pos + _CENTRAL.size + nlen:pos + _CENTRAL.size + nlen + xlen])
        yield _zip64_sizes(extra, fields[9], fields[8], fields[16])[0]
        pos += _CENTRAL.size + nlen + xlen + clen


_UTF16_DECLARATIONS = tuple(word.encode(encoding) for word in ("<!DOCTYPE", "<!ENTITY")
                            for encoding in ("utf-16-le", "utf-16-be"))
_WIDE_STARTS = (b"\xfe\xff", b"\xff\xfe", b"\x00\x00\xfe\xff", b"\x00\x00\x00<", b"<\x00\x00\x00",
                b"\x00<\x00?", b"<\x00?\x00", b"\x4c\x6f\xa7\x94")  # UTF-16/32 BOMs, signatures; EBCDIC
_ENCODING = re.compile(rb"""^(?:\xef\xbb\xbf)?<\?xml[^>]*?\bencoding\s*=\s*["']([^"']{0,40})["']""")


_LIBRARY_DOCTYPE = re.compile(  # what LibreOffice writes atop its Basic and dialog libraries
    rb'<!DOCTYPE [A-Za-z:]{1,40} PUBLIC "-//OpenOffice\.org//DTD OfficeDocument 1\.0//EN" '
    rb'"[a-z]{1,20}\.dtd">')
_LIBRARIES = ("Basic/", "Dialogs/")


def _check_markup(name: str, hay: bytes) -> None:
    """Refuse a DTD or an entity declaration (in any case, or in UTF-16) anywhere in `hay`; but
    in an .ods's macro libraries (never parsed here, never run by the checker) the one external
    DOCTYPE LibreOffice always writes there, which declares nothing, is allowed."""
    i = hay.find(b"<!")
    while i >= 0:
        word = hay[i + 2:i + 9].upper()
        if word.startswith(b"DOCTYPE"):
            if not (name.startswith(_LIBRARIES) and _LIBRARY_DOCTYPE.match(hay, i)):
                raise _Refuse(f"hostile XML: a DTD in {_shown(name)}")
        if word.startswith(b"ENTITY"):
            raise _Refuse(f"hostile XML: an entity declaration in {_shown(name)}")
        i = hay.find(b"<!", i + 2)
    for wide in _UTF16_DECLARATIONS:
        if wide in hay:
            raise _Refuse(f"hostile XML: a declaration in UTF-16 in {_shown(name)}")


def _check_encoding(name: str, head: bytes) -> None:
    """Refuse XML that is not UTF-8 (the byte scan only sees ASCII-compatible text)."""
    if head.startswith(_WIDE_STARTS):
        raise _Refuse(f"hostile XML: not UTF-8 text in {_shown(name)}")
    m = _ENCODING.match(head)
    if m and m.group(1).lower() not in (b"utf-8", b"utf8"):
        encoding = _shown(m.group(1).decode("ascii", "replace"))
        raise _Refuse(f"hostile XML: encoding {encoding} in {_shown(name)} (only UTF-8 is read)")


# -- XML --------------------------------------------------------------------------------------

def _parser(name: str) -> expat.XMLParserType:
    """An expat parser for the entry `name` (already scanned: no declarations) reading UTF-8
    whatever the file says, names as 'namespace local'; a DTD or an entity declaration is
    refused again here, and entities are never resolved."""
    shown = _shown(name)

    def no_dtd(*_):
        raise _Refuse(f"hostile XML: a DTD in {shown}")

    def no_entity(*_):
        raise _Refuse(f"hostile XML: an entity declaration in {shown}")

    p = expat.ParserCreate("utf-8", " ")
    p.SetParamEntityParsing(expat.XML_PARAM_ENTITY_PARSING_NEVER)
    p.StartDoctypeDeclHandler = no_dtd
    p.EntityDeclHandler = no_entity
    p.ExternalEntityRefHandler = no_entity
    p.buffer_text = True
    return p


def _feed(z: _Zip, name: str, p: expat.XMLParserType, limit: int | None = MAX_SMALL_PART) -> None:
    """Stream the entry through `p`, a chunk at a time."""
    try:
        for block in z.inflate(name, limit):
            p.Parse(block, False)
        p.Parse(b"", True)
    except expat.ExpatError as e:
        raise _Refuse(f"damaged: unreadable XML in {_shown(name)} (line {e.lineno})") from None


def _parse(z: _Zip, name: str, start=None, end=None, text=None, limit: int | None = MAX_SMALL_PART) -> None:
    """Stream the entry through expat, calling start(name, attrs), end(name), text(data)."""
    p = _parser(name)
    if start:
        p.StartElementHandler = start
    if end:
        p.EndElementHandler = end
    if text:
        p.CharacterDataHandler = text
    _feed(z, name, p, limit)


def _local(name: str) -> str:
    return name.rpartition(" ")[2]


def _attr(attrs: dict[str, str], local: str, ns: str | None = None) -> str | None:
    """The attribute `local`, in namespace `ns` (None: no namespace, as OOXML's attributes)."""
    return attrs.get(local if ns is None else f"{ns} {local}")


def _check_formula(formula: str, sheet: str) -> None:
    """Refuse a formula calling WEBSERVICE or DDE, or naming a sheet by URL ('file:///x'#$A.A1)."""
    low = formula[:MAX_FORMULA].lower()
    if "webservice" in low or "dde" in low or "'" in low:
        m = EXTERNAL_FORMULA.search(low)
        if m:
            call = m.group().split("(")[0].strip().upper().removeprefix("_XLFN.")
            what = "a formula naming a URL" if m.group().startswith("'") else f"a {call} formula"
            raise _Refuse(f"links to other files ({what} in sheet {_shown(sheet)}): not opened")


# -- Office Open XML (.xlsx, .xlsm) -----------------------------------------------------------

SPREADSHEETML = ("http://schemas.openxmlformats.org/spreadsheetml/2006/main",
                 "http://purl.oclc.org/ooxml/spreadsheetml/main")  # transitional, strict
_C, _ROW, _F, _DIMENSION, _SHEET, _EXTERNAL_REFERENCE = (
    {f"{ns} {local}" for ns in SPREADSHEETML}
    for local in ("c", "row", "f", "dimension", "sheet", "externalReference"))


def _ooxml(z: _Zip) -> tuple[str, tuple[str, ...], dict[str, str]]:
    for name in z.names:
        if name.lower().startswith(EXTERNAL_PARTS):
            raise _Refuse(EXTERNAL if name.lower().startswith(EXTERNAL_PARTS[0]) else CONNECTION)
    defaults, overrides = {}, {}

    def content_type(name, attrs):
        if _local(name) == "Default":
            defaults[(_attr(attrs, "Extension") or "").lower()] = (_attr(attrs, "ContentType") or "").lower()
        elif _local(name) == "Override":
            part = unquote(_attr(attrs, "PartName") or "").lstrip("/").casefold()
            overrides[part] = (_attr(attrs, "ContentType") or "").lower()

    _parse(z, z.part("[Content_Types].xml"), content_type)
    rels = {name: _rels(z, name) for name in z.names if name.lower().endswith(".rels")}
    for found in rels.values():
        for rtype, _, external in found.values():
            if rtype.endswith("/externallink") or (external and not rtype.endswith("/hyperlink")):
                raise _Refuse(EXTERNAL)
    root = rels.get(z.part("_rels/.rels") or "", {})
    main = next((_target(z, "", t) for rt, t, _ in root.values() if rt.endswith("/officedocument")), None)
    if main is None:
        raise _Refuse("not a spreadsheet (no main document in the package)")
    ctype = overrides.get(main.casefold()) or defaults.get(posixpath.splitext(main)[1][1:].lower(), "")
    kind = OOXML_KINDS.get(ctype)
    if kind is None:
        raise _Refuse(OOXML_OTHERS.get(ctype, f"not a spreadsheet (a document of type {_shown(ctype)})"))
    book_rels = rels.get(z.part(_rels_of(main)) or "", {})
    sheets, external = [], []

    def workbook(name, attrs):
        if name in _SHEET:
            sheets.append((_attr(attrs, "name") or "", _rel_id(attrs)))
            if len(sheets) > MAX_SHEETS:
                raise _Refuse(f"too large: over {MAX_SHEETS} sheets")
        elif name in _EXTERNAL_REFERENCE:
            external.append(name)

    _parse(z, main, workbook)
    if external:
        raise _Refuse(EXTERNAL)
    names = tuple(n for n, _ in sheets)
    _check_layout(names)
    counts = {"cells": 0, "elements": 0}  # over all the sheets
    folder, parsed = posixpath.dirname(main), set()
    for sheet, rid in sheets:
        rtype, target, _ = book_rels.get(rid, ("", "", False))
        part = _target(z, folder, target) if target else None
        if rtype.endswith("/worksheet"):
            if part is None:
                raise _Refuse(f"damaged: sheet {_shown(sheet)} has no part")
            if part not in parsed:  # two sheets naming one part: read once
                parsed.add(part)
                _sheet(z, part, sheet, counts)
    custom = next((_target(z, "", t) for rt, t, _ in root.values() if rt.endswith("/custom-properties")),
                  None) or z.part("docProps/custom.xml")
    return kind, names, _custom(z, custom) if custom else {}


def _rels(z: _Zip, name: str) -> dict[str, tuple[str, str, bool]]:
    """A .rels part: id -> (type in lower case, target, whether its target mode is External)."""
    out = {}

    def start(tag, attrs):
        if _local(tag) == "Relationship":
            external = (_attr(attrs, "TargetMode") or "").lower() == "external"
            rtype = (_attr(attrs, "Type") or "").lower()
            out.setdefault(_attr(attrs, "Id") or "", (rtype, _attr(attrs, "Target") or "", external))

    _parse(z, name, start)
    return out


def _rels_of(part: str) -> str:
    folder, base = posixpath.split(part)
    return posixpath.join(folder, "_rels", base + ".rels")


def _rel_id(attrs: dict[str, str]) -> str:
    for key, value in attrs.items():
        uri, _, loc = key.rpartition(" ")
        if loc == "id" and uri.endswith("/relationships"):
            return value
    return ""


def _target(z: _Zip, folder: str, target: str) -> str | None:
    """The entry a relationship's target names, relative to the source part's folder."""
    path = target[1:] if target.startswith("/") else posixpath.join(folder, target)
    parts: list[str] = []
    for seg in path.split("/"):
        if seg == "..":
            if not parts:
                return None
            parts.pop()
        elif seg not in ("", "."):
            parts.append(seg)
    joined = "/".join(parts)
    return z.part(joined) or z.part(unquote(joined))


def _sheet(z: _Zip, part: str, sheet: str, counts: dict[str, int]) -> None:
    """Refuse a worksheet that declares or holds more than MAX_ROWS rows (or, with the others,
    more than MAX_CELLS cells), or whose formulas reach out (WEBSERVICE, DDE, a file: sheet).
    Text and end tags are only reported inside <f> (a sheet has ~40,000 elements)."""
    shown = _shown(sheet)
    row = [0]
    formula: list[str] = []
    p = _parser(part)

    def start(name, attrs):
        counts["elements"] += 1
        if counts["elements"] > MAX_ELEMENTS:
            raise _Refuse(f"too large: over {MAX_ELEMENTS} XML elements (at sheet {shown})")
        if name in _C:
            counts["cells"] += 1
            if counts["cells"] > MAX_CELLS:
                raise _Refuse(f"too large: over {MAX_CELLS} cells (at sheet {shown})")
        elif name in _ROW:
            r = attrs.get("r")
            row[0] = _number(r, sheet) if r is not None else row[0] + 1
            if row[0] > MAX_ROWS:
                raise _Refuse(f"too large: sheet {shown} holds rows to {row[0]} (limit {MAX_ROWS})")
        elif name in _F:
            formula.clear()
            p.CharacterDataHandler, p.EndElementHandler = text, end
        elif name in _DIMENSION:
            refs = re.findall(r"[A-Za-z]{0,3}\$?(\d+)", attrs.get("ref") or "")
            last = max((_number(r, sheet) for r in refs), default=0)
            if last > MAX_ROWS:
                raise _Refuse(f"too large: sheet {shown} declares {last} rows (limit {MAX_ROWS})")

    def end(name):
        if name in _F:
            _check_formula("".join(formula), sheet)
            p.CharacterDataHandler = p.EndElementHandler = None

    def text(data):
        if sum(map(len, formula)) < MAX_FORMULA:
            formula.append(data)

    p.StartElementHandler = start
    _feed(z, part, p, MAX_ENTRY_BYTES)


def _number(text: str, sheet: str) -> int:
    if not text.isdigit() or len(text) > 12:
        if text.isdigit():
            return 10 ** 12
        raise _Refuse(f"damaged: a bad row number in sheet {_shown(sheet)}")
    return int(text)


def _custom(z: _Zip, part: str) -> dict[str, str]:
    """docProps/custom.xml: each property's name and its value's text (vt:lpwstr, vt:i4, …);
    a name given twice keeps its first value."""
    out: dict[str, str] = {}
    state = {"name": None, "depth": 0, "text": []}

    def start(name, attrs):
        state["depth"] += 1
        if _local(name) == "property" and state["depth"] == 2:
            state["name"], state["text"] = _attr(attrs, "name") or "", []

    def end(name):
        if _local(name) == "property" and state["depth"] == 2 and state["name"] is not None:
            out.setdefault(state["name"], "".join(state["text"]))
            state["name"] = None
        state["depth"] -= 1

    def text(data):
        if state["name"] is not None and state["depth"] >= 3:
            state["text"].append(data)

    _parse(z, part, start, end, text)
    return out


def _check_layout(names: tuple[str, ...]) -> None:
    missing = [n for n in REQUIRED_SHEETS if n not in names]
    if missing:
        plural = "s" if len(missing) > 1 else ""
        raise _Refuse(f"layout not recognised: no sheet{plural} {', '.join(missing)}")


# -- OpenDocument (.ods) ----------------------------------------------------------------------

def _ods(z: _Zip) -> tuple[str, tuple[str, ...], dict[str, str]]:
    mimetype = b"".join(z.inflate("mimetype", 1000)).strip()
    if mimetype != ODS_MIMETYPE:
        what = mimetype.decode("ascii", "replace").rpartition(".")[2] or "unknown"
        raise _Refuse(f"not a spreadsheet (an OpenDocument {_shown(what)})")
    encrypted = []
    manifest = z.part("META-INF/manifest.xml")

    def entry(name, attrs):
        if _local(name) == "encryption-data":
            encrypted.append(name)

    if manifest:
        _parse(z, manifest, entry)
    if encrypted:
        raise _Refuse("password-protected")
    content = z.part("content.xml")
    if content is None:
        raise _Refuse("damaged: no content.xml")
    sheets = _ods_content(z, content)
    styles = z.part("styles.xml")
    if styles:
        _parse(z, styles, _links_only(styles), limit=MAX_ENTRY_BYTES)
    _check_layout(sheets)
    meta = z.part("meta.xml")
    return "ods", sheets, _ods_meta(z, meta) if meta else {}


def _check_link(uri: str, local: str, attrs: dict[str, str]) -> None:
    """Refuse an ODF element that refers out of the package (a clickable text:a excepted), or
    binds a macro that is not the document's own (one of LibreOffice's installed macros would
    run outside macro security: CVE-2019-9851)."""
    if (uri == ODF_TABLE and local in ("table-source", "cell-range-source", "dde-link", "dde-source")
            or uri == ODF_OFFICE and local == "dde-source"):
        raise _Refuse(EXTERNAL)
    if uri == ODF_SCRIPT and local == "event-listener" and _attr(attrs, "macro-name", ODF_SCRIPT) \
            and _attr(attrs, "location", ODF_SCRIPT) != "document":
        raise _Refuse(FOREIGN_MACRO)
    href = _attr(attrs, "href", XLINK)
    if href is None:
        return
    low = href.strip().lower()
    if low.startswith("vnd.sun.star.script:"):
        query = dict(p.partition("=")[::2] for p in low.partition("?")[2].split("&"))
        if query.get("location") != "document":
            raise _Refuse(FOREIGN_MACRO)
    elif low.startswith("macro:"):
        raise _Refuse(FOREIGN_MACRO)
    elif not (uri == ODF_TEXT and local == "a") and _outside(href):
        raise _Refuse(EXTERNAL)


def _links_only(part: str):
    """A start handler checking links only (and the element count)."""
    count = [0]

    def start(name: str, attrs: dict[str, str]) -> None:
        count[0] += 1
        if count[0] > MAX_ELEMENTS:
            raise _Refuse(f"too large: over {MAX_ELEMENTS} XML elements in {_shown(part)}")
        uri, _, local = name.rpartition(" ")
        _check_link(uri, local, attrs)
    return start


def _outside(href: str) -> bool:
    """Whether an xlink:href leaves the package: a URL or drive, an absolute path, '..'."""
    href = href.strip()
    if href.startswith("#"):
        return False
    if re.match(r"[A-Za-z][A-Za-z0-9+.-]*:", href) or href.startswith("/") or "\\" in href:
        return True
    return ".." in href.split("/")


CELLS = ("table-cell", "covered-table-cell")


def _ods_content(z: _Zip, part: str) -> tuple[str, ...]:
    """content.xml, streamed: the names of the sheets (office:spreadsheet's table:table);
    refuses links out of the package, WEBSERVICE/DDE formulas, a sheet holding non-empty rows
    beyond MAX_ROWS, and more than MAX_CELLS non-empty cells (repeats multiplied out)."""
    names: list[str] = []
    stack: list[tuple[str, str]] = []
    s = {"sheet": "", "rows": 0, "repeat": 1, "cells": 0, "row_cells": 0, "cell": 0, "filled": False,
         "elements": 0}

    def filled() -> None:
        if s["cell"] and not s["filled"]:
            s["filled"] = True
            s["row_cells"] += s["cell"]

    def start(name, attrs):
        if len(stack) > MAX_DEPTH:
            raise _Refuse(f"too large: XML nested over {MAX_DEPTH} deep in {_shown(part)}")
        s["elements"] += 1
        if s["elements"] > MAX_ELEMENTS:
            raise _Refuse(f"too large: over {MAX_ELEMENTS} XML elements in {_shown(part)}")
        uri, _, local = name.rpartition(" ")
        _check_link(uri, local, attrs)
        parent = stack[-1] if stack else ("", "")
        stack.append((uri, local))
        if parent[0] == ODF_TABLE and parent[1] in CELLS:
            filled()  # a text:p, a frame, an annotation
        if uri != ODF_TABLE:
            return
        if local == "table" and parent == (ODF_OFFICE, "spreadsheet"):
            s["sheet"], s["rows"] = _attr(attrs, "name", ODF_TABLE) or "", 0
            names.append(s["sheet"])
        elif local == "table-row":
            s["repeat"], s["row_cells"] = _count(_attr(attrs, "number-rows-repeated", ODF_TABLE)), 0
        elif local in CELLS:
            s["cell"], s["filled"] = _count(_attr(attrs, "number-columns-repeated", ODF_TABLE)), False
            formula = _attr(attrs, "formula", ODF_TABLE)
            if formula:
                _check_formula(formula, s["sheet"])
            if formula or _attr(attrs, "value-type", ODF_OFFICE):
                filled()

    def end(name):
        uri, local = stack.pop()
        if uri != ODF_TABLE:
            return
        if local in CELLS:
            s["cell"] = 0
        elif local == "table-row":
            if s["row_cells"]:
                last = s["rows"] + s["repeat"]
                if last > MAX_ROWS:
                    raise _Refuse(f"too large: sheet {_shown(s['sheet'])} holds rows to {last} "
                                  f"(limit {MAX_ROWS})")
                s["cells"] += s["repeat"] * s["row_cells"]
                if s["cells"] > MAX_CELLS:
                    raise _Refuse(f"too large: over {MAX_CELLS} cells (at sheet {_shown(s['sheet'])})")
            s["rows"] += s["repeat"]

    _parse(z, part, start, end, limit=MAX_ENTRY_BYTES)
    return tuple(names)


def _count(text: str | None) -> int:
    """A repeat count: 1 when absent; at least 1; a huge or odd one as 10**12 (refused later
    if the row or cell holds anything)."""
    if text is None:
        return 1
    text = text.strip()
    if not text.isdigit() or len(text) > 12:
        return 10 ** 12
    return max(1, int(text))


def _ods_meta(z: _Zip, part: str) -> dict[str, str]:
    """meta.xml's <meta:user-defined meta:name=…> properties, as text (the first of a name)."""
    out: dict[str, str] = {}
    state = {"name": None, "text": []}

    def start(name, attrs):
        if name == f"{ODF_META} user-defined":
            state["name"], state["text"] = _attr(attrs, "name", ODF_META) or "", []

    def end(name):
        if name == f"{ODF_META} user-defined" and state["name"] is not None:
            out.setdefault(state["name"], "".join(state["text"]))
            state["name"] = None

    def text(data):
        if state["name"] is not None:
            state["text"].append(data)

    _parse(z, part, start, end, text)
    return out


# -- messages ---------------------------------------------------------------------------------

def _shown(text: str, limit: int = MAX_SHOWN) -> str:
    """Text from the file as a message may show it: printable characters only, at most `limit`."""
    clean = "".join(c if c.isprintable() else "?" for c in text[:limit + 1])
    return clean if len(clean) <= limit else clean[:limit - 1] + "…"


def _size(n: int) -> str:
    """'2.1 GB', '100 MB', '230 kB', '12 B'."""
    for unit, k in (("GB", 10 ** 9), ("MB", 10 ** 6), ("kB", 10 ** 3)):
        if n >= k:
            v = n / k
            return f"{v:.1f} {unit}" if v < 9.95 else f"{v:.0f} {unit}"
    return f"{n} B"
