"""An OLE compound file ([MS-CFB]) handed in as a workbook: password-protected if it holds an
EncryptionInfo stream (how Excel and LibreOffice store a password-protected .xlsx), else
probably an old binary .xls. Only the names in its directory are read."""
from __future__ import annotations

import struct


def verdict(data: bytes) -> str:
    """The reason an OLE compound file is refused."""
    try:
        found = names(data)
    except (struct.error, ValueError, IndexError):
        return "damaged: an unreadable OLE compound file"
    if "EncryptionInfo" in found:
        return "password-protected"
    return "not an .xlsx (an old binary .xls?)"


def names(data: bytes) -> set[str]:
    """The names in the file's directory; every loop is bounded by the number of sectors the
    file has, and the FAT is read only where the directory's chain goes."""
    shift = struct.unpack_from("<H", data, 30)[0]
    if shift not in (9, 12):
        raise ValueError("sector size")
    size = 1 << shift
    count = max(0, (len(data) - size) // size)  # sectors in the file
    fat = _fat_sectors(data, size, count)
    per = size // 4  # FAT entries a sector holds
    found, s, seen = set(), struct.unpack_from("<I", data, 48)[0], set()
    while s < count and s not in seen:
        seen.add(s)
        for off in range((s + 1) * size, (s + 2) * size, 128):
            length, kind = struct.unpack_from("<HB", data, off + 64)
            if kind in (1, 2, 5) and 2 <= length <= 64:
                found.add(data[off:off + length - 2].decode("utf-16-le", "replace"))
        i = s // per  # the next sector of the directory's chain, from the FAT
        if i >= len(fat) or fat[i] >= count:
            break
        s = struct.unpack_from("<I", data, (fat[i] + 1) * size + s % per * 4)[0]
    return found


def _fat_sectors(data: bytes, size: int, count: int) -> list[int]:
    """Where the FAT's sectors are: the header's 109, then the DIFAT chain's."""
    per = size // 4
    num_fat = struct.unpack_from("<I", data, 44)[0]
    first_difat, num_difat = struct.unpack_from("<II", data, 68)
    wanted = min(num_fat, count)
    fat = list(struct.unpack_from("<109I", data, 76))
    s, hops = first_difat, 0
    while len(fat) < wanted and s < count and hops < min(num_difat, count):
        fat += struct.unpack_from(f"<{per - 1}I", data, (s + 1) * size)
        s = struct.unpack_from("<I", data, (s + 2) * size - 4)[0]
        hops += 1
    return fat[:wanted]
