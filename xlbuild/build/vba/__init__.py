"""Build an Office VBA project (``vbaProject.bin``) from VBA source text.

Everything here is written from the public specifications, in pure Python:

* [MS-OVBA] Office VBA File Format Structure: the ``PROJECT`` and
  ``PROJECTwm`` streams, the ``VBA/dir`` records, ``VBA/_VBA_PROJECT``, the
  module streams, the compression (2.4.1) and the "data encryption" that
  obfuscates the CMG/DPB/GC lines (2.4.3);
* [MS-CFB] Compound File Binary File Format: the OLE container around them.

No template and no byte captured from a file saved by Office is used.

The project carries source code only.  ``_VBA_PROJECT`` declares version
0xFFFF and has no performance cache, and every module's source starts at
offset 0 of its stream (no p-code), so the host (Excel) compiles the project
from the source when it opens the workbook ([MS-OVBA] 1.6, 2.3.4.1).

The output is deterministic: the same input gives the same bytes (no clock,
no random numbers).

Public API: :func:`build_vba_project`.  :func:`compress` and
:func:`decompress` ([MS-OVBA] 2.4.1) are public too, for the tests.
"""

from __future__ import annotations

import re
import struct

__all__ = ["build_vba_project", "compress", "module_source"]

# ---------------------------------------------------------------------------
# Constants
# ---------------------------------------------------------------------------

CODEPAGE = 1252
_ENCODING = "cp1252"
LCID = 0x0409  # [MS-OVBA] 2.3.4.2.1.3: MUST be 0x409

#: ProjectId ([MS-OVBA] 2.3.1.2).  A fixed id keeps the output deterministic;
#: the all-zero GUID is the value the spec itself prescribes for projects with
#: a password hash, so it is a value Office reads.
PROJECT_ID = "{00000000-0000-0000-0000-000000000000}"

#: VB_Base of the document modules: the Excel type library's classes
#: Workbook (00020819) and Worksheet (00020820).
DOCUMENT_BASES = {
    "workbook": "0{00020819-0000-0000-C000-000000000046}",
    "worksheet": "0{00020820-0000-0000-C000-000000000046}",
}

#: The one reference the project carries: OLE Automation (stdole), as Office
#: writes it.  VBA and the host's own library (Excel) are implicit.  The path
#: is only a hint: VBA looks the library up by its GUID and version.
STDOLE_LIBID = (
    "*\\G{00020430-0000-0000-C000-000000000046}#2.0#0#"
    "C:\\Windows\\System32\\stdole2.tlb#OLE Automation"
)

#: [MS-OVBA] 2.3.4.1: Reserved1 0x61CC, Version 0xFFFF ("MUST be 0xFFFF on
#: write", so the host ignores any cache and compiles the source),
#: Reserved2 0x00, Reserved3 (undefined, "MUST be ignored": 0x0001 as in the
#: spec's own example, 3.1.1), and no PerformanceCache.
VBA_PROJECT_STREAM = struct.pack("<HHBH", 0x61CC, 0xFFFF, 0x00, 0x0001)

#: PROJECTVERSION record values (any value is allowed).
_PROJECT_VERSION_MAJOR = 1
_PROJECT_VERSION_MINOR = 0

#: Fixed seeds of the data encryption of CMG, DPB and GC ([MS-OVBA] 2.4.3.2:
#: the seed is "any value"; fixed here for determinism).
_SEED_CMG = 0x31
_SEED_DPB = 0x55
_SEED_GC = 0x7B

_IDENTIFIER = re.compile(r"[A-Za-z][A-Za-z0-9_]{0,30}\Z")
_RESERVED_STREAM_NAMES = {"DIR", "_VBA_PROJECT", "PROJECT", "PROJECTWM"}


# ---------------------------------------------------------------------------
# [MS-OVBA] 2.4.1 Compression
# ---------------------------------------------------------------------------

_CHUNK = 4096


