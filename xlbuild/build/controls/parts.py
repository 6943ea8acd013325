"""Package parts (Open Packaging Conventions): part names, the relationships part of a part,
relationship targets as part names and back, relationship and content types, the workbook's
sheets, and the zip the parts are read from and written to.

Imports the standard library only.
"""

from __future__ import annotations

import io
import posixpath
import re
import zipfile
from xml.etree import ElementTree as ET

NS_MAIN = "http://schemas.openxmlformats.org/spreadsheetml/2006/main"
NS_R = "http://schemas.openxmlformats.org/officeDocument/2006/relationships"
NS_PKG_RELS = "http://schemas.openxmlformats.org/package/2006/relationships"

REL_OFFICE_DOC = NS_R + "/officeDocument"
REL_VML = NS_R + "/vmlDrawing"
REL_CTRL_PROP = NS_R + "/ctrlProp"
CT_VML = "application/vnd.openxmlformats-officedocument.vmlDrawing"
CT_CTRL_PROP = "application/vnd.ms-excel.controlproperties+xml"
CONTENT_TYPES = "[Content_Types].xml"

ZIP_DATE = (1980, 1, 1, 0, 0, 0)  # as XlsxWriter's in-memory mode


def rels_name(part: str) -> str:
    """The relationships part of ``part`` ("" for the package's own: ``_rels/.rels``)."""
    folder, base = posixpath.split(part)
    return posixpath.join(folder, "_rels", base + ".rels")


def target_part(source: str, target: str) -> str:
    """A relationship target of ``source`` as a part name (zip entry name)."""
    if target.startswith("/"):
        return target[1:]
    return posixpath.normpath(posixpath.join(posixpath.dirname(source), target))


def relative_target(source: str, part: str) -> str:
    """The relative target by which ``source`` names ``part``."""
    return posixpath.relpath(part, posixpath.dirname(source) or ".")


def relationships(parts: dict[str, bytes], part: str) -> dict[str, tuple[str, str]]:
    """The relationships of ``part`` ("" for the package): Id -> (Type, Target)."""
    data = parts.get(rels_name(part))
    if data is None:
        return {}
    return {r.get("Id"): (r.get("Type"), r.get("Target"))
            for r in ET.fromstring(data).iter(f"{{{NS_PKG_RELS}}}Relationship")}


def next_rid(ids) -> int:
    """The number of the first free ``rIdN`` after the highest of ``ids``."""
    return 1 + max((int(i[3:]) for i in ids if re.fullmatch(r"rId[0-9]+", i)), default=0)


def new_name(parts: dict[str, bytes], stem: str, ext: str) -> str:
    """``stem<N>ext`` with N one more than the highest such part already present."""
    pat = re.compile(re.escape(stem) + r"(\d+)" + re.escape(ext) + "$")
    n = max((int(m.group(1)) for p in parts if (m := pat.match(p))), default=0)
    return f"{stem}{n + 1}{ext}"


def sheet_parts(parts: dict[str, bytes]) -> dict[str, str]:
    """Map sheet name -> worksheet part, in workbook order (via _rels/.rels and workbook rels)."""
    book = next(target_part("", t) for typ, t in relationships(parts, "").values()
                if typ == REL_OFFICE_DOC)
    book_rels = relationships(parts, book)
    sheets = ET.fromstring(parts[book]).iter(f"{{{NS_MAIN}}}sheet")
    return {s.get("name"): target_part(book, book_rels[s.get(f"{{{NS_R}}}id")][1]) for s in sheets}


def read_zip(package: bytes) -> dict[str, bytes]:
    """The package's parts by name, in zip order (a repeated name: the last)."""
    with zipfile.ZipFile(io.BytesIO(package)) as zin:
        return {info.filename: zin.read(info) for info in zin.infolist()}


def write_zip(parts: dict[str, bytes]) -> bytes:
    """The zip of ``parts``, in their order, each deflated under the same header (``ZIP_DATE``,
    ``create_system`` 0, mode 0600), so the bytes depend on neither the platform nor the clock.
    XlsxWriter deflates as zipfile does, so its parts keep their compressed bytes."""
    out = io.BytesIO()
    with zipfile.ZipFile(out, "w") as zout:
        for name, data in parts.items():
            info = zipfile.ZipInfo(name, ZIP_DATE)
            info.compress_type = zipfile.ZIP_DEFLATED
            info.create_system = 0
            info.external_attr = 0o600 << 16
            zout.writestr(info, data)
    return out.getvalue()
