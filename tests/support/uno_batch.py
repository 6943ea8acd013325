"""Recalculate many workbooks in ONE headless LibreOffice and write every sheet's values at full
double precision as JSON: the cheap, exact reader for parameter sweeps (tests/support/batch.py runs it).

Runs under the system Python that has python3-uno (``/usr/bin/python3``), not under pytest's:

    /usr/bin/python3 tests/support/uno_batch.py JOB.json

JOB.json is ``{"profile": DIR, "files": [ENTRY, ...], "out": PATH, "deadline_s": S}``, each ENTRY
a path or ``{"path": P, "inputs": {"Sheet1!C4": 5.1, ...}}``.  Each file is opened hidden with
macros never run, the inputs are set (a number with setValue, a text with setString), every
formula is recalculated (``doc.calculateAll()``, automatic recalculation off meanwhile so the
inputs do not each trigger one), and each sheet's used area from A1 is read.  Consecutive
entries naming the same path share one loaded document: the previous entry's input cells are
put back as they were first, so a sweep over inputs loads the file once.

PATH receives ``{"results": [RESULT, ...], "start_s", "total_s"}``, one RESULT per ENTRY, in
order: ``{"sheets": {name: rows}, "seconds": S, "soffice_pids": [...]}``, or ``{"load_error":
TEXT}`` for a file that does not load as a spreadsheet, or ``{"exception": TEXT}`` for anything
else (an input cell that does not exist, say); the session goes on either way.  A cell is a
float (a JSON number written with repr: exact), a str, null (empty) or ``{"error": NAME}``,
Excel's spelling of LibreOffice's error code (``ERROR_NAMES``; other codes read ``Err:<code>``,
SQRT(-1) gives LibreOffice's own Err:502).  Booleans and dates come back as numbers, as
LibreOffice holds them.  ``soffice_pids`` are the processes running with the private profile
DIR when the file was read: the same for every file shows one session served them all.

DIR should set OOXMLRecalcMode to "never" (tests/support/batch.py writes it): calculateAll recalculates
once, after the inputs are set.
"""

import json
import os
import sys
import time
import traceback

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from uno_office import cell_value, error_name, load, office  # noqa: E402  (imports uno first)
import uno  # noqa: E402

SPREADSHEET = "com.sun.star.sheet.SpreadsheetDocument"


def sheet_rows(doc, sheet):
    """The used area from A1 as rows, from two bulk reads.  getDataArray gives a float for a
    number, the text for a text, "" for an empty cell and for a formula's empty text, and None
    (a void Any) for an error; getFormulaArray tells those two "" apart.  Errors' codes are
    read in bulk too (error_codes): asking each cell costs ~0.7 ms, a workbook has thousands."""
    cursor = sheet.createCursor()
    cursor.gotoEndOfUsedArea(False)
    end = cursor.RangeAddress
    area = sheet.getCellRangeByPosition(0, 0, end.EndColumn, end.EndRow)
    data, formulas = area.getDataArray(), area.getFormulaArray()
    rows = [[None if v == "" and f == "" else v for v, f in zip(values, texts)]
            for values, texts in zip(data, formulas)]
    errors = [(r, c) for r, values in enumerate(data) for c, v in enumerate(values) if v is None]
    for (r, c), code in zip(errors, error_codes(doc, sheet, errors)):
        rows[r][c] = ({"error": error_name(int(code))} if isinstance(code, float)
                      else cell_value(area.getCellByPosition(c, r)))  # not an error after all?
    return rows


def error_codes(doc, sheet, cells):
    """LibreOffice's error code of each (row, column) of `sheet`, by ERRORTYPE formulas on a
    scratch sheet (one bulk write, calculate, one bulk read), removed again; None where the
    formula found no error."""
    if not cells:
        return []
    top, left = min(r for r, _ in cells), min(c for _, c in cells)
    bottom, right = max(r for r, _ in cells), max(c for _, c in cells)
    wanted = set(cells)
    name = "'" + sheet.Name.replace("'", "''") + "'"
    formulas = tuple(tuple(f"=ERRORTYPE(${name}.{column_name(c)}{r + 1})" if (r, c) in wanted
                           else "" for c in range(left, right + 1)) for r in range(top, bottom + 1))
    scratch_name = "xlbuild_errors"
    doc.Sheets.insertNewByName(scratch_name, doc.Sheets.Count)
    try:
        block = doc.Sheets.getByName(scratch_name).getCellRangeByPosition(left, top, right, bottom)
        block.setFormulaArray(formulas)
        doc.calculate()  # automatic recalculation is off: computes the new formulas only
        codes = block.getDataArray()
    finally:
        doc.Sheets.removeByName(scratch_name)
    return [codes[r - top][c - left] for r, c in cells]


