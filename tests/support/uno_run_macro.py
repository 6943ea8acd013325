"""Open a workbook in a headless LibreOffice, run one of its macros, report.

Run with the Python that has the ``uno`` module (Debian's python3-uno, i.e.
/usr/bin/python3), not the project's Python:

    /usr/bin/python3 tests/support/uno_run_macro.py WORKBOOK MACRO_URL PROFILE_DIR REFS

It starts its own ``soffice`` (private user profile PROFILE_DIR, a private
pipe), loads WORKBOOK with macros allowed (MacroExecutionMode 4: always run,
no warning), reads the buttons' script events, runs MACRO_URL (e.g.
``vnd.sun.star.script:VBAProject.Animation.Animate?language=Basic&location=document``),
reads the cells back and prints one JSON object on stdout.  soffice is always
stopped at the end: through UNO, then by killing its process group.

REFS is a JSON list of what to read after the macro, each "Sheet!A1" (a cell:
its number) or "Sheet!A1:B9" (a range: a list of rows); the caller takes the
addresses from the layout (this Python cannot import xlbuild).  The output
holds each under the ref as given, e.g. ``result["MassSpring!C9"]``.
"""

from __future__ import annotations

import json
import sys
import time

from uno_office import load, office


def data(sheet, ref):
    return [list(row) for row in sheet.getCellRangeByName(ref).getDataArray()]


def read(doc, ref):
    """The value of "Sheet!A1", or the rows of "Sheet!A1:B9"."""
    sheet_name, addr = ref.rsplit("!", 1)
    sheet = doc.Sheets.getByName(sheet_name)
    if ":" in addr:
        return data(sheet, addr)
    return sheet.getCellRangeByName(addr).getValue()


def button_events(doc):
    """(sheet, control name, label, [(listener, method, type, code)], linked cell or None)"""
    found = []
    sheets = doc.Sheets
    for i in range(sheets.Count):
        sheet = sheets.getByIndex(i)
        forms = sheet.DrawPage.Forms
        for f in range(forms.Count):
            form = forms.getByIndex(f)
            for c in range(form.Count):
                control = form.getByIndex(c)
                label = control.Label if hasattr(control, "Label") else ""
                events = [
                    (e.ListenerType, e.EventMethod, e.ScriptType, e.ScriptCode)
                    for e in form.getScriptEvents(c)
                ]
                binding = control.getValueBinding() if hasattr(control, "getValueBinding") else None
                linked = None
                if binding is not None and hasattr(binding, "BoundCell"):
                    cell = binding.BoundCell
                    at = sheets.getByIndex(cell.Sheet).getCellByPosition(cell.Column, cell.Row)
                    linked = f"{sheets.getByIndex(cell.Sheet).Name}!" + \
                        at.AbsoluteName.split(".")[-1].replace("$", "")
                found.append((sheet.Name, control.Name, label, events, linked))
    return found


def main(path, macro_url, profile, refs):
    result = {}
    with office(profile) as (desktop, started):
        result["start_s"] = started
        doc = load(desktop, path, macros=True)
        result["sheets"] = list(doc.Sheets.ElementNames)
        result["buttons"] = button_events(doc)
        libraries = doc.BasicLibraries
        result["basic_libraries"] = list(libraries.ElementNames)
        if libraries.hasByName("VBAProject"):
            libraries.loadLibrary("VBAProject")
            lib = libraries.getByName("VBAProject")
            result["basic_modules"] = {
                name: lib.getByName(name) for name in lib.ElementNames}

        script = doc.getScriptProvider().getScript(macro_url)
        t1 = time.monotonic()
        script.invoke((), (), ())
        result["macro_s"] = round(time.monotonic() - t1, 3)

        for ref in refs:
            result[ref] = read(doc, ref)
        doc.close(True)
    print(json.dumps(result))


if __name__ == "__main__":
    main(*sys.argv[1:4], json.loads(sys.argv[4]))
