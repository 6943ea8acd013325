"""Excel form controls (scroll bars and buttons), added to the package XlsxWriter wrote.

XlsxWriter cannot write scroll bars, so :func:`add_controls` post-processes its zip. Each
:class:`ScrollBar` or :class:`Button` becomes, from the one description, what Excel 2010+ saves
(../shared/research/excel-form-controls.md, facts from 13 Excel-saved files):

* a VML shape (``ObjectType="Scroll"`` or ``"Button"``, id ``_x0000_sNNNN``) in the sheet's
  legacy drawing: the Excel 2007 form, and the only one LibreOffice and Gnumeric read; a
  control's macro is its ``<x:FmlaMacro>[0]!Name``;
* an ``xl/ctrlProps/ctrlPropN.xml`` part plus a ``<control>`` entry in the sheet, inside
  ``mc:AlternateContent Requires="x14"``; the macro goes on ``<controlPr macro="[0]!Name">``,
  never in the ctrlProp part, whose schema (CT_FormControlPr) has no such attribute;
* a hidden DrawingML copy in the sheet's drawing part, beside the charts
  (``<a14:compatExt spid="_x0000_sNNNN"/>`` inside ``mc:AlternateContent Requires="a14"``).

So a sheet never mixes the Excel 2007 and 2010 styles: every control on it has all three.

It takes the package as workbook.py has XlsxWriter write it, once: no VML part yet (no
comments, no XlsxWriter buttons), and a drawing part (charts) on each sheet that gets
controls; it refuses anything else. Linked cells are written sheet-qualified
(``MassSpring!$T$4``, quoted only when the name needs it) in both parts: LibreOffice resolves an
unqualified link against the *first* sheet, and Excel accepts qualified links.

The package owns: model (what a control is), grid (where it lands), xmlwriter and elements
(the XML it adds), splice (where that goes in XlsxWriter's parts), parts (part names,
relationships, the zip), sheet (one sheet's controls). It imports the standard library and
xlbuild.core (address) only, nothing from grading or classroom.
"""

from __future__ import annotations

from . import elements
from .model import Button, Control, ScrollBar
from .parts import CONTENT_TYPES, CT_VML, ZIP_DATE, read_zip, sheet_parts, write_zip
from .sheet import add_to_sheet
from .splice import insert, read_root
from .xmlwriter import written

__all__ = ["Button", "Control", "ScrollBar", "ZIP_DATE", "add_controls"]


def add_controls(package: bytes, controls: list[Control]) -> bytes:
    """Return ``package`` (.xlsx/.xlsm bytes XlsxWriter wrote) with ``controls`` added;
    deterministic. Sheets are taken in workbook order, each with the next VML id block, and
    new parts come after the package's own, as they are made."""
    parts = read_zip(package)
    sheets = sheet_parts(parts)
    for c in controls:
        if c.sheet not in sheets:
            raise ValueError(f"no sheet named {c.sheet!r}; sheets: {list(sheets)}")
    if any(name.lower().endswith(".vml") for name in parts):
        raise ValueError("the package has VML parts already (comments or buttons): add_controls "
                         "writes each sheet's only legacy drawing")
    types = read_root(parts[CONTENT_TYPES])
    has_vml = any(e.local == "Default" and e.attrs.get("Extension", "").lower() == "vml"
                  for e in types.children)
    entries: list[str] = []
    block = 0
    for sheet, part in sheets.items():
        mine = [c for c in controls if c.sheet == sheet]
        if mine:
            block += 1
            entries += add_to_sheet(parts, part, mine, block)
            if not has_vml:
                entries.append(written(elements.content_type_default, "vml", CT_VML))
                has_vml = True
    parts[CONTENT_TYPES] = insert(parts[CONTENT_TYPES], [(types.end, "".join(entries))])
    return write_zip(parts)
