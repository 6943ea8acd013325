"""[MS-CFB] compound file writer (version 3, 512-byte sectors): the OLE container of
``vbaProject.bin``. Written in steps: the directory (entry ids, red-black trees, entries),
the mini stream with its mini FAT (streams under 4096 bytes), the FAT laying out every sector,
then the header; no clock and no random bytes, so the same entries give the same file.

Imports the standard library only.
"""

from __future__ import annotations

import struct
from dataclasses import dataclass, field

SECTOR = 512
MINI_SECTOR = 64
MINI_CUTOFF = 4096  # streams shorter than this live in the mini stream
FREESECT = 0xFFFFFFFF
ENDOFCHAIN = 0xFFFFFFFE
FATSECT = 0xFFFFFFFD
NOSTREAM = 0xFFFFFFFF
HEADER_DIFAT = 109  # FAT sectors the header can list: this writer has no DIFAT sectors
STORAGE, STREAM, ROOT = 1, 2, 5  # directory entry types


class Entry:
    """A directory entry: a stream with its data, or a storage with its children."""

    def __init__(self, name: str, kind: int, data: bytes = b"",
                 children: list[Entry] | None = None):
        if len(name) > 31:
            raise ValueError(f"compound file name too long: {name!r}")
        self.name = name
        self.kind = kind  # STORAGE, STREAM or ROOT
        self.data = data
        self.children = children or []
        self.left = self.right = self.child = NOSTREAM
        self.black = True
        self.start = 0
        self.sid = 0


def build(root_children: list[Entry]) -> bytes:
    """The compound file holding ``root_children`` under its root storage."""
    root = Entry("Root Entry", ROOT, children=root_children)
    entries = _numbered(root)
    streams = [e for e in entries if e.kind == STREAM]
    large = [e for e in streams if len(e.data) >= MINI_CUTOFF]
    mini, minifat = _mini_stream(streams)
    root.data = mini  # the root's size is the mini stream's size
    fat = _Fat.laid_out(_sectors(len(entries) * 128), _sectors(len(minifat) * 4),
                        _sectors(len(mini)), [_sectors(len(e.data)) for e in large])
    root.start = fat.mini_start
    for e, start in zip(large, fat.large_starts):
        e.start = start
    body = [_header(fat), fat.sectors(), _directory(entries), _minifat_sectors(minifat, fat),
            _padded(mini, fat.n_mini), *(_padded(e.data, n) for e, n in zip(large, fat.n_large))]
    out = b"".join(body)
    assert len(out) == SECTOR * (1 + fat.total)
    return out


