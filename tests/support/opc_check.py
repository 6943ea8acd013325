"""Check that an .xlsx/.xlsm is a sound OPC package: parts parse, targets exist, types are set.

LibreOffice opens a package with a truncated or missing part without a word (it shows an empty
sheet), so these checks catch what opening the file would not.  ``check_package(path)`` raises
one AssertionError listing every problem found.
"""
from __future__ import annotations

import posixpath
import re
import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path
from urllib.parse import unquote

_CT = "{http://schemas.openxmlformats.org/package/2006/content-types}"
_REL = "{http://schemas.openxmlformats.org/package/2006/relationships}"
CONTENT_TYPES = "[Content_Types].xml"

# Parts parsed as XML: these extensions, and any part whose content type is XML.
XML_EXTENSIONS = (".xml", ".rels", ".vml")

_OD = "application/vnd.openxmlformats-officedocument."
_SML = _OD + "spreadsheetml."
# The content type a relationship's target must have, by the relationship type's last segment.
# Excel refuses a part whose type is wrong, and a dropped Override usually leaves the part
# typed "application/xml" by the Default for .xml: present, but wrong.
EXPECTED_TYPES = {
    "officeDocument": {_SML + "sheet.main+xml", _SML + "template.main+xml",
                       "application/vnd.ms-excel.sheet.macroEnabled.main+xml",
                       "application/vnd.ms-excel.template.macroEnabled.main+xml"},
    "worksheet": {_SML + "worksheet+xml"},
    "chartsheet": {_SML + "chartsheet+xml"},
    "styles": {_SML + "styles+xml"},
    "sharedStrings": {_SML + "sharedStrings+xml"},
    "comments": {_SML + "comments+xml"},
    "theme": {_OD + "theme+xml"},
    "drawing": {_OD + "drawing+xml"},
    "chart": {_OD + "drawingml.chart+xml"},
    "vmlDrawing": {_OD + "vmlDrawing"},
    "vbaProject": {"application/vnd.ms-office.vbaProject"},
    "ctrlProp": {"application/vnd.ms-excel.controlproperties+xml"},
    "core-properties": {"application/vnd.openxmlformats-package.core-properties+xml"},
    "extended-properties": {_OD + "extended-properties+xml"},
}


def check_package(path: Path | str) -> None:
    """Raise AssertionError naming every broken XML part, dangling relationship or missing type."""
    problems: list[str] = []
    try:
        z = zipfile.ZipFile(path)
    except zipfile.BadZipFile as exc:
        raise AssertionError(f"{path}: not a zip package ({exc})") from None
    with z:
        names = [n for n in z.namelist() if not n.endswith("/")]
        duplicates = sorted({n for n in names if names.count(n) > 1})
        if duplicates:
            problems.append(f"zip entries stored twice: {duplicates}")
        bad_crc = z.testzip()
        if bad_crc:
            problems.append(f"{bad_crc}: corrupt zip entry (CRC mismatch)")
            raise AssertionError(_report(path, problems))
        parts = {n.lower(): n for n in names}  # OPC part names compare case-insensitively
        data = {n: z.read(n) for n in names}

    defaults, overrides = _content_types(data, problems)
    for lower, name in parts.items():
        if name == CONTENT_TYPES:
            continue
        ext = _extension(name)
        if lower not in overrides and ext not in defaults:
            problems.append(f"{name}: no content type (no Override for it, "
                            f"no Default for '.{ext}')")
    for lower, (part_name, _) in overrides.items():
        if lower not in parts:
            problems.append(f"{CONTENT_TYPES}: Override for {part_name}, "
                            "which is not in the package")

    for name, raw in data.items():
        content_type = _type_of(name, defaults, overrides)
        if name.lower().endswith(XML_EXTENSIONS) or (content_type or "").endswith(("+xml", "/xml")):
            error = _parse_error(name, raw)
            if error:
                problems.append(f"{name}: not well-formed XML ({error})")
    for name, raw in data.items():
        if name.lower().endswith(".rels"):
            for kind, target in _check_relationships(name, raw, parts, problems):
                actual = _type_of(parts[target.lower()], defaults, overrides)
                if kind in EXPECTED_TYPES and actual not in EXPECTED_TYPES[kind]:
                    problems.append(f"{parts[target.lower()]}: content type {actual!r}, but as the "
                                    f"target of a {kind} relationship it needs "
                                    f"{' or '.join(sorted(EXPECTED_TYPES[kind]))}")
    if problems:
        raise AssertionError(_report(path, problems))


