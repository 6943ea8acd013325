"""The LibreOffice side of `xlbuild check` (issue 14): run by the Python that has `uno`
(Debian's python3-uno) as `python3 office_worker.py PROFILE_DIR`, never imported by xlbuild.

It starts one headless soffice with the private profile PROFILE_DIR (macros disabled, links
never updated: xlbuild/office.py writes it), connects, says {"ready": true} on stdout, then
answers one JSON command per stdin line, one JSON line each:

    {"open": P, "area": {sheet: "A1:AM520"}}  -> {"formulas": {sheet: rows}, "values": {sheet: rows}}
                                                 or {"refused": TEXT}
    {"set": {"Sheet!C4": 5.1, "Sheet!C13:C15": [[1], [2], [3]]}}
                                              -> {"values": {sheet: rows}}
    {"reopen": true}                          -> {"values": {sheet: rows}} (the file as loaded)
    {"close": true}                           -> {"closed": true}

A file is loaded hidden, macros never executed, links not updated, automatic calculation off,
and recalculated (calculateAll) before its area is read in bulk; "set" writes numbers into the
open file's cells and recalculates again. A value is a float, a str, null (empty) or
{"error": NAME}. The parent kills this process's group (it and soffice) when a file takes too
long.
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


def read(doc, area):
    """sheet -> rows of the area's values ('' for an empty cell or an empty text), each error
    named: #N/A found for all of them by one ISNA array formula, any other error by its code."""
    out = {}
    for name, span in area.items():
        if not doc.Sheets.hasByName(name):
            continue
        rng = doc.Sheets.getByName(name).getCellRangeByName(span)
        rows = [list(vs) for vs in rng.getDataArray()]
        errors = [(r, c) for r, vs in enumerate(rows) for c, v in enumerate(vs) if v is None]
        if errors:
            where = rng.getRangeAddress()
            na = not_available(doc, name, errors, where.StartRow, where.StartColumn)
            others = 0
            for r, c in errors:
                if (r, c) in na:
                    rows[r][c] = {"error": "#N/A"}
                    continue
                others += 1  # asking a cell costs ~1.6 ms: name the first few, the rest "#ERR"
                code = rng.getCellByPosition(c, r).getError() if others <= MAX_ASKED else 0
                rows[r][c] = {"error": ERRORS.get(code, f"Err:{code}" if code else "#ERR")}
        out[name] = rows
    return out


MAX_ASKED = 200


def not_available(doc, sheet, cells, row0, col0):
    """The (row, column)s of `cells` that hold #N/A: ISNA over their bounding box, as one array
    formula on a scratch sheet, calculated, read, and the sheet removed."""
    top, left = min(r for r, _ in cells), min(c for _, c in cells)
    bottom, right = max(r for r, _ in cells), max(c for _, c in cells)
    box = (f"$'{sheet.replace(chr(39), chr(39) * 2)}'.{column(col0 + left)}{row0 + top + 1}:"
           f"{column(col0 + right)}{row0 + bottom + 1}")
    scratch = "xlbuild_check_errors"
    doc.Sheets.insertNewByName(scratch, doc.Sheets.Count)
    try:
        target = doc.Sheets.getByName(scratch).getCellRangeByPosition(0, 0, right - left, bottom - top)
        target.setArrayFormula(f"=IF(ISNA({box});1;0)")
        doc.calculate()
        flags = target.getDataArray()
    finally:
        doc.Sheets.removeByName(scratch)
    return {(r, c) for r, c in cells if flags[r - top][c - left] == 1.0}


def formulas_of(doc, area):
    out = {}
    for name, span in area.items():
        if doc.Sheets.hasByName(name):
            block = doc.Sheets.getByName(name).getCellRangeByName(span)
            out[name] = [list(row) for row in block.getFormulaArray()]
    return out


def cell(doc, ref):
    sheet, addr = ref.rsplit("!", 1)
    return doc.Sheets.getByName(sheet.strip("'")).getCellRangeByName(addr)


class Open:
    """The document being checked, its area, and the answers to each command."""

    def __init__(self, desktop):
        self.desktop, self.doc, self.area, self.path = desktop, None, {}, None

    def close(self):
        doc, self.doc = self.doc, None
        if doc is not None:
            doc.close(True)
        return {"closed": True}

    def open(self, path, area):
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
        formulas = formulas_of(doc, area)
        doc.calculateAll()
        return {"formulas": formulas, "values": read(doc, area)}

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
            self.path = command["open"]
            return self.open(command["open"], command["area"])
        if "reopen" in command:
            return {"values": self.open(self.path, self.area)["values"]}
        if "set" in command:
            return self.set(command["set"])
        return self.close()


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
