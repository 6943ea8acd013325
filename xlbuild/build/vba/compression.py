"""[MS-OVBA] 2.4.1 compression: the CompressedContainer every module stream and the dir stream
are stored in, written as the spec's pseudocode describes (greedy longest match, nearest on
ties), so the same text always gives the same bytes.

Imports the standard library only.
"""

from __future__ import annotations

import struct

__all__ = ["CHUNK", "compress", "copy_token_help"]

CHUNK = 4096  # bytes of decompressed data in one chunk


def copy_token_help(difference: int) -> tuple[int, int]:
    """[MS-OVBA] 2.4.1.3.19.1 CopyToken Help, for ``difference`` =
    DecompressedCurrent - DecompressedChunkStart (>= 1).

    Returns ``(bit_count, maximum_length)``: the number of offset bits of a
    copy token at this position and the longest copy it can express,
    ``(0xFFFF >> bit_count) + 3`` (not ``0xFFFF << bit_count + 3``).
    """
    bit_count = max((difference - 1).bit_length(), 4)  # ceil(log2(difference))
    return bit_count, (0xFFFF >> bit_count) + 3


def _match_length(data: bytes, candidate: int, pos: int, limit: int) -> int:
    """Length of the common prefix of data[candidate:] and data[pos:], at
    most ``limit``.  The copy may overlap the bytes it produces (candidate +
    length > pos): comparing against the original data handles that."""
    if data[candidate:candidate + limit] == data[pos:pos + limit]:
        return limit
    lo, hi = 0, limit  # data[..lo] matches, data[..hi] does not
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if data[candidate:candidate + mid] == data[pos:pos + mid]:
            lo = mid
        else:
            hi = mid
    return lo


def _compress_chunk(data: bytes, start: int, end: int) -> bytes:
    """Token sequences ([MS-OVBA] 2.4.1.3.7-2.4.1.3.9) of the decompressed
    chunk data[start:end], without the chunk header.

    Greedy longest match within the chunk, the nearest one on ties, as the
    spec's Matching pseudocode (2.4.1.3.19.4) does.
    """
    out = bytearray()
    positions: dict[bytes, list[int]] = {}  # 3-byte prefix -> earlier positions
    pos = start

    def remember(p: int) -> None:
        if p + 3 <= end:
            positions.setdefault(data[p:p + 3], []).append(p)

    while pos < end:
        flag_at = len(out)
        out.append(0)
        flags = 0
        for bit in range(8):
            if pos >= end:
                break
            best_len = 0
            best_candidate = -1
            if pos + 3 <= end and pos > start:
                _, max_len = copy_token_help(pos - start)
                limit = min(max_len, end - pos)
                for candidate in reversed(positions.get(data[pos:pos + 3], ())):
                    length = _match_length(data, candidate, pos, limit)
                    if length > best_len:
                        best_len, best_candidate = length, candidate
                        if length == limit:
                            break
            if best_len >= 3:
                bit_count, _ = copy_token_help(pos - start)
                offset = pos - best_candidate
                token = ((offset - 1) << (16 - bit_count)) | (best_len - 3)
                out += struct.pack("<H", token)
                flags |= 1 << bit
                for p in range(pos, pos + best_len):
                    remember(p)
                pos += best_len
            else:
                out.append(data[pos])
                remember(pos)
                pos += 1
        out[flag_at] = flags
    return bytes(out)


def compress(data: bytes) -> bytes:
    """Compress ``data`` into an [MS-OVBA] 2.4.1 CompressedContainer.

    Each 4096-byte chunk is stored compressed (header flag 1) unless its
    tokens would need more than 4096 bytes; then it is stored raw (flag 0,
    4096 bytes).  As the spec prescribes (2.4.1.3.10), a raw *last* chunk
    shorter than 4096 bytes is padded with zeros, which a decompressor then
    returns; this happens only for incompressible data (ordinary source text
    always compresses).
    """
    data = bytes(data)
    out = bytearray(b"\x01")  # SignatureByte
    for start in range(0, len(data), CHUNK):
        end = min(start + CHUNK, len(data))
        body = _compress_chunk(data, start, end)
        if len(body) <= CHUNK:
            header = 0x8000 | 0x3000 | (len(body) + 2 - 3)
            out += struct.pack("<H", header) + body
        else:
            raw = data[start:end].ljust(CHUNK, b"\x00")
            out += struct.pack("<H", 0x3000 | (CHUNK + 2 - 3)) + raw
    return bytes(out)
