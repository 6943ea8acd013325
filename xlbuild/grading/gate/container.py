"""A returned file's zip container, read from its bytes by its central directory and checked
before anything is inflated (entry count, names, sizes declared, local headers that agree and
do not overlap). Every entry is then inflated in bounded chunks (its declared size and CRC
enforced) and byte-scanned for markup declarations and for XML that is not UTF-8, since
LibreOffice reads parts no inspector parses (a bomb or a DTD in a chart would reach it)."""
from __future__ import annotations

import re
import struct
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


@dataclass
class _Entry:
    name: str
    method: int
    crc: int
    compressed: int
    size: int
    start: int  # where its data starts in the file


class Container:
    """A zip read from bytes by its central directory, checked before anything is inflated:
    entry count, names, sizes declared, local headers that agree and do not overlap."""

    def __init__(self, data: bytes, limits: Limits):
        self.limits = limits
        self.data = memoryview(data)
        self.entries: dict[str, _Entry] = {}
        self._read_directory(data)
        self.names = list(self.entries)
        self.folded = {n.casefold(): n for n in self.names}

    def _read_directory(self, data: bytes) -> None:
        at = data.rfind(b"PK\x05\x06", max(0, len(data) - _EOCD.size - 65535))
        if at < 0 or at + _EOCD.size > len(data):
            raise Refusal("damaged: truncated zip (no central directory)")
        _, disk, cd_disk, _, count, cd_size, cd_offset, _ = _EOCD.unpack_from(data, at)
        if 0xFFFF in (count, disk, cd_disk) or 0xFFFFFFFF in (cd_size, cd_offset):
            loc = at - _ZIP64_LOCATOR.size
            if loc < 0 or data[loc:loc + 4] != b"PK\x06\x07":
                raise Refusal("damaged: truncated zip (no zip64 directory)")
            z64 = _ZIP64_LOCATOR.unpack_from(data, loc)[2]
            if z64 + _ZIP64_EOCD.size > loc or data[z64:z64 + 4] != b"PK\x06\x06":
                raise Refusal("damaged: truncated zip (no zip64 directory)")
            _, _, _, _, disk, cd_disk, _, count, cd_size, cd_offset = _ZIP64_EOCD.unpack_from(data, z64)
            end = z64
        else:
            end = at
        if disk or cd_disk:
            raise Refusal("damaged: a split zip")
        if count > self.limits.entries:
            raise Refusal(f"too large: {count} zip entries (limit {self.limits.entries})")
        if cd_size > self.limits.central_bytes:
            limit = size(self.limits.central_bytes)
            raise Refusal(f"too large: a {size(cd_size)} zip directory (limit {limit})")
        if cd_offset + cd_size > end:
            raise Refusal("damaged: truncated zip (directory beyond the end)")
        pos, stop, n = cd_offset, cd_offset + cd_size, 0
        total, headers, folded = 0, {}, set()
        while pos < stop:
            if pos + _CENTRAL.size > stop or data[pos:pos + 4] != b"PK\x01\x02":
                raise Refusal("damaged: a broken zip directory")
            (_, _, _, flags, method, _, _, crc, csize, usize, nlen, xlen, clen, _, _, _,
             offset) = _CENTRAL.unpack_from(data, pos)
            raw = bytes(data[pos + _CENTRAL.size:pos + _CENTRAL.size + nlen])
            extra = bytes(data[pos + _CENTRAL.size + nlen:pos + _CENTRAL.size + nlen + xlen])
            pos += _CENTRAL.size + nlen + xlen + clen
            n += 1
            if n > self.limits.entries:
                raise Refusal(f"too large: over {self.limits.entries} zip entries")
            usize, csize, offset = _zip64_sizes(extra, usize, csize, offset)
            try:
                name = raw.decode("utf-8" if flags & 0x800 else "cp437")
            except UnicodeDecodeError:
                raise Refusal("damaged: an entry name that is not UTF-8") from None
            total += usize
            if total > self.limits.total_bytes:
                declared = total + sum(_zip64_rest(data, pos, stop))
                limit = size(self.limits.total_bytes)
                raise Refusal(f"too large: {size(declared)} uncompressed (limit {limit})")
            if name.casefold() in folded:
                raise Refusal(f"damaged: two zip entries named {shown(name)}")
            folded.add(name.casefold())
            self._check_entry(name, flags, method, csize, usize)
            start = self._local(data, offset, raw, csize)
            self.entries[name] = _Entry(name, method, crc, csize, usize, start)
            headers[name] = offset
        if pos != stop:
            raise Refusal("damaged: a broken zip directory")
        spans = sorted((headers[e.name], e.start + e.compressed) for e in self.entries.values())
        for (_, end_a), (start_b, _) in zip(spans, spans[1:]):
            if end_a > start_b:
                raise Refusal("damaged: overlapping zip entries")
        if spans and spans[-1][1] > cd_offset:
            raise Refusal("damaged: zip entries overlap its directory")

    def _check_entry(self, name: str, flags: int, method: int, csize: int, usize: int) -> None:
        what = shown(name)
        parts = name.split("/")
        if (not name or name.startswith("/") or "\\" in name or ".." in parts or ":" in parts[0]
                or any(not c.isprintable() for c in name)):
            raise Refusal(f"damaged: an unsafe entry name {what}")
        if flags & 0x1:
            raise Refusal("password-protected (encrypted zip entries)")
        if method not in (0, 8):
            raise Refusal(f"damaged: unsupported compression (method {method}) in {what}")
        if usize > self.limits.entry_bytes:
            raise Refusal(f"too large: {what} is {size(usize)} uncompressed "
                          f"(limit {size(self.limits.entry_bytes)})")
        if usize > self.limits.ratio_floor and usize > self.limits.ratio * csize:
            raise Refusal(f"too large: {what} inflates {usize // max(csize, 1)} times "
                          f"(limit {self.limits.ratio}; a zip bomb?)")
        if (method == 0 and csize != usize) or (method == 8 and csize > usize + usize // 1000 + 64):
            raise Refusal(f"damaged: impossible sizes declared for {what}")

    def _local(self, data: bytes, offset: int, raw: bytes, csize: int) -> int:
        """Where the entry's data starts, after checking its local header names it too."""
        if offset + _LOCAL.size > len(data) or data[offset:offset + 4] != b"PK\x03\x04":
            raise Refusal("damaged: truncated zip (an entry is missing)")
        nlen, xlen = _LOCAL.unpack_from(data, offset)[9:11]
        if bytes(data[offset + _LOCAL.size:offset + _LOCAL.size + nlen]) != raw:
            raise Refusal("damaged: a zip entry's names disagree")
        start = offset + _LOCAL.size + nlen + xlen
        if start + csize > len(data):
            raise Refusal("damaged: truncated zip")
        return start

    # -- reading entries ---------------------------------------------------------------------

    def read(self, name: str, limit: int | None = None) -> Iterator[bytes]:
        """The entry's bytes in chunks of at most limits.chunk: never more than it declares (nor
        than `limit`), checked against its CRC at the end."""
        e = self.entries[name]
        if limit is not None and e.size > limit:
            raise Refusal(f"too large: {shown(name)} is {size(e.size)} (limit {size(limit)})")
        raw = self.data[e.start:e.start + e.compressed]
        crc, produced = 0, 0
        if e.size == 0 and e.compressed == 0:
            pass
        elif e.method == 0:
            for i in range(0, len(raw), self.limits.chunk):
                block = bytes(raw[i:i + self.limits.chunk])
                crc = zlib.crc32(block, crc)
                produced += len(block)
                yield block
        else:
            d, pos = zlib.decompressobj(-15), 0
            while not d.eof:
                if d.unconsumed_tail:
                    block = d.decompress(d.unconsumed_tail, self.limits.chunk)
                elif pos < len(raw):
                    block = d.decompress(raw[pos:pos + self.limits.chunk], self.limits.chunk)
                    pos += self.limits.chunk
                else:
                    block = d.decompress(b"", self.limits.chunk)  # output zlib still holds
                    if not block:
                        break
                if block:
                    produced += len(block)
                    if produced > e.size:
                        raise Refusal(f"too large: {shown(name)} inflates beyond its declared "
                                      f"{size(e.size)} (a zip bomb?)")
                    crc = zlib.crc32(block, crc)
                    yield block
            if not d.eof:
                raise Refusal(f"damaged: {shown(name)} is cut short")
        if produced != e.size:
            raise Refusal(f"damaged: {shown(name)} is not the size it declares")
        if crc != e.crc:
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
                raise Refusal("damaged: a broken zip64 field")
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
