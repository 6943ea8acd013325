"""A returned file's zip container, read by zipfile once a raw survey of the bytes has refused
what zipfile lets through: a directory too big, miscounted or out of place, entries duplicated
(in any case), overlapping, lying about their sizes or disagreeing with their local headers.
Every entry is then inflated in bounded chunks (its declared size and CRC enforced) and
byte-scanned for markup declarations and for XML that is not UTF-8, since LibreOffice reads
parts no inspector parses (a bomb or a DTD in a chart would reach it)."""
from __future__ import annotations

import copy
import io
import re
import struct
import zipfile
import zlib
from collections.abc import Iterator
from dataclasses import dataclass

from .limits import Limits
from .reasons import Refusal, shown, size

_EOCD = struct.Struct("<4s4H2LH")  # end of central directory
_ZIP64_LOCATOR = struct.Struct("<4sLQL")
_ZIP64_EOCD = struct.Struct("<4sQ2H2L4Q")
_CENTRAL = struct.Struct("<4s6H3L5H2L")
_LOCAL = struct.Struct("<4s5H3L2H")
_ENCRYPTED, _DESCRIPTOR, _UTF8 = 0x1, 0x8, 0x800  # flag bits (_DESCRIPTOR: CRC and sizes follow the data)
BROKEN = "damaged: a broken zip directory"
NO_ZIP64 = "damaged: truncated zip (no zip64 directory)"


@dataclass(frozen=True)
class Directory:
    """The central directory as the end records declare it."""

    count: int  # entries
    size: int  # bytes
    offset: int  # where it starts


def survey(data: bytes, limits: Limits) -> Directory:
    """The central directory checked before zipfile reads it: on one disk, within the limits,
    ending where the end records start (zipfile would shift every offset by a gap), and its
    records, hopped over by their lengths, exactly as many as declared and filling it (zipfile
    would read a short last name without a word)."""
    d, end = _end_records(data)
    if d.count > limits.entries:
        raise Refusal(f"too large: {d.count} zip entries (limit {limits.entries})")
    if d.size > limits.central_bytes:
        raise Refusal(f"too large: a {size(d.size)} zip directory (limit {size(limits.central_bytes)})")
    if d.offset + d.size > end:
        raise Refusal("damaged: truncated zip (directory beyond the end)")
    if d.offset + d.size != end:
        raise Refusal(BROKEN)
    pos, n = d.offset, 0
    while pos < end:
        if pos + _CENTRAL.size > end or data[pos:pos + 4] != b"PK\x01\x02":
            raise Refusal(BROKEN)
        nlen, xlen, clen = struct.unpack_from("<3H", data, pos + 28)
        pos += _CENTRAL.size + nlen + xlen + clen
        n += 1
        if n > limits.entries:
            raise Refusal(f"too large: over {limits.entries} zip entries")
    if pos != end or n != d.count:
        raise Refusal(BROKEN)
    return d


def _end_records(data: bytes) -> tuple[Directory, int]:
    """The directory the end records declare and where those records start, found as zipfile
    finds them: the end record closing the file, else the last one in its final 64 kB, and the
    zip64 end record when a locator stands right before it."""
    at = len(data) - _EOCD.size
    if not (at >= 0 and data[at:at + 4] == b"PK\x05\x06" and data[-2:] == b"\0\0"):
        at = data.rfind(b"PK\x05\x06", max(0, len(data) - (1 << 16) - _EOCD.size))
        if at < 0 or at + _EOCD.size > len(data):
            raise Refusal("damaged: truncated zip (no central directory)")
    _, disk, cd_disk, _, count, cd_size, cd_offset, _ = _EOCD.unpack_from(data, at)
    locator = at - _ZIP64_LOCATOR.size
    if locator >= 0 and data[locator:locator + 4] == b"PK\x06\x07":
        return _zip64_end(data, locator)
    if 0xFFFF in (count, disk, cd_disk) or 0xFFFFFFFF in (cd_size, cd_offset):
        raise Refusal(NO_ZIP64)
    if disk or cd_disk:
        raise Refusal("damaged: a split zip")
    return Directory(count, cd_size, cd_offset), at