def _copy_token_help(difference: int) -> tuple[int, int]:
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
                _, max_len = _copy_token_help(pos - start)
                limit = min(max_len, end - pos)
                for candidate in reversed(positions.get(data[pos:pos + 3], ())):
                    length = _match_length(data, candidate, pos, limit)
                    if length > best_len:
                        best_len, best_candidate = length, candidate
                        if length == limit:
                            break
            if best_len >= 3:
                bit_count, _ = _copy_token_help(pos - start)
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
    for start in range(0, len(data), _CHUNK):
        end = min(start + _CHUNK, len(data))
        body = _compress_chunk(data, start, end)
        if len(body) <= _CHUNK:
            header = 0x8000 | 0x3000 | (len(body) + 2 - 3)
            out += struct.pack("<H", header) + body
        else:
            raw = data[start:end].ljust(_CHUNK, b"\x00")
            out += struct.pack("<H", 0x3000 | (_CHUNK + 2 - 3)) + raw
    return bytes(out)


# ---------------------------------------------------------------------------
# [MS-OVBA] 2.4.3 Data encryption (obfuscation of CMG, DPB, GC)
# ---------------------------------------------------------------------------

def _encrypt(data: bytes, seed: int, project_id: str = PROJECT_ID) -> str:
    """[MS-OVBA] 2.4.3.2: obfuscate ``data``; returns the hex text.

    The IgnoredEnc bytes are "any value": the seed byte is used (which is
    what VBA itself is reported to write).
    """
    version = 2
    proj_key = sum(project_id.encode("ascii")) & 0xFF  # braces included
    version_enc = seed ^ version
    proj_key_enc = seed ^ proj_key
    out = bytearray([seed, version_enc, proj_key_enc])
    unencrypted1, encrypted1, encrypted2 = proj_key, proj_key_enc, version_enc
    ignored = bytes([seed]) * ((seed & 6) // 2)
    for byte in ignored + struct.pack("<I", len(data)) + bytes(data):
        byte_enc = byte ^ ((encrypted2 + unencrypted1) & 0xFF)
        out.append(byte_enc)
        encrypted2, encrypted1, unencrypted1 = encrypted1, byte_enc, byte
    return out.hex().upper()


# ---------------------------------------------------------------------------
# Module text
# ---------------------------------------------------------------------------

def _normalize(source: str) -> str:
    """Source text as a module stream holds it: CRLF line ends, ending with a
    line end (unless empty), encodable in cp1252."""
    text = source.lstrip("\ufeff")
    text = text.replace("\r\n", "\n").replace("\r", "\n")
    if text and not text.endswith("\n"):
        text += "\n"
    text = text.replace("\n", "\r\n")
    try:
        text.encode(_ENCODING)
    except UnicodeEncodeError as exc:
        raise ValueError(f"VBA source is not encodable in cp1252: {exc}") from None
    if re.search(r"(?im)^[ \t]*Attribute[ \t]+VB_Name\b", text):
        raise ValueError("the source must not contain its Attribute VB_Name line")
    return text


def module_source(name: str, source: str = "", kind: str = "module") -> str:
    """The full text stored in a module stream: the attribute block, then the
    normalized source.  ``kind``: "module" (a standard module), "workbook" or
    "worksheet" (a document module).  This is exactly what oletools'
    ``extract_all_macros()`` returns for the module."""
    body = _normalize(source)
    if kind == "module":
        return f'Attribute VB_Name = "{name}"\r\n' + body
    try:
        base = DOCUMENT_BASES[kind]
    except KeyError:
        raise ValueError(f"unknown module kind {kind!r}") from None
    return (
        f'Attribute VB_Name = "{name}"\r\n'
        f'Attribute VB_Base = "{base}"\r\n'
        "Attribute VB_GlobalNameSpace = False\r\n"
        "Attribute VB_Creatable = False\r\n"
        "Attribute VB_PredeclaredId = True\r\n"
        "Attribute VB_Exposed = True\r\n"
        "Attribute VB_TemplateDerived = False\r\n"
        "Attribute VB_Customizable = True\r\n"
    ) + body


# ---------------------------------------------------------------------------
# The dir stream ([MS-OVBA] 2.3.4.2), PROJECT (2.3.1), PROJECTwm (2.3.3)
# ---------------------------------------------------------------------------

def _mbcs(text: str) -> bytes:
    return text.encode(_ENCODING)


def _utf16(text: str) -> bytes:
    return text.encode("utf-16-le")


def _rec(record_id: int, payload: bytes) -> bytes:
    """A record with a 4-byte size: Id (2), Size (4), payload."""
    return struct.pack("<HI", record_id, len(payload)) + payload


def _rec_pair(record_id: int, text: str, reserved: int) -> bytes:
    """A record holding a text twice: MBCS, then (after Reserved) UTF-16."""
    return _rec(record_id, _mbcs(text)) + _rec(reserved, _utf16(text))


def _dir_stream(project_name: str, modules: list[tuple[str, bool]]) -> bytes:
    """Decompressed dir stream.  ``modules``: (name, is_document)."""
    out = bytearray()
    # PROJECTINFORMATION (2.3.4.2.1)
    out += _rec(0x0001, struct.pack("<I", 1))            # SYSKIND: 32-bit Windows
    out += _rec(0x0002, struct.pack("<I", LCID))         # LCID
    out += _rec(0x0014, struct.pack("<I", LCID))         # LCIDINVOKE
    out += _rec(0x0003, struct.pack("<H", CODEPAGE))     # CODEPAGE
    out += _rec(0x0004, _mbcs(project_name))             # NAME
    out += _rec_pair(0x0005, "", 0x0040)                 # DOCSTRING
    # HELPFILEPATH: HelpFile1, Reserved 0x003D, HelpFile2 (both MBCS, equal)
    out += _rec(0x0006, b"") + _rec(0x003D, b"")
    out += _rec(0x0007, struct.pack("<I", 0))            # HELPCONTEXT
    out += _rec(0x0008, struct.pack("<I", 0))            # LIBFLAGS
    # PROJECTVERSION: Id, Reserved (MUST be 4), Major (4 bytes), Minor (2)
    out += struct.pack("<HIIH", 0x0009, 4, _PROJECT_VERSION_MAJOR,
                       _PROJECT_VERSION_MINOR)
    out += _rec_pair(0x000C, "", 0x003C)                 # CONSTANTS
    # PROJECTREFERENCES (2.3.4.2.2): REFERENCENAME + REFERENCEREGISTERED
    out += _rec_pair(0x0016, "stdole", 0x003E)
    libid = _mbcs(STDOLE_LIBID)
    out += _rec(0x000D, struct.pack("<I", len(libid)) + libid
                + struct.pack("<IH", 0, 0))
    # PROJECTMODULES (2.3.4.2.3)
    out += struct.pack("<HIH", 0x000F, 2, len(modules))  # Count
    out += struct.pack("<HIH", 0x0013, 2, 0xFFFF)        # PROJECTCOOKIE
    for name, is_document in modules:
        out += _rec(0x0019, _mbcs(name))                 # MODULENAME
        out += _rec(0x0047, _utf16(name))                # MODULENAMEUNICODE
        out += _rec_pair(0x001A, name, 0x0032)           # MODULESTREAMNAME
        out += _rec_pair(0x001C, "", 0x0048)             # MODULEDOCSTRING
        out += _rec(0x0031, struct.pack("<I", 0))        # MODULEOFFSET: no p-code
        out += _rec(0x001E, struct.pack("<I", 0))        # MODULEHELPCONTEXT
        out += struct.pack("<HIH", 0x002C, 2, 0xFFFF)    # MODULECOOKIE
        # MODULETYPE: 0x0021 procedural, 0x0022 document/class; Reserved 0
        out += struct.pack("<HI", 0x0022 if is_document else 0x0021, 0)
        out += struct.pack("<HI", 0x002B, 0)             # module Terminator
    out += struct.pack("<HI", 0x0010, 0)                 # dir Terminator
    return bytes(out)


def _project_stream(project_name: str, documents: list[str],
                    standard: list[str]) -> bytes:
    # Not protected (0x00000000), no password (0x00), visible (0xFF).
    cmg = _encrypt(struct.pack("<I", 0), _SEED_CMG)
    dpb = _encrypt(bytes([0x00]), _SEED_DPB)
    gc = _encrypt(bytes([0xFF]), _SEED_GC)
    lines = [f'ID="{PROJECT_ID}"']
    lines += [f"Document={name}/&H00000000" for name in documents]
    lines += [f"Module={name}" for name in standard]
    lines += [
        f'Name="{project_name}"',
        'HelpContextID="0"',
        'VersionCompatible32="393222000"',
        f'CMG="{cmg}"',
        f'DPB="{dpb}"',
        f'GC="{gc}"',
        "",
        "[Host Extender Info]",
        "&H00000001={3832D640-CF90-11CF-8E43-00A0C911005A};VBE;&H00000000",
        "",
        "[Workspace]",
    ]
    lines += [f"{name}=0, 0, 0, 0, C" for name in documents + standard]
    return _mbcs("\r\n".join(lines) + "\r\n")


def _projectwm_stream(names: list[str]) -> bytes:
    out = bytearray()
    for name in names:
        out += _mbcs(name) + b"\x00" + _utf16(name) + b"\x00\x00"
    return bytes(out + b"\x00\x00")


# ---------------------------------------------------------------------------
# [MS-CFB] compound file writer (version 3, 512-byte sectors)
# ---------------------------------------------------------------------------

_SECTOR = 512
_MINI_SECTOR = 64
_MINI_CUTOFF = 4096
_FREESECT = 0xFFFFFFFF
_ENDOFCHAIN = 0xFFFFFFFE
_FATSECT = 0xFFFFFFFD
_NOSTREAM = 0xFFFFFFFF


class _Entry:
    def __init__(self, name: str, kind: int, data: bytes = b"",
                 children: list[_Entry] | None = None):
        if len(name) > 31:
            raise ValueError(f"compound file name too long: {name!r}")
        self.name = name
        self.kind = kind  # 1 storage, 2 stream, 5 root storage
        self.data = data
        self.children = children or []
        self.left = self.right = self.child = _NOSTREAM
        self.black = True
        self.start = 0
        self.sid = 0


def _cfb_key(name: str) -> tuple[int, str]:
    """[MS-CFB] 2.6.4: shorter names first, then code unit by code unit in
    upper case."""
    return (len(name.encode("utf-16-le")), name.upper())


def _tree(entries: list[_Entry]) -> int:
    """Link ``entries`` (the children of one storage) into a balanced binary
    search tree by [MS-CFB] name order and return the root's id.

    The tree is built by halving the sorted list, so every level but the
    last is full; the nodes of the last level are red when it is not full,
    all others black: a valid red-black tree."""
    items = sorted(entries, key=lambda e: _cfb_key(e.name))
    keys = [_cfb_key(e.name) for e in items]
    if len(set(keys)) != len(keys):
        raise ValueError("two entries of one storage have the same name")
    depth_of: dict[int, int] = {}

    def build(lo: int, hi: int, depth: int) -> int:
        if lo >= hi:
            return _NOSTREAM
        mid = (lo + hi) // 2
        node = items[mid]
        depth_of[id(node)] = depth
        node.left = build(lo, mid, depth + 1)
        node.right = build(mid + 1, hi, depth + 1)
        return node.sid

    root = build(0, len(items), 0)
    if items:
        max_depth = max(depth_of.values())
        full = len(items) == 2 ** (max_depth + 1) - 1
        for node in items:
            node.black = full or depth_of[id(node)] < max_depth
    return root


def _chain(fat: list[int], first: int, count: int) -> None:
    for i in range(first, first + count - 1):
        fat[i] = i + 1
    fat[first + count - 1] = _ENDOFCHAIN


def _build_cfb(root_children: list[_Entry]) -> bytes:
    root = _Entry("Root Entry", 5, children=root_children)
    # Directory ids: breadth first.
    entries: list[_Entry] = []
    queue = [root]
    while queue:
        entry = queue.pop(0)
        entry.sid = len(entries)
        entries.append(entry)
        queue.extend(entry.children)
    for entry in entries:
        if entry.kind in (1, 5):
            entry.child = _tree(entry.children)

    streams = [e for e in entries if e.kind == 2]
    small = [e for e in streams if 0 < len(e.data) < _MINI_CUTOFF]
    large = [e for e in streams if len(e.data) >= _MINI_CUTOFF]

    # Mini stream and mini FAT.
    mini = bytearray()
    minifat: list[int] = []
    for e in small:
        count = -(-len(e.data) // _MINI_SECTOR)
        e.start = len(minifat)
        minifat.extend([0] * count)
        _chain(minifat, e.start, count)
        mini += e.data.ljust(count * _MINI_SECTOR, b"\x00")
    for e in streams:
        if not e.data:
            e.start = _ENDOFCHAIN

    def sectors(n_bytes: int) -> int:
        return -(-n_bytes // _SECTOR)

    n_dir = sectors(len(entries) * 128)
    n_minifat = sectors(len(minifat) * 4)
    n_mini = sectors(len(mini))
    n_large = [sectors(len(e.data)) for e in large]
    n_data = n_dir + n_minifat + n_mini + sum(n_large)
    n_fat = 1
    while n_fat * (_SECTOR // 4) < n_fat + n_data:
        n_fat += 1
    if n_fat > 109:
        raise ValueError("VBA project too large for this writer (no DIFAT)")

    # Layout: FAT, directory, mini FAT, mini stream, large streams.
    total = n_fat + n_data
    fat = [_FREESECT] * (n_fat * (_SECTOR // 4))
    for i in range(n_fat):
        fat[i] = _FATSECT
    next_sector = n_fat
    dir_start = next_sector
    _chain(fat, dir_start, n_dir)
    next_sector += n_dir
    minifat_start = _ENDOFCHAIN
    if n_minifat:
        minifat_start = next_sector
        _chain(fat, minifat_start, n_minifat)
        next_sector += n_minifat
    root.start = _ENDOFCHAIN
    if n_mini:
        root.start = next_sector
        _chain(fat, root.start, n_mini)
        next_sector += n_mini
    root.data = bytes(mini)  # the root's size is the mini stream's size
    for e, count in zip(large, n_large):
        e.start = next_sector
        _chain(fat, e.start, count)
        next_sector += count
    assert next_sector == total

    header = bytearray()
    header += bytes.fromhex("D0CF11E0A1B11AE1")
    header += bytes(16)                                   # CLSID
    header += struct.pack("<HHHHH", 0x003E, 0x0003, 0xFFFE, 9, 6)
    header += bytes(6)                                    # Reserved
    header += struct.pack("<IIIIIIIII",
                          0,                # directory sectors (0 in v3)
                          n_fat,
                          dir_start,
                          0,                # transaction signature
                          _MINI_CUTOFF,
                          minifat_start,
                          n_minifat,
                          _ENDOFCHAIN,      # first DIFAT sector: none
                          0)                # DIFAT sectors
    difat = list(range(n_fat)) + [_FREESECT] * (109 - n_fat)
    header += struct.pack("<109I", *difat)
    assert len(header) == _SECTOR

    directory = bytearray()
    for e in entries:
        name = _utf16(e.name) + b"\x00\x00"
        size = len(e.data) if e.kind in (2, 5) else 0
        start = e.start if e.kind in (2, 5) else 0
        directory += name.ljust(64, b"\x00")
        directory += struct.pack("<HBB", len(name), e.kind, 1 if e.black else 0)
        directory += struct.pack("<III", e.left, e.right, e.child)
        directory += bytes(16)                            # CLSID
        directory += struct.pack("<I", 0)                 # state bits
        directory += bytes(16)                            # times: zero
        directory += struct.pack("<IQ", start, size)
    free_entry = bytes(64) + struct.pack("<HBB", 0, 0, 0) \
        + struct.pack("<III", _NOSTREAM, _NOSTREAM, _NOSTREAM) + bytes(36) \
        + struct.pack("<IQ", 0, 0)
    while len(directory) % _SECTOR:
        directory += free_entry

    minifat_bytes = struct.pack(f"<{len(minifat)}I", *minifat)
    minifat_bytes += struct.pack("<I", _FREESECT) * (
        (n_minifat * _SECTOR - len(minifat_bytes)) // 4)

    body = bytearray(header)
    body += struct.pack(f"<{len(fat)}I", *fat)
    body += directory
    body += minifat_bytes
    body += bytes(mini).ljust(n_mini * _SECTOR, b"\x00")
    for e, count in zip(large, n_large):
        body += e.data.ljust(count * _SECTOR, b"\x00")
    assert len(body) == _SECTOR * (1 + total)
    return bytes(body)


# ---------------------------------------------------------------------------
# Public entry point
# ---------------------------------------------------------------------------

def _check_name(name: str, what: str) -> None:
    if not isinstance(name, str) or not _IDENTIFIER.match(name):
        raise ValueError(
            f"{what} {name!r} is not a VBA identifier (ASCII letter, then "
            "letters, digits or _; at most 31 characters)")


def build_vba_project(modules: dict[str, str], *,
                      document_modules: dict[str, str | tuple[str, str]] | None = None,
                      project_name: str = "VBAProject") -> bytes:
    """Build ``vbaProject.bin`` from VBA source.

    ``modules``: standard module name -> source, without the
    ``Attribute VB_Name`` line (added here).  Line ends may be LF, CRLF or
    CR; they are stored as CRLF, and the text as cp1252.

    ``document_modules``: code name -> kind, "workbook" or "worksheet",
    e.g. ``{"ThisWorkbook": "workbook", "Sheet1": "worksheet"}``; each
    becomes a document module with its attribute block and no code.  A
    value may also be a tuple ``(kind, source)`` to give the module code
    (e.g. event handlers).  Every code name the workbook's XML uses needs a
    document module of that name.

    Modules are written in order: document modules, then standard modules,
    each in the order given.  The result is deterministic.
    """
    _check_name(project_name, "project name")
    documents: list[tuple[str, str, str]] = []
    for name, spec in (document_modules or {}).items():
        kind, source = (spec, "") if isinstance(spec, str) else spec
        if kind not in DOCUMENT_BASES:
            raise ValueError(f"document module {name!r}: unknown kind {kind!r}")
        documents.append((name, kind, source))
    standard = list(modules.items())

    all_names = [n for n, _, _ in documents] + [n for n, _ in standard]
    seen: set[str] = set()
    for name in all_names:
        _check_name(name, "module name")
        if name.upper() in seen:
            raise ValueError(f"module name {name!r} is used twice")
        if name.upper() in _RESERVED_STREAM_NAMES or name.upper().startswith("__SRP_"):
            raise ValueError(f"module name {name!r} is reserved")
        seen.add(name.upper())
    if project_name.upper() in seen:
        raise ValueError("the project name must differ from the module names")

    texts = [module_source(n, s, k) for n, k, s in documents]
    texts += [module_source(n, s) for n, s in standard]
    module_streams = [
        _Entry(name, 2, compress(_mbcs(text)))
        for name, text in zip(all_names, texts)
    ]
    module_list = [(n, True) for n, _, _ in documents] + [(n, False) for n, _ in standard]
    dir_data = compress(_dir_stream(project_name, module_list))

    vba = _Entry("VBA", 1, children=[
        _Entry("dir", 2, dir_data),
        _Entry("_VBA_PROJECT", 2, VBA_PROJECT_STREAM),
        *module_streams,
    ])
    project = _Entry("PROJECT", 2, _project_stream(
        project_name, [n for n, _, _ in documents], [n for n, _ in standard]))
    projectwm = _Entry("PROJECTwm", 2, _projectwm_stream(all_names))
    return _build_cfb([project, projectwm, vba])
