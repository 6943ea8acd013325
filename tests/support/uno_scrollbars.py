"""Open a workbook in LibreOffice through UNO, list its scroll bars, move some, read cells.

Runs under the system Python that has python3-uno (``/usr/bin/python3``), not under pytest's:
tests/test_controls.py starts it as a subprocess. It starts its own headless soffice with a
private profile, prints one JSON object and stops that soffice again.

    /usr/bin/python3 tests/support/uno_scrollbars.py BOOK.xlsx [--set SHEET/NAME=VALUE]... \
        [--cell SHEET!A1]...

Moving a bar means setting its model's ``ScrollValue`` (what dragging the thumb does); the
model's cell binding (``OCellValueBinding``) then writes the linked cell at once.
"""

import argparse
import json
import shutil
import sys
import tempfile

from uno_office import load, office

SCROLL_BAR = "com.sun.star.form.component.ScrollBar"


def scroll_bars(doc):
    """(sheet, model) for every scroll-bar control model, in sheet and draw-page order."""
    for sheet in doc.Sheets:
        page = sheet.DrawPage
        for i in range(page.Count):
            shape = page.getByIndex(i)
            if shape.supportsService("com.sun.star.drawing.ControlShape"):
                model = shape.Control
                if model.supportsService(SCROLL_BAR):
                    yield sheet, model


def describe(doc, sheet, model):
    binding = model.getValueBinding()
    bound = None
    if binding is not None and binding.supportsService("com.sun.star.table.CellValueBinding"):
        addr = binding.BoundCell
        sheet_of_cell = doc.Sheets.getByIndex(addr.Sheet)
        cell = sheet_of_cell.getCellByPosition(addr.Column, addr.Row)
        bound = f"{sheet_of_cell.Name}!{cell.AbsoluteName.split('.')[-1].replace('$', '')}"
    return {
        "sheet": sheet.Name, "name": model.Name, "min": model.ScrollValueMin,
        "max": model.ScrollValueMax, "inc": model.LineIncrement, "page": model.BlockIncrement,
        "value": model.ScrollValue,
        "orientation": "horizontal" if model.Orientation == 0 else "vertical",
        "binding": binding.ImplementationName if binding is not None else None,
        "linked_cell": bound,
    }


def read_cells(doc, refs):
    out = {}
    for ref in refs:
        sheet, cell = ref.split("!")
        out[ref] = doc.Sheets.getByName(sheet).getCellRangeByName(cell).Value
    return out


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("book")
    ap.add_argument("--set", action="append", default=[], metavar="SHEET!LINKEDCELL=VALUE")
    ap.add_argument("--cell", action="append", default=[], metavar="SHEET!A1")
    args = ap.parse_args()

    profile = tempfile.mkdtemp(prefix="xlbuild-uno-")
    try:
        with office(profile) as (desktop, _):
            doc = load(desktop, args.book)
            result = {"controls": [describe(doc, s, m) for s, m in scroll_bars(doc)],
                      "before": read_cells(doc, args.cell)}
            for item in args.set:
                target, value = item.rsplit("=", 1)  # the bar linked to that cell
                model = next(m for s, m in scroll_bars(doc)
                             if describe(doc, s, m)["linked_cell"] == target)
                model.ScrollValue = int(value)  # the binding writes the linked cell
            result["after_set"] = read_cells(doc, args.cell)
            doc.calculateAll()
            result["after_recalc"] = read_cells(doc, args.cell)
            doc.close(True)
        json.dump(result, sys.stdout, indent=1)
    finally:
        shutil.rmtree(profile, ignore_errors=True)


if __name__ == "__main__":
    main()