def _zip64_end(data: bytes, locator: int) -> tuple[Directory, int]:
    """The zip64 end record zipfile reads: right before the locator, where the locator points."""
    _, disk, pointed, disks = _ZIP64_LOCATOR.unpack_from(data, locator)
    at = locator - _ZIP64_EOCD.size
    if at < 0 or pointed != at or data[at:at + 4] != b"PK\x06\x06":
        raise Refusal(NO_ZIP64)
    _, _, _, _, disk64, cd_disk, _, count, cd_size, cd_offset = _ZIP64_EOCD.unpack_from(data, at)
    if disk or disks > 1 or disk64 or cd_disk:
        raise Refusal("damaged: a split zip")
    return Directory(count, cd_size, cd_offset), at


class Container:
    """A zip whose directory zipfile read, vetted entry by entry before anything is inflated;
    entries are named as the directory holds them (zipfile's own names stop at a NUL)."""

    def __init__(self, data: bytes, limits: Limits):
        self.limits = limits
        directory = survey(data, limits)
        self.zip = _open(data)
        infos = self.zip.infolist()
        if self.zip.start_dir != directory.offset or len(infos) != directory.count:
            raise Refusal(BROKEN)  # the survey and zipfile disagree: never opened
        self.entries: dict[str, zipfile.ZipInfo] = {}
        self._vet(data, infos, directory)
        self.names = tuple(self.entries)
        self.folded = {n.casefold(): n for n in self.names}

    def _vet(self, data: bytes, infos: list[zipfile.ZipInfo], directory: Directory) -> None:
        """Refuse too many bytes declared in all, a name given twice (in any case), an entry
        _check_entry refuses, a local header that disagrees, entries overlapping each other or
        the directory."""
        total, seen, spans = 0, set(), []
        for info in infos:
            name = info.orig_filename
            total += info.file_size
            if total > self.limits.total_bytes:
                declared = size(sum(i.file_size for i in infos))
                raise Refusal(f"too large: {declared} uncompressed (limit {size(self.limits.total_bytes)})")
            if name.casefold() in seen:
                raise Refusal(f"damaged: two zip entries named {shown(name)}")
            seen.add(name.casefold())
            _check_entry(info, self.limits)
            spans.append(_local(data, info))
            self.entries[name] = info
        spans.sort()
        for (_, end_a), (start_b, _) in zip(spans, spans[1:]):
            if end_a > start_b:
                raise Refusal("damaged: overlapping zip entries")
        if spans and spans[-1][1] > directory.offset:
            raise Refusal("damaged: zip entries overlap its directory")

    def part(self, name: str) -> str | None:
        """The entry named `name`, matched as OPC does, ignoring case."""
        return self.folded.get(name.casefold())

    def read(self, name: str, limit: int | None = None) -> Iterator[bytes]:
        """The entry's bytes in chunks of at most limits.chunk, never more than it declares (nor
        than `limit`): refused if it inflates to more or to fewer (a deflate stream cut short
        among them), fails its CRC, or its data runs past the end of the file."""
        info = self.entries[name]
        if limit is not None and info.file_size > limit:
            raise Refusal(f"too large: {shown(name)} is {size(info.file_size)} (limit {size(limit)})")
        # zipfile stops at the declared size and checks the CRC there: a size that lies would be
        # a CRC error, and a stream ending early with a matching CRC no error at all. Asked for a
        # byte more, and with no CRC to check, it shows each fault for its own reason below
        probe = copy.copy(info)
        probe.file_size, probe.CRC = info.file_size + 1, None
        produced, crc = 0, 0
        try:
            with self.zip.open(probe) as f:
                while block := f.read(self.limits.chunk):
                    produced += len(block)
                    if produced > info.file_size:
                        raise Refusal(f"too large: {shown(name)} inflates beyond its declared "
                                      f"{size(info.file_size)} (a zip bomb?)")
                    crc = zlib.crc32(block, crc)
                    yield block
        except EOFError:
            raise Refusal(f"damaged: {shown(name)} is cut short") from None
        except zlib.error:
            raise Refusal(f"damaged: {shown(name)} is not deflated data") from None
        except (zipfile.BadZipFile, NotImplementedError):
            raise Refusal(f"damaged: {shown(name)} cannot be read") from None
        if produced != info.file_size:
            raise Refusal(f"damaged: {shown(name)} is not the size it declares")
        if crc != info.CRC:
            raise Refusal(f"damaged: {shown(name)} fails its CRC check")

    def scan(self) -> None:
        """Inflate every entry (LibreOffice may read any of them) and refuse markup declarations
        and XML in an encoding other than UTF-8."""
        for name in self.names:
            head, tail = b"", b""
            for block in self.read(name):
                if len(head) < 256:
                    head += block[:256]
                    if len(head) >= 256:
                        _check_encoding(name, head)
                hay = tail + block
                _check_markup(name, hay)
                tail = hay[-24:]
            if len(head) < 256:
                _check_encoding(name, head)