def _sectors(n_bytes: int) -> int:
    return -(-n_bytes // SECTOR)


def _padded(data: bytes, n_sectors: int) -> bytes:
    return data.ljust(n_sectors * SECTOR, b"\x00")


# -- the directory ------------------------------------------------------------------------------

def _numbered(root: Entry) -> list[Entry]:
    """Every entry, numbered breadth first (the root is 0), each storage's children linked
    into its tree."""
    entries: list[Entry] = []
    queue = [root]
    while queue:
        entry = queue.pop(0)
        entry.sid = len(entries)
        entries.append(entry)
        queue.extend(entry.children)
    for entry in entries:
        if entry.kind in (STORAGE, ROOT):
            entry.child = _tree(entry.children)
    return entries


def cfb_key(name: str) -> tuple[int, str]:
    """[MS-CFB] 2.6.4: shorter names first, then code unit by code unit in upper case."""
    return (len(name.encode("utf-16-le")), name.upper())


def _tree(entries: list[Entry]) -> int:
    """Link ``entries`` (the children of one storage) into a balanced binary search tree by
    [MS-CFB] name order and return the root's id.

    The tree is built by halving the sorted list, so every level but the last is full; the
    nodes of the last level are red when it is not full, all others black: a valid red-black
    tree."""
    items = sorted(entries, key=lambda e: cfb_key(e.name))
    keys = [cfb_key(e.name) for e in items]
    if len(set(keys)) != len(keys):
        raise ValueError("two entries of one storage have the same name")
    depth_of: dict[int, int] = {}

    def link(lo: int, hi: int, depth: int) -> int:
        if lo >= hi:
            return NOSTREAM
        mid = (lo + hi) // 2
        node = items[mid]
        depth_of[id(node)] = depth
        node.left = link(lo, mid, depth + 1)
        node.right = link(mid + 1, hi, depth + 1)
        return node.sid

    root = link(0, len(items), 0)
    if items:
        max_depth = max(depth_of.values())
        full = len(items) == 2 ** (max_depth + 1) - 1
        for node in items:
            node.black = full or depth_of[id(node)] < max_depth
    return root


def _directory(entries: list[Entry]) -> bytes:
    """The directory sectors: one 128-byte entry each, then free entries to a sector's end."""
    out = bytearray()
    for e in entries:
        name = e.name.encode("utf-16-le") + b"\x00\x00"
        has_data = e.kind in (STREAM, ROOT)
        out += name.ljust(64, b"\x00")
        out += struct.pack("<HBB", len(name), e.kind, 1 if e.black else 0)
        out += struct.pack("<III", e.left, e.right, e.child)
        out += bytes(16)                            # CLSID
        out += struct.pack("<I", 0)                 # state bits
        out += bytes(16)                            # times: zero
        out += struct.pack("<IQ", e.start if has_data else 0, len(e.data) if has_data else 0)
    free = (bytes(64) + struct.pack("<HBB", 0, 0, 0)
            + struct.pack("<III", NOSTREAM, NOSTREAM, NOSTREAM) + bytes(36)
            + struct.pack("<IQ", 0, 0))
    while len(out) % SECTOR:
        out += free
    return bytes(out)


# -- the mini stream ----------------------------------------------------------------------------

def _mini_stream(streams: list[Entry]) -> tuple[bytes, list[int]]:
    """The mini stream and its mini FAT: each stream under the cutoff in 64-byte mini sectors
    (its ``start`` set there); an empty stream starts at ENDOFCHAIN."""
    mini = bytearray()
    minifat: list[int] = []
    for e in streams:
        if not e.data:
            e.start = ENDOFCHAIN
        elif len(e.data) < MINI_CUTOFF:
            count = -(-len(e.data) // MINI_SECTOR)
            e.start = len(minifat)
            minifat.extend([0] * count)
            _chain(minifat, e.start, count)
            mini += e.data.ljust(count * MINI_SECTOR, b"\x00")
    return bytes(mini), minifat


def _minifat_sectors(minifat: list[int], fat: _Fat) -> bytes:
    out = struct.pack(f"<{len(minifat)}I", *minifat)
    return out + struct.pack("<I", FREESECT) * ((fat.n_minifat * SECTOR - len(out)) // 4)


def _chain(table: list[int], first: int, count: int) -> None:
    """Chain ``count`` sectors from ``first`` in a FAT or mini FAT."""
    for i in range(first, first + count - 1):
        table[i] = i + 1
    table[first + count - 1] = ENDOFCHAIN


# -- the FAT and the header ---------------------------------------------------------------------

@dataclass
class _Fat:
    """The sector layout: FAT sectors first, then the directory, the mini FAT, the mini stream
    and each large stream, each a chain in ``table``; ``total`` sectors after the header."""

    n_fat: int
    n_minifat: int
    n_mini: int
    n_large: list[int]
    total: int
    table: list[int] = field(default_factory=list)
    next_sector: int = 0
    dir_start: int = ENDOFCHAIN
    minifat_start: int = ENDOFCHAIN
    mini_start: int = ENDOFCHAIN
    large_starts: list[int] = field(default_factory=list)

    @classmethod
    def laid_out(cls, n_dir: int, n_minifat: int, n_mini: int, n_large: list[int]) -> _Fat:
        """The layout of these many sectors, with as many FAT sectors as they need."""
        n_data = n_dir + n_minifat + n_mini + sum(n_large)
        n_fat = 1
        while n_fat * (SECTOR // 4) < n_fat + n_data:
            n_fat += 1
        if n_fat > HEADER_DIFAT:
            raise ValueError("VBA project too large for this writer (no DIFAT)")
        fat = cls(n_fat, n_minifat, n_mini, n_large, n_fat + n_data)
        fat.table = [FATSECT] * n_fat + [FREESECT] * (n_fat * (SECTOR // 4) - n_fat)
        fat.next_sector = n_fat
        fat.dir_start = fat._allocate(n_dir)
        fat.minifat_start = fat._allocate(n_minifat)
        fat.mini_start = fat._allocate(n_mini)
        fat.large_starts = [fat._allocate(n) for n in n_large]
        assert fat.next_sector == fat.total
        return fat

    def _allocate(self, count: int) -> int:
        """Chain the next ``count`` sectors; their first (ENDOFCHAIN if none)."""
        if not count:
            return ENDOFCHAIN
        start = self.next_sector
        _chain(self.table, start, count)
        self.next_sector += count
        return start

    def sectors(self) -> bytes:
        return struct.pack(f"<{len(self.table)}I", *self.table)


def _header(fat: _Fat) -> bytes:
    """The 512-byte header: signature, version 3, the FAT's sectors (all in the header's
    DIFAT), where the directory and the mini FAT start."""
    out = bytearray(bytes.fromhex("D0CF11E0A1B11AE1"))
    out += bytes(16)                                   # CLSID
    out += struct.pack("<HHHHH", 0x003E, 0x0003, 0xFFFE, 9, 6)
    out += bytes(6)                                    # Reserved
    out += struct.pack("<IIIIIIIII",
                       0,                # directory sectors (0 in v3)
                       fat.n_fat,
                       fat.dir_start,
                       0,                # transaction signature
                       MINI_CUTOFF,
                       fat.minifat_start,
                       fat.n_minifat,
                       ENDOFCHAIN,       # first DIFAT sector: none
                       0)                # DIFAT sectors
    difat = list(range(fat.n_fat)) + [FREESECT] * (HEADER_DIFAT - fat.n_fat)
    out += struct.pack(f"<{HEADER_DIFAT}I", *difat)
    assert len(out) == SECTOR
    return bytes(out)
