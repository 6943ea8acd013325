"""The LibreOffice side of `xlbuild check`: run by the Python that has `uno`
(Debian's python3-uno) as `python3 office_worker.py PROFILE_DIR`, never imported by xlbuild.

It starts one headless soffice with the private profile PROFILE_DIR (macros disabled, links
never updated: xlbuild/office.py writes it), connects, says {"ready": true} on stdout, then
answers one JSON command per stdin line, one JSON line each:

    {"open": P, "area": {sheet: [BOX, ...]}, "formulas": {sheet: [BOX, ...]}}
        (BOX: [top, left, bottom, right], zero-based)  -> {"formulas": {sheet: [rows, ...]},
        "values": {sheet: [rows, ...]}, "formula_cells": {sheet: [BOX, ...]}}  or {"refused": TEXT}
    {"set": {"Sheet!C4": 5.1, "Sheet!C13:C15": [[1], [2], [3]]}}  -> {"values": ...}

A file is loaded hidden, macros never executed, links not updated, automatic calculation off;
its formulas are read, then it is recalculated (calculateAll) and each sheet's box read in
bulk (rows and columns zero-based); "set" writes numbers into the open file's cells and recalculates again. A
value is a float, a str ('' also for an empty cell) or {"error": NAME}. The parent kills this
process's group (it and soffice) when a file takes too long.
"""
import json
import os
import subprocess
import sys
import time

import uno  # noqa: F401  (before the com.sun.star imports)
from com.sun.star.beans import PropertyValue
from com.sun.star.connection import NoConnectException

SPREADSHEET = "com.sun.star.sheet.SpreadsheetDocument"
ERRORS = {532: "#DIV/0!", 519: "#VALUE!", 524: "#REF!", 525: "#NAME?", 503: "#NUM!",
          502: "#NUM!", 32767: "#N/A", 521: "#NULL!"}
CONNECT_S = 60
VALUE, STRING, FORMULA = 1, 4, 16  # com.sun.star.sheet.CellFlags


def prop(name, value):
    p = PropertyValue()
    p.Name, p.Value = name, value
    return p