def column_name(c):
    """0 -> A, 25 -> Z, 26 -> AA (xlbuild.sheets.col_name; the UNO Python runs without xlbuild)."""
    name = ""
    c += 1
    while c:
        c, rest = divmod(c - 1, 26)
        name = chr(65 + rest) + name
    return name


def split_ref(doc, ref):
    """The cell of "Sheet1!C4" (or "'My sheet'!C4")."""
    sheet, addr = ref.rsplit("!", 1)
    return doc.Sheets.getByName(sheet.strip("'")).getCellRangeByName(addr)


def snapshot(cell):
    """What to put back: (kind, content) of a constant or formula cell, exactly."""
    kind = cell.Type.value
    if kind == "VALUE":
        return kind, cell.getValue()
    if kind == "TEXT":
        return kind, cell.getString()
    return kind, cell.getFormula()  # FORMULA; "" for EMPTY


def put(cell, kind, content):
    """Write what snapshot read (or an input) back into the cell."""
    if kind == "VALUE":
        cell.setValue(content)
    elif kind == "TEXT":
        cell.setString(content)
    else:
        cell.setFormula(content)


def soffice_pids(profile_url):
    """Processes whose command line names our private profile (soffice.bin and its launcher)."""
    found = []
    for pid in os.listdir("/proc"):
        if pid.isdigit() and int(pid) != os.getpid():
            try:
                with open(f"/proc/{pid}/cmdline", "rb") as f:
                    if profile_url.encode() in f.read():
                        found.append(int(pid))
            except OSError:
                pass
    return sorted(found)


def evaluate(doc, inputs, profile_url):
    """Set the inputs, recalculate everything, read every sheet."""
    for ref, value in inputs.items():
        cell = split_ref(doc, ref)
        put(cell, "TEXT" if isinstance(value, str) else "VALUE",
            value if isinstance(value, str) else float(value))
    doc.calculateAll()
    sheets = {sheet.Name: sheet_rows(doc, sheet) for sheet in list(doc.Sheets)}
    return {"sheets": sheets, "soffice_pids": soffice_pids(profile_url)}


class Session:
    """The open document, its path, and the original contents of the cells inputs changed."""

    def __init__(self, desktop):
        self.desktop, self.doc, self.path, self.saved = desktop, None, None, {}

    def close(self):
        doc, self.doc, self.path, self.saved = self.doc, None, None, {}
        if doc is not None:
            doc.close(True)

    def open(self, path):
        """The document of `path`: the open one with its input cells put back, or a new load."""
        if self.doc is not None and path == self.path:
            for ref, (kind, content) in self.saved.items():
                put(split_ref(self.doc, ref), kind, content)
            return self.doc
        self.close()
        doc = load(self.desktop, path)
        if not doc.supportsService(SPREADSHEET):  # random bytes may load as a text document
            kind = doc.ImplementationName
            doc.close(True)
            raise RuntimeError(f"{path} opened as {kind}, not a spreadsheet")
        doc.enableAutomaticCalculation(False)
        self.doc, self.path = doc, path
        return doc


def run_entry(session, entry, profile_url):
    """One entry's result; a file that does not load gives {"load_error": ...}."""
    entry = {"path": entry} if isinstance(entry, str) else entry
    path, inputs = os.path.abspath(entry["path"]), entry.get("inputs") or {}
    t0 = time.monotonic()
    try:
        doc = session.open(path)
    except Exception:
        session.close()
        return {"load_error": traceback.format_exc(limit=2)}
    try:
        for ref in inputs:
            session.saved.setdefault(ref, snapshot(split_ref(doc, ref)))
        result = evaluate(doc, inputs, profile_url)
    except Exception:
        session.close()
        return {"exception": traceback.format_exc(limit=3)}
    result["seconds"] = round(time.monotonic() - t0, 3)
    return result


def main(job_path):
    with open(job_path, encoding="utf-8") as f:
        job = json.load(f)
    t0 = time.monotonic()
    profile_url = uno.systemPathToFileUrl(os.path.abspath(job["profile"]))
    output = {"results": []}
    with office(job["profile"], int(job.get("deadline_s", 600))) as (desktop, started):
        output["start_s"] = started
        session = Session(desktop)
        for entry in job["files"]:
            output["results"].append(run_entry(session, entry, profile_url))
        session.close()
    output["total_s"] = round(time.monotonic() - t0, 2)
    with open(job["out"], "w", encoding="utf-8") as f:
        json.dump(output, f)


if __name__ == "__main__":
    main(sys.argv[1])
