"""Play a scripted session in one headless LibreOffice: open workbooks, move scroll bars, run
macros, read cells, formulas, shapes and events; print one JSON object.

Runs under the system Python that has python3-uno (``/usr/bin/python3``), not under pytest's:
tests/test_interactivity.py writes a job file and starts this script once per test module, so
soffice starts once for every check.

    /usr/bin/python3 tests/support/uno_interactivity.py JOB.json

JOB.json is ``{"profile": DIR, "steps": [STEP, ...]}``; every STEP is an object with an ``op``
and a ``tag`` (the key of its result in the output's ``"results"``):

=========================================  ====================================================
``{"op": "open", "path": P, "macros": B}``  load P (hidden); ``macros`` allows its macros to run
``{"op": "close"}``                         close the open document
``{"op": "controls"}``                      every scroll bar: sheet, name, range, steps, value,
                                            orientation, linked cell, shape rectangle (1/100 mm)
``{"op": "events"}``                        every form control's script events
``{"op": "modules"}``                       the Basic source of each module of VBAProject
``{"op": "read", "refs": [...]}``           values of "Sheet!A1" or "Sheet!A1:B9" (see below)
``{"op": "formulas", "refs": [...]}``       the Formula property of single cells
``{"op": "rects", "refs": [...]}``          [x, y, width, height] of cell ranges, 1/100 mm
``{"op": "set", "sheet": S, "bar": L,       the bar linked to cell L: ScrollValue = V (dragging the
  "value": V}``                             thumb stores; the cell binding writes the cell)
``{"op": "fire", "sheet": S, "bar": N,      the bar's *view* control gets V and the adjustment
  "value": V}``                             event its window sends when a user moves the bar
``{"op": "recalc"}``                        doc.calculateAll()
``{"op": "run", "macro": "Module.Sub"}``    run a macro of the document's VBAProject
=========================================  ====================================================

A value is a float, a str, None (empty) or ``{"error": CODE}`` (LibreOffice's error code, 32767
for #N/A); a range reads as a list of rows.  A step that raises records ``{"exception": TEXT}``
as its result and the session goes on.  soffice runs in its own process group with the private
profile DIR and is always stopped at the end, through UNO and then by killing that group.
"""

import json
import os
import sys
import time
import traceback

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from uno_office import cell_value as _cell_value, load, office  # noqa: E402  (imports uno first)
from com.sun.star.awt import AdjustmentEvent  # noqa: E402
from uno_run_macro import button_events  # noqa: E402
from uno_scrollbars import describe, scroll_bars  # noqa: E402

MACRO_URL = "vnd.sun.star.script:VBAProject.{}?language=Basic&location=document"


def cell_value(cell):
    return _cell_value(cell, named_errors=False)  # tests compare LibreOffice's error codes


def read(doc, ref):
    sheet, addr = ref.split("!")
    rng = doc.Sheets.getByName(sheet).getCellRangeByName(addr)
    if ":" not in addr:
        return cell_value(rng)
    rows = []
    for r, row in enumerate(rng.getDataArray()):
        out = []
        for c, v in enumerate(row):
            if isinstance(v, float):
                out.append(v)
            else:  # an error (None here), empty or text: ask the cell
                out.append(cell_value(rng.getCellByPosition(c, r)))
        rows.append(out)
    return rows


def find_bar(doc, sheet_name, link):
    """The scroll bar on `sheet_name` linked to cell `link` ("L41"): Excel's VML ids
    (_x0000_sNNNN) leave LibreOffice to name the bars itself, so the link is what tells them."""
    found = [m for s, m in scroll_bars(doc) if s.Name == sheet_name
             and describe(doc, s, m)["linked_cell"] == f"{sheet_name}!{link}"]
    if len(found) != 1:
        raise LookupError(f"{len(found)} scroll bars linked to {link!r} on {sheet_name!r}")
    return found[0]


def controls(doc):
    out = []
    for sheet in doc.Sheets:
        page = sheet.DrawPage
        for i in range(page.Count):
            shape = page.getByIndex(i)
            if not shape.supportsService("com.sun.star.drawing.ControlShape"):
                continue
            model = shape.Control
            if not model.supportsService("com.sun.star.form.component.ScrollBar"):
                continue
            item = describe(doc, sheet, model)
            binding = model.getValueBinding()
            item["linked_sheet"] = (doc.Sheets.getByIndex(binding.BoundCell.Sheet).Name
                                    if binding is not None else None)
            item["rect"] = [shape.Position.X, shape.Position.Y, shape.Size.Width,
                            shape.Size.Height]
            out.append(item)
    return out


def step(doc, desktop, s):
    op = s["op"]
    if op == "open":
        new = load(desktop, s["path"], macros=bool(s.get("macros")))
        return new, {"sheets": list(new.Sheets.ElementNames)}
    if doc is None:
        raise RuntimeError("no open document")
    if op == "close":
        doc.close(True)
        return None, True
    if op == "controls":
        return doc, controls(doc)
    if op == "events":
        return doc, button_events(doc)
    if op == "modules":
        libraries = doc.BasicLibraries
        if not libraries.hasByName("VBAProject"):
            return doc, None
        libraries.loadLibrary("VBAProject")
        lib = libraries.getByName("VBAProject")
        return doc, {name: lib.getByName(name) for name in lib.ElementNames}
    if op == "read":
        return doc, {ref: read(doc, ref) for ref in s["refs"]}
    if op == "formulas":
        out = {}
        for ref in s["refs"]:
            sheet, addr = ref.split("!")
            out[ref] = doc.Sheets.getByName(sheet).getCellRangeByName(addr).getFormula()
        return doc, out
    if op == "rects":
        out = {}
        for ref in s["refs"]:
            sheet, addr = ref.split("!")
            rng = doc.Sheets.getByName(sheet).getCellRangeByName(addr)
            out[ref] = [rng.Position.X, rng.Position.Y, rng.Size.Width, rng.Size.Height]
        return doc, out
    if op == "set":
        find_bar(doc, s["sheet"], s["bar"]).ScrollValue = int(s["value"])
        return doc, True
    if op == "fire":
        model = find_bar(doc, s["sheet"], s["bar"])
        controller = doc.CurrentController
        controller.setActiveSheet(doc.Sheets.getByName(s["sheet"]))
        control = controller.getControl(model)
        control.setValue(int(s["value"]))
        event = AdjustmentEvent()
        event.Source, event.Value = control, int(s["value"])
        control.adjustmentValueChanged(event)  # as the control's window does on a user's move
        return doc, True
    if op == "recalc":
        doc.calculateAll()
        return doc, True
    if op == "run":
        t0 = time.monotonic()
        doc.getScriptProvider().getScript(MACRO_URL.format(s["macro"])).invoke((), (), ())
        return doc, {"seconds": round(time.monotonic() - t0, 3)}
    raise ValueError(f"unknown op {op!r}")


def main(job_path):
    with open(job_path, encoding="utf-8") as f:
        job = json.load(f)
    t0 = time.monotonic()
    output = {"results": {}}
    with office(job["profile"]) as (desktop, started):
        output["start_s"] = started
        doc = None
        for s in job["steps"]:
            try:
                doc, result = step(doc, desktop, s)
            except Exception:
                result = {"exception": traceback.format_exc(limit=3)}
            output["results"][s["tag"]] = result
        if doc is not None:
            doc.close(True)
    output["total_s"] = round(time.monotonic() - t0, 2)
    json.dump(output, sys.stdout)


if __name__ == "__main__":
    main(sys.argv[1])
