"""One sheet's controls, written into the package: a new VML part, one ctrlProp part each, the
sheet's <legacyDrawing> and x14 <controls>, their relationships, and the DrawingML copies in
the drawing part XlsxWriter wrote for the sheet's charts.

Imports the standard library only (and this package's modules).
"""

from __future__ import annotations

from . import elements
from .grid import Grid, place
from .model import Control, Placed
from .parts import (
    CT_CTRL_PROP,
    NS_R,
    REL_CTRL_PROP,
    REL_VML,
    new_name,
    next_rid,
    relationships,
    relative_target,
    rels_name,
    target_part,
)
from .splice import Worksheet, insert, read_root, read_worksheet
from .xmlwriter import Writer, attributes, written

IDS_PER_BLOCK = 1024  # shape ids of one VML part's <o:idmap> block

# CT_Worksheet's children that must come after <legacyDrawing>, and after <controls> (the
# mc:AlternateContent that holds <controls> counts as one of the former).
_AFTER_LEGACY = {"legacyDrawingHF", "drawingHF", "picture", "oleObjects", "controls",
                 "webPublishItems", "tableParts", "extLst", "AlternateContent"}
_AFTER_CONTROLS = {"webPublishItems", "tableParts", "extLst"}

# What the <worksheet> root must declare for the x14 block, in the order they are added.
_PREFIXES = (("xdr", elements.NS_XDR), ("x14", elements.NS_X14), ("mc", elements.NS_MC),
             ("r", NS_R))


def add_to_sheet(parts: dict[str, bytes], sheet_part: str, controls: list[Control],
                 block: int) -> list[str]:
    """Write ``controls`` (all on the sheet in ``sheet_part``) with VML id block ``block``;
    return the content-type entries of the parts added, for [Content_Types].xml."""
    _check_names(controls)
    sheet = read_worksheet(parts[sheet_part])
    if sheet.child("legacyDrawing") is not None:
        raise ValueError(f"{sheet_part} has a legacy drawing already (comments or buttons)")
    drawing = sheet.child("drawing")
    if drawing is None:
        raise ValueError(f"{sheet_part} has no drawing part (charts): the controls' DrawingML "
                         "copies go beside them")
    rels = relationships(parts, sheet_part)
    drawing_part = target_part(sheet_part, rels[drawing.attrs["r:id"]][1])
    grid = Grid(sheet.sheet_format, sheet.cols, sheet.rows)
    placed = [place(c, block * IDS_PER_BLOCK + k, k, grid) for k, c in enumerate(controls, 1)]

    rid = next_rid(rels)
    vml = new_name(parts, "xl/drawings/vmlDrawing", ".vml")
    parts[vml] = written(elements.vml_part, block, placed).encode("utf-8")
    new_rels, x14, types = [(f"rId{rid}", REL_VML, vml)], [], []
    for k, p in enumerate(placed, 1):
        prop = new_name(parts, "xl/ctrlProps/ctrlProp", ".xml")
        parts[prop] = written(elements.ctrl_prop, p.control).encode("utf-8")
        types.append(written(elements.content_type_override, prop, CT_CTRL_PROP))
        new_rels.append((f"rId{rid + k}", REL_CTRL_PROP, prop))
        x14.append((p, f"rId{rid + k}"))
    parts[sheet_part] = _sheet_xml(parts[sheet_part], sheet, f"rId{rid}", x14)
    _add_rels(parts, sheet_part, new_rels)
    _add_copies(parts, drawing_part, placed)
    return types


def _check_names(controls: list[Control]) -> None:
    if len(controls) > IDS_PER_BLOCK:
        raise ValueError(f"{len(controls)} controls on sheet {controls[0].sheet!r}: at most "
                         f"{IDS_PER_BLOCK} (one VML id block)")
    names = [c.name for c in controls if c.name]
    for name in names:
        if names.count(name) > 1:
            raise ValueError(f"control name {name!r} is used twice on sheet {controls[0].sheet!r}")


def _sheet_xml(data: bytes, sheet: Worksheet, vml_rid: str,
               x14: list[tuple[Placed, str]]) -> bytes:
    """The sheet with its <legacyDrawing>, its x14 <controls> block, each in its place in
    CT_Worksheet's order, and the namespaces they need declared on the root."""
    missing = []
    for prefix, uri in _PREFIXES:
        bound = sheet.attrs.get(f"xmlns:{prefix}")
        if bound is None:
            missing.append((f"xmlns:{prefix}", uri))
        elif bound != uri:
            raise ValueError(f"prefix {prefix!r} is bound to {bound!r} on <worksheet>")
    return insert(data, [(sheet.head_end, attributes(missing)),
                         (sheet.before(_AFTER_LEGACY), written(elements.legacy_drawing, vml_rid)),
                         (sheet.before(_AFTER_CONTROLS), written(elements.x14_controls, x14))])


def _add_rels(parts: dict[str, bytes], source: str, rels: list[tuple[str, str, str]]) -> None:
    """Append relationships (Id, Type, target part) to ``source``'s relationships part."""
    name = rels_name(source)
    w = Writer()
    for rid, rel_type, part in rels:
        elements.relationship(w, rid, rel_type, relative_target(source, part))
    parts[name] = insert(parts[name], [(read_root(parts[name]).end, w.getvalue())])


def _add_copies(parts: dict[str, bytes], drawing_part: str, placed: list[Placed]) -> None:
    """Append each control's hidden DrawingML copy to the sheet's drawing part."""
    root = read_root(parts[drawing_part])
    if root.name != "xdr:wsDr" or root.attrs.get("xmlns:a") != elements.NS_A:
        raise ValueError(f"{drawing_part}: expected <xdr:wsDr> declaring xmlns:a")
    w = Writer()
    for p in placed:
        elements.drawing_copy(w, p)
    parts[drawing_part] = insert(parts[drawing_part], [(root.end, w.getvalue())])
