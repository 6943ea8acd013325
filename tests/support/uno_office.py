"""A headless LibreOffice for the UNO helper scripts (run with the Python that has `uno`,
Debian's /usr/bin/python3): start soffice with a private profile and pipe, connect, and always
stop it, through UNO and then by killing its process group, also on SIGTERM or at the deadline.

    with office(profile_dir) as (desktop, started_s):
        doc = load(desktop, "book.xlsm", macros=True)
"""
from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from contextlib import contextmanager

import uno  # noqa: F401  (needed before the com.sun.star imports)
from com.sun.star.beans import PropertyValue
from com.sun.star.connection import NoConnectException

DEADLINE_S = 240  # the whole session, start to stop


def prop(name, value):
    p = PropertyValue()
    p.Name = name
    p.Value = value
    return p


@contextmanager
def office(profile: str, deadline_s: int = DEADLINE_S):
    """(Desktop, seconds soffice took to accept a connection) of a fresh headless soffice."""
    pipe = f"xlbuild_uno_{os.getpid()}"
    proc = subprocess.Popen(
        ["soffice", "--headless", "--invisible", "--norestore", "--nologo", "--nodefault",
         "--nolockcheck", "-env:UserInstallation=" + uno.systemPathToFileUrl(os.path.abspath(profile)),
         f"--accept=pipe,name={pipe};urp;StarOffice.ComponentContext"],
        stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
        process_group=0)
    desktop = None

    def stop():
        try:
            if desktop is not None:
                desktop.terminate()
        except Exception:  # the bridge drops as soffice exits
            pass
        try:
            proc.wait(timeout=15)
        except subprocess.TimeoutExpired:
            pass
        try:
            os.killpg(proc.pid, signal.SIGKILL)  # the group soffice leads: all its processes
        except (ProcessLookupError, PermissionError):
            pass
        proc.wait()

    def on_signal(signum, _frame):
        stop()
        sys.exit(128 + signum)

    signal.signal(signal.SIGTERM, on_signal)
    signal.signal(signal.SIGALRM, on_signal)
    signal.alarm(deadline_s)
    try:
        local = uno.getComponentContext()
        resolver = local.ServiceManager.createInstanceWithContext(
            "com.sun.star.bridge.UnoUrlResolver", local)
        t0 = time.monotonic()
        while True:
            try:
                ctx = resolver.resolve(f"uno:pipe,name={pipe};urp;StarOffice.ComponentContext")
                break
            except NoConnectException:
                if proc.poll() is not None or time.monotonic() - t0 > 120:
                    raise RuntimeError("soffice did not accept a connection") from None
                time.sleep(0.25)
        started = round(time.monotonic() - t0, 2)
        desktop = ctx.ServiceManager.createInstanceWithContext("com.sun.star.frame.Desktop", ctx)
        yield desktop, started
    finally:
        signal.alarm(0)
        stop()


def load(desktop, path: str, macros: bool = False):
    """Open a workbook hidden; with `macros` allowed to run them (MacroExecutionMode 4: always,
    no question), otherwise never (0)."""
    props = [prop("Hidden", True), prop("ReadOnly", False),
             prop("MacroExecutionMode", 4 if macros else 0)]
    doc = desktop.loadComponentFromURL(uno.systemPathToFileUrl(os.path.abspath(path)), "_blank",
                                       0, tuple(props))
    if doc is None:
        raise RuntimeError(f"LibreOffice could not load {path}")
    return doc


ERROR_NAMES = {503: "#NUM!", 532: "#DIV/0!", 519: "#VALUE!", 524: "#REF!", 525: "#NAME?",
               521: "#NULL!", 32767: "#N/A"}
"""LibreOffice's error codes (FormulaError) that LibreOffice itself shows with Excel's names."""


def error_name(code):
    """Excel's name of a LibreOffice error code, or LibreOffice's own Err:<code>."""
    return ERROR_NAMES.get(code, f"Err:{code}")


def cell_value(cell, named_errors: bool = True):
    """One cell's value through UNO: a float, a str, None (empty) or {"error": …}, the error
    by its name ("#N/A") or, with named_errors=False, LibreOffice's code (32767)."""
    if cell.getError():
        return {"error": error_name(cell.getError()) if named_errors else cell.getError()}
    kind = cell.Type.value
    if kind == "EMPTY":
        return None
    if kind == "TEXT" or (kind == "FORMULA" and cell.FormulaResultType2 == 2):  # TEXT
        return cell.getString()
    return cell.getValue()
