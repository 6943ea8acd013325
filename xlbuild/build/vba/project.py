"""The VBA project's streams, as [MS-OVBA] specifies them: the module text (attribute block,
then the source), the ``dir`` records (2.3.4.2), ``PROJECT`` (2.3.1) with its obfuscated
CMG/DPB/GC lines (2.4.3), ``PROJECTwm`` (2.3.3) and ``_VBA_PROJECT`` (2.3.4.1).

Imports the standard library only.
"""

from __future__ import annotations

import re
import struct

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

def mbcs(text: str) -> bytes:
    return text.encode(_ENCODING)


def _utf16(text: str) -> bytes:
    return text.encode("utf-16-le")


def _rec(record_id: int, payload: bytes) -> bytes:
    """A record with a 4-byte size: Id (2), Size (4), payload."""
    return struct.pack("<HI", record_id, len(payload)) + payload


def _rec_pair(record_id: int, text: str, reserved: int) -> bytes:
    """A record holding a text twice: MBCS, then (after Reserved) UTF-16."""
    return _rec(record_id, mbcs(text)) + _rec(reserved, _utf16(text))


def dir_stream(project_name: str, modules: list[tuple[str, bool]]) -> bytes:
    """Decompressed dir stream.  ``modules``: (name, is_document)."""
    out = bytearray()
    # PROJECTINFORMATION (2.3.4.2.1)
    out += _rec(0x0001, struct.pack("<I", 1))            # SYSKIND: 32-bit Windows
    out += _rec(0x0002, struct.pack("<I", LCID))         # LCID
    out += _rec(0x0014, struct.pack("<I", LCID))         # LCIDINVOKE
    out += _rec(0x0003, struct.pack("<H", CODEPAGE))     # CODEPAGE
    out += _rec(0x0004, mbcs(project_name))             # NAME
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
    libid = mbcs(STDOLE_LIBID)
    out += _rec(0x000D, struct.pack("<I", len(libid)) + libid
                + struct.pack("<IH", 0, 0))
    # PROJECTMODULES (2.3.4.2.3)
    out += struct.pack("<HIH", 0x000F, 2, len(modules))  # Count
    out += struct.pack("<HIH", 0x0013, 2, 0xFFFF)        # PROJECTCOOKIE
    for name, is_document in modules:
        out += _rec(0x0019, mbcs(name))                 # MODULENAME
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


def project_stream(project_name: str, documents: list[str],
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
    return mbcs("\r\n".join(lines) + "\r\n")


def projectwm_stream(names: list[str]) -> bytes:
    out = bytearray()
    for name in names:
        out += mbcs(name) + b"\x00" + _utf16(name) + b"\x00\x00"
    return bytes(out + b"\x00\x00")