def _open(data: bytes) -> zipfile.ZipFile:
    try:
        return zipfile.ZipFile(io.BytesIO(data))
    except UnicodeDecodeError:
        raise Refusal("damaged: an entry name that is not UTF-8") from None
    except (zipfile.BadZipFile, NotImplementedError, ValueError, struct.error):
        raise Refusal(BROKEN) from None


def _check_entry(info: zipfile.ZipInfo, limits: Limits) -> None:
    """Refuse an entry for its name, its encryption, its method or the sizes it declares."""
    name, method, csize, usize = info.orig_filename, info.compress_type, info.compress_size, info.file_size
    parts = name.split("/")
    if (not name or name.startswith("/") or "\\" in name or ".." in parts or ":" in parts[0]
            or not name.isprintable()):
        raise Refusal(f"damaged: an unsafe entry name {shown(name)}")
    if info.flag_bits & _ENCRYPTED:
        raise Refusal("password-protected (encrypted zip entries)")
    if method not in (zipfile.ZIP_STORED, zipfile.ZIP_DEFLATED):
        raise Refusal(f"damaged: unsupported compression (method {method}) in {shown(name)}")
    if usize > limits.entry_bytes:
        raise Refusal(f"too large: {shown(name)} is {size(usize)} uncompressed "
                      f"(limit {size(limits.entry_bytes)})")
    if usize > limits.ratio_floor and usize > limits.ratio * csize:
        raise Refusal(f"too large: {shown(name)} inflates {usize // max(csize, 1)} times "
                      f"(limit {limits.ratio}; a zip bomb?)")
    if (method == zipfile.ZIP_STORED and csize != usize
            or method == zipfile.ZIP_DEFLATED and csize > usize + usize // 1000 + 64):
        raise Refusal(f"damaged: impossible sizes declared for {shown(name)}")


def _local(data: bytes, info: zipfile.ZipInfo) -> tuple[int, int]:
    """Where the entry's local header starts and its data ends, once the header names it as the
    directory does and agrees on the method (and on the CRC and sizes, unless they follow the
    data)."""
    at = info.header_offset
    if at + _LOCAL.size > len(data) or data[at:at + 4] != b"PK\x03\x04":
        raise Refusal("damaged: truncated zip (an entry is missing)")
    _, _, flags, method, _, _, crc, csize, usize, nlen, xlen = _LOCAL.unpack_from(data, at)
    raw = info.orig_filename.encode("utf-8" if info.flag_bits & _UTF8 else "cp437")
    if data[at + _LOCAL.size:at + _LOCAL.size + nlen] != raw:
        raise Refusal("damaged: a zip entry's names disagree")
    if method != info.compress_type or not flags & _DESCRIPTOR and (
            crc != info.CRC or csize not in (info.compress_size, 0xFFFFFFFF)
            or usize not in (info.file_size, 0xFFFFFFFF)):
        raise Refusal(f"damaged: the headers of {shown(info.orig_filename)} disagree")
    end = at + _LOCAL.size + nlen + xlen + info.compress_size
    if end > len(data):
        raise Refusal("damaged: truncated zip")
    return at, end


# -- the byte scan ----------------------------------------------------------------------------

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
                raise Refusal(f"hostile XML: a DTD in {shown(name)}")
        if word.startswith(b"ENTITY"):
            raise Refusal(f"hostile XML: an entity declaration in {shown(name)}")
        i = hay.find(b"<!", i + 2)
    for wide in _UTF16_DECLARATIONS:
        if wide in hay:
            raise Refusal(f"hostile XML: a declaration in UTF-16 in {shown(name)}")


def _check_encoding(name: str, head: bytes) -> None:
    """Refuse XML that is not UTF-8 (the byte scan only sees ASCII-compatible text)."""
    if head.startswith(_WIDE_STARTS):
        raise Refusal(f"hostile XML: not UTF-8 text in {shown(name)}")
    m = _ENCODING.match(head)
    if m and m.group(1).lower() not in (b"utf-8", b"utf8"):
        encoding = shown(m.group(1).decode("ascii", "replace"))
        raise Refusal(f"hostile XML: encoding {encoding} in {shown(name)} (only UTF-8 is read)")