def start(profile):
    """soffice in this process's group (the parent kills the group), and its Desktop."""
    pipe = f"xlbuild_check_{os.getpid()}"
    subprocess.Popen(
        ["soffice", "--headless", "--invisible", "--norestore", "--nologo", "--nodefault",
         "--nolockcheck", "--nofirststartwizard",
         "-env:UserInstallation=" + uno.systemPathToFileUrl(os.path.abspath(profile)),
         f"--accept=pipe,name={pipe};urp;StarOffice.ComponentContext"],
        stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    local = uno.getComponentContext()
    resolver = local.ServiceManager.createInstanceWithContext("com.sun.star.bridge.UnoUrlResolver", local)
    deadline = time.monotonic() + CONNECT_S
    while True:
        try:
            ctx = resolver.resolve(f"uno:pipe,name={pipe};urp;StarOffice.ComponentContext")
            break
        except NoConnectException:
            if time.monotonic() > deadline:
                raise
            time.sleep(0.1)
    return ctx.ServiceManager.createInstanceWithContext("com.sun.star.frame.Desktop", ctx)


def load(desktop, path):
    # MacroExecutionMode 0 = NEVER_EXECUTE; UpdateDocMode 0 = NO_UPDATE (no link is followed)
    args = (prop("Hidden", True), prop("MacroExecutionMode", 0), prop("UpdateDocMode", 0),
            prop("Silent", True), prop("RepairPackage", False))
    return desktop.loadComponentFromURL(uno.systemPathToFileUrl(os.path.abspath(path)), "_blank", 0, args)


def column(c):
    name, c = "", c + 1
    while c:
        c, rest = divmod(c - 1, 26)
        name = chr(65 + rest) + name
    return name


def box_range(doc, name, box):
    """The range of (top, left, bottom, right), zero-based, on sheet `name`."""
    top, left, bottom, right = box
    return doc.Sheets.getByName(name).getCellRangeByPosition(left, top, right, bottom)


def read(doc, area):
    """sheet -> the rows of each of its boxes' values; errors named: #N/A found for all of them
    by one ISNA array formula a box, any other error by its own code. One bulk read a box: each
    UNO call costs ~2 ms, a bulk read of thousands of cells a few."""
    out = {}
    for name, boxes in area.items():
        if doc.Sheets.hasByName(name):
            out[name] = [read_box(doc, name, box) for box in boxes]
    return out


def read_box(doc, name, box):
    """The rows of one box's values, errors named."""
    whole = box_range(doc, name, box)
    rows = [list(vs) for vs in whole.getDataArray()]
    errors = [(r, c) for r, vs in enumerate(rows) for c, v in enumerate(vs) if v is None]
    if errors:
        na = not_available(doc, doc.Sheets.getByName(name), whole, errors)
        asked = 0
        for r, c in errors:
            if (r, c) in na:
                rows[r][c] = {"error": "#N/A"}
                continue
            asked += 1  # asking a cell costs ~1.6 ms: name the first few, the rest "#ERR"
            code = whole.getCellByPosition(c, r).getError() if asked <= MAX_ASKED else 0
            rows[r][c] = {"error": ERRORS.get(code, f"Err:{code}" if code else "#ERR")}
    return rows


MAX_ASKED = 200
SCRATCH_ROW = 200000  # zero-based: far below anything a workbook of ours holds (the gate: 100000)


def not_available(doc, sheet, whole, errors):
    """The (row, column)s of `errors` (inside `whole`) that hold #N/A: ISNA over their bounding
    box as one array formula far below on the same sheet, calculated, read, and cleared."""
    top, left = min(r for r, _ in errors), min(c for _, c in errors)
    bottom, right = max(r for r, _ in errors), max(c for _, c in errors)
    a = whole.getRangeAddress()
    box = (f"{column(a.StartColumn + left)}{a.StartRow + top + 1}:"
           f"{column(a.StartColumn + right)}{a.StartRow + bottom + 1}")
    target = sheet.getCellRangeByPosition(0, SCRATCH_ROW, right - left, SCRATCH_ROW + bottom - top)
    try:
        target.setArrayFormula(f"=IF(ISNA({box});1;0)")
        doc.calculate()
        flags = target.getDataArray()
    finally:
        target.clearContents(VALUE | STRING | FORMULA)
    return {(r, c) for r, c in errors if flags[r - top][c - left] == 1.0}


def formula_cells(doc, name, boxes):
    """The (top, left, bottom, right)s, zero-based, of the cells holding a formula within the
    boxes: one query each, not every formula's text."""
    out = []
    for box in boxes:
        found = box_range(doc, name, box).queryContentCells(FORMULA)
        out += [[a.StartRow, a.StartColumn, a.EndRow, a.EndColumn] for a in found.getRangeAddresses()]
    return out


def formulas_of(doc, boxes):
    """sheet -> the rows of each of its boxes' formulas ('' where none)."""
    return {name: [[list(row) for row in box_range(doc, name, box).getFormulaArray()] for box in wanted]
            for name, wanted in boxes.items() if doc.Sheets.hasByName(name)}


def cell(doc, ref):
    sheet, addr = ref.rsplit("!", 1)
    return doc.Sheets.getByName(sheet.strip("'")).getCellRangeByName(addr)


class Open:
    """The document being checked, its area, and the answers to each command."""

    def __init__(self, desktop):
        self.desktop, self.doc, self.area = desktop, None, {}

    def close(self):
        doc, self.doc = self.doc, None
        if doc is not None:
            doc.close(True)

    def open(self, path, area, formulas):
        self.close()
        try:
            doc = load(self.desktop, path)
        except Exception as e:  # IllegalArgumentException, IOException: it cannot be opened
            return {"refused": f"damaged: LibreOffice cannot open it ({type(e).__name__})"}
        if doc is None:
            return {"refused": "damaged: LibreOffice cannot open it"}
        if not doc.supportsService(SPREADSHEET):  # random bytes may load as a text document
            doc.close(True)
            return {"refused": "not a spreadsheet"}
        self.doc, self.area = doc, area
        doc.enableAutomaticCalculation(False)
        text = formulas_of(doc, formulas)
        where = {name: formula_cells(doc, name, boxes) for name, boxes in area.items()
                 if doc.Sheets.hasByName(name)}
        doc.calculateAll()
        return {"formulas": text, "formula_cells": where, "values": read(doc, area)}

    def set(self, inputs):
        """Numbers into cells, a block of them into a range (its contents cleared first: an
        array formula cannot be overwritten in part), then recalculate."""
        for ref, value in inputs.items():
            target = cell(self.doc, ref)
            if isinstance(value, list):
                target.clearContents(VALUE | STRING | FORMULA)
                target.setDataArray(tuple(tuple(float(x) for x in row) for row in value))
            else:
                target.setValue(float(value))
        self.doc.calculateAll()
        return {"values": read(self.doc, self.area)}

    def answer(self, command):
        if "open" in command:
            return self.open(command["open"], command["area"], command["formulas"])
        if "set" in command and self.doc is not None:
            return self.set(command["set"])
        return {"error": f"unknown command {sorted(command)[:3]}"}


def main():
    desktop = start(sys.argv[1])
    print(json.dumps({"ready": True}), flush=True)
    book = Open(desktop)
    for line in sys.stdin:
        try:
            result = book.answer(json.loads(line))
        except Exception as e:
            result = {"error": f"{type(e).__name__}: {str(e)[:200]}"}
        print(json.dumps(result), flush=True)
    try:
        desktop.terminate()
    except Exception:
        pass


if __name__ == "__main__":
    main()
