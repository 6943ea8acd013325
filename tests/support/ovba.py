"""Reading back what xlbuild/build/vba writes: [MS-OVBA] decompression, for the tests only (the
product only compresses). Checked against oletools' own decompress_stream in tests/test_vba.py."""
from __future__ import annotations

import struct

from xlbuild.build.vba.compression import CHUNK, copy_token_help


def decompress(container: bytes) -> bytes:
    """Decompress an [MS-OVBA] 2.4.1 CompressedContainer (2.4.1.3.1)."""
    container = bytes(container)
    if not container or container[0] != 0x01:
        raise ValueError("not a compressed container (signature byte 0x01)")
    out = bytearray()
    pos = 1
    n = len(container)
    while pos < n:
        if pos + 2 > n:
            raise ValueError("truncated chunk header")
        (header,) = struct.unpack_from("<H", container, pos)
        size = (header & 0x0FFF) + 3
        if (header >> 12) & 0x7 != 0b011:
            raise ValueError("bad chunk signature")
        chunk_end = min(pos + size, n)
        pos += 2
        if not header & 0x8000:  # raw chunk: 4096 bytes as they are
            if size != CHUNK + 2 or pos + CHUNK > n:
                raise ValueError("bad raw chunk")
            out += container[pos:pos + CHUNK]
            pos += CHUNK
            continue
        chunk_start = len(out)
        while pos < chunk_end:
            flags = container[pos]
            pos += 1
            for bit in range(8):
                if pos >= chunk_end:
                    break
                if not (flags >> bit) & 1:
                    out.append(container[pos])
                    pos += 1
                    continue
                if pos + 2 > chunk_end:
                    raise ValueError("truncated copy token")
                (token,) = struct.unpack_from("<H", container, pos)
                pos += 2
                difference = len(out) - chunk_start
                if difference < 1:
                    raise ValueError("copy token at the start of a chunk")
                bit_count, _ = copy_token_help(difference)
                length = (token & (0xFFFF >> bit_count)) + 3
                offset = (token >> (16 - bit_count)) + 1
                if offset > difference:
                    raise ValueError("copy token reaches before its chunk")
                source = len(out) - offset
                for i in range(length):  # byte by byte: copies may overlap
                    out.append(out[source + i])
        if len(out) - chunk_start > CHUNK:
            raise ValueError("chunk decompresses to more than 4096 bytes")
    return bytes(out)
