"""Open a workbook in a headless LibreOffice, run one of its macros, report.

Run with the Python that has the ``uno`` module (Debian's python3-uno, i.e.
/usr/bin/python3), not the project's Python:

    /usr/bin/python3 tests/uno_run_macro.py WORKBOOK MACRO_URL PROFILE_DIR

It starts its own ``soffice`` (private user profile PROFILE_DIR, a private
pipe), loads WORKBOOK with macros allowed (MacroExecutionMode 4: always run,
no warning), reads the buttons' script events, runs MACRO_URL (e.g.
``vnd.sun.star.script:VBAProject.Animation.Animate?language=Basic&location=document``),
reads the cells back and prints one JSON object on stdout.  soffice is always
stopped at the end: through UNO, then by killing its process group.
"""

from __future__ import annotations

import json
import sys
import time

from uno_office import load, office


def data(sheet, ref):
    return [list(row) for row in sheet.getCellRangeByName(ref).getDataArray()]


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


def main(path, macro_url, profile):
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

        spring = doc.Sheets.getByName("MassSpring")
        state = doc.Sheets.getByName("TimeState")
        result["MassSpring!B13:D513"] = data(spring, "B13:D513")
        result["MassSpring!F13:F513"] = data(spring, "F13:F513")
        result["MassSpring!H13:I513"] = data(spring, "H13:I513")
        result["MassSpring!C9"] = spring.getCellRangeByName("C9").getValue()
        result["MassSpring!F9"] = spring.getCellRangeByName("F9").getValue()
        result["TimeState!A13:C513"] = data(state, "A13:C513")
        result["TimeState!E13:G513"] = data(state, "E13:G513")
        doc.close(True)
    print(json.dumps(result))


if __name__ == "__main__":
    main(*sys.argv[1:4])
