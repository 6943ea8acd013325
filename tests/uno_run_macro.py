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
import os
import signal
import subprocess
import sys
import time

import uno  # noqa: F401  (python3-uno)
from com.sun.star.beans import PropertyValue
from com.sun.star.connection import NoConnectException

DEADLINE_S = 240


def prop(name, value):
    p = PropertyValue()
    p.Name = name
    p.Value = value
    return p


def data(sheet, ref):
    return [list(row) for row in sheet.getCellRangeByName(ref).getDataArray()]


def button_events(doc):
    """(sheet, control name, label, [(listener, method, type, code)])"""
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
                found.append((sheet.Name, control.Name, label, events))
    return found


def main(path, macro_url, profile):
    pipe = "xlbuild_uno_%d" % os.getpid()
    cmd = [
        "soffice", "--headless", "--invisible", "--norestore", "--nologo",
        "--nodefault", "--nolockcheck",
        "-env:UserInstallation=" + uno.systemPathToFileUrl(os.path.abspath(profile)),
        "--accept=pipe,name=%s;urp;StarOffice.ComponentContext" % pipe,
    ]
    office = subprocess.Popen(cmd, stdin=subprocess.DEVNULL,
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                              process_group=0)
    desktop = None

    def stop(*_):
        try:
            if desktop is not None:
                desktop.terminate()
        except Exception:
            pass
        try:
            office.wait(timeout=15)
        except subprocess.TimeoutExpired:
            pass
        try:
            os.killpg(office.pid, signal.SIGKILL)  # the group soffice leads
        except (ProcessLookupError, PermissionError):
            pass
        office.wait()

    def on_signal(signum, _frame):
        stop()
        sys.exit(128 + signum)

    signal.signal(signal.SIGTERM, on_signal)
    signal.signal(signal.SIGALRM, on_signal)
    signal.alarm(DEADLINE_S)
    result = {}
    try:
        local = uno.getComponentContext()
        resolver = local.ServiceManager.createInstanceWithContext(
            "com.sun.star.bridge.UnoUrlResolver", local)
        t0 = time.monotonic()
        while True:
            try:
                ctx = resolver.resolve(
                    "uno:pipe,name=%s;urp;StarOffice.ComponentContext" % pipe)
                break
            except NoConnectException:
                if office.poll() is not None or time.monotonic() - t0 > 120:
                    raise RuntimeError("soffice did not accept a connection")
                time.sleep(0.5)
        result["start_s"] = round(time.monotonic() - t0, 2)
        desktop = ctx.ServiceManager.createInstanceWithContext(
            "com.sun.star.frame.Desktop", ctx)
        doc = desktop.loadComponentFromURL(
            uno.systemPathToFileUrl(os.path.abspath(path)), "_blank", 0,
            (prop("Hidden", True), prop("MacroExecutionMode", 4),
             prop("ReadOnly", False)))
        if doc is None:
            raise RuntimeError("LibreOffice could not load the workbook")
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
    finally:
        signal.alarm(0)
        stop()
    print(json.dumps(result))


if __name__ == "__main__":
    main(*sys.argv[1:4])