def _report(path, problems: list[str]) -> str:
    return f"{path}: {len(problems)} package problem(s):\n  " + "\n  ".join(problems)


def _content_types(data: dict[str, bytes], problems: list[str]):
    """(Default extension -> type, Override lower part name -> (part name, type))."""
    if CONTENT_TYPES not in data:
        problems.append(f"{CONTENT_TYPES} is missing")
        return {}, {}
    try:
        root = ET.fromstring(data[CONTENT_TYPES])
    except ET.ParseError as exc:
        problems.append(f"{CONTENT_TYPES}: not well-formed XML ({exc})")
        return {}, {}
    defaults = {d.get("Extension", "").lower(): d.get("ContentType")
                for d in root.iter(_CT + "Default")}
    overrides = {}
    for o in root.iter(_CT + "Override"):
        part_name = o.get("PartName", "")
        if not part_name.startswith("/"):
            problems.append(f"{CONTENT_TYPES}: Override PartName {part_name!r} "
                            "does not start with '/'")
        overrides[part_name.lstrip("/").lower()] = (part_name, o.get("ContentType"))
    return defaults, overrides


def _type_of(name: str, defaults, overrides) -> str | None:
    if name.lower() in overrides:
        return overrides[name.lower()][1]
    return defaults.get(_extension(name))


def _extension(name: str) -> str:
    """A part name's extension, lower case: what follows the last dot of its last segment."""
    last = name.rsplit("/", 1)[-1]
    return last.rsplit(".", 1)[1].lower() if "." in last else ""


def _parse_error(name: str, raw: bytes) -> str | None:
    """Why ``raw`` is not well-formed XML, or None.

    VML is parsed strictly first; only if that fails, a second try closes the HTML-style void
    element ``<br>`` that Excel's VML writer leaves open (legal in VML's HTML heritage, not in
    XML).  Anything else wrong with a .vml part is still an error.
    """
    try:
        ET.fromstring(raw)
        return None
    except ET.ParseError as exc:
        error = str(exc)
    if name.lower().endswith(".vml"):
        try:
            ET.fromstring(re.sub(rb"<br\s*>", b"<br/>", raw, flags=re.I))
            return None
        except ET.ParseError:
            pass
    return error


def _check_relationships(name: str, raw: bytes, parts: dict[str, str], problems: list[str]):
    """Every internal target of one .rels part must be a part of the package.

    Returns (relationship type's last segment, target part name) of the targets found.
    """
    found: list[tuple[str, str]] = []
    folder, rels_dir_file = posixpath.split(name)
    rels_folder, rels_dir = posixpath.split(folder)
    if rels_dir != "_rels" or not rels_dir_file.endswith(".rels"):
        problems.append(f"{name}: a .rels part outside a _rels folder")
        return found
    source = posixpath.join(rels_folder, rels_dir_file[:-len(".rels")])
    if source and source.lower() not in parts:
        problems.append(f"{name}: relationships of {source}, which is not in the package")
    try:
        root = ET.fromstring(raw)
    except ET.ParseError:
        return found  # reported as malformed XML
    ids = [rel.get("Id") for rel in root.iter(_REL + "Relationship")]
    repeated = sorted({i for i in ids if ids.count(i) > 1})
    if repeated:
        problems.append(f"{name}: relationship Ids used twice: {repeated}")
    for rel in root.iter(_REL + "Relationship"):
        if rel.get("TargetMode") == "External":
            continue
        kind = rel.get("Type", "").rsplit("/", 1)[-1]
        target = unquote(rel.get("Target", "").split("#", 1)[0])
        if not target:
            continue  # a same-part fragment reference
        if target.startswith("/"):
            resolved = posixpath.normpath(target).lstrip("/")
        else:
            resolved = posixpath.normpath(posixpath.join(rels_folder, target))
        if resolved.startswith("../") or resolved == "..":
            problems.append(f"{name}: {rel.get('Id')} -> {rel.get('Target')} "
                            "points outside the package")
        elif resolved.lower() not in parts:
            problems.append(f"{name}: {rel.get('Id')} ({kind}) -> {rel.get('Target')}: "
                            f"no part {resolved}")
        else:
            found.append((kind, resolved))
    return found
