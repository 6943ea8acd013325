"""Recalculate many workbooks in LibreOffice and Gnumeric at once and read every value exactly:
the reader for parameter sweeps, where one soffice per file (tests/support/spreadsheets.py) costs too much.

- :func:`libreoffice_batch` -- one soffice session (tests/support/uno_batch.py under the UNO Python) opens
  each file hidden, macros never run, optionally sets input cells, recalculates everything and
  reads each sheet with getDataArray: full double precision (the CSV path of
  spreadsheets.libreoffice_values has 15 digits), errors with Excel's names.
- :func:`gnumeric_batch` -- ``ssconvert --recalc`` per file (spreadsheets.gnumeric_values, whose
  21-digit output reads as the nearest double), ``jobs`` at a time.

Both return, per entry, sheet name -> rows of the same shape as tests/support/spreadsheets.py (rows from
A1, padded to a rectangle, ``None`` for empty, :class:`spreadsheets.CellError` for errors).  In
LibreOffice's rows booleans and dates are numbers (1.0, a serial day), as it holds them.  A file
that does not load fails the call, or with ``strict=False`` gives a :class:`LoadFailure` in its
place.

Measured on this 2-core machine (LibreOffice 7.4.7, Gnumeric 1.12.55) with 20 workbooks as
``xlbuild`` writes them (two sheets, 513x20 and 513x26 cells, ~6100 formulas, ~3000 #N/A):

- LibreOffice: soffice starts in ~1.3 s, then ~0.5 s per file warm (0.35-0.77 s: load ~0.25 s,
  calculateAll ~0.02 s, reading ~0.2 s); 20 files in 12-13 s, so ~100 files in about a minute.
  Another ``inputs`` entry on the file just loaded costs ~0.28 s.  (The CSV path,
  spreadsheets.libreoffice_values, costs ~1.8 s per file: a soffice start each.)
- Gnumeric: ~0.6 s per file one at a time; 20 files with ``jobs=2`` in 9-10 s.

See LAST_BATCH for the figures of the last LibreOffice call.
"""
from __future__ import annotations

import json
import tempfile
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import spreadsheets as ss
from spreadsheets import CellError, Rows, SpreadsheetProgramError

HELPER = Path(__file__).resolve().parent / "uno_batch.py"

LAST_BATCH: dict = {}
"""The last libreoffice_batch call's figures: start_s, total_s, and per entry its seconds and
soffice_pids (the processes running with the call's profile when that file was read)."""


class LoadFailure(str):
    """An entry's file could not be opened (the program's message), in place of its sheets."""

    def __repr__(self) -> str:
        return f"LoadFailure({str(self)!r})"


def libreoffice_batch(entries, *, timeout: float | None = None,
                      strict: bool = True) -> list[dict[str, Rows]]:
    """Per entry (a path, or ``{"path": P, "inputs": {"Sheet1!C4": 5.1}}``), sheet -> rows as
    LibreOffice recalculates them, all in one soffice session."""
    ss.require_programs("soffice")
    python = ss.uno_python()
    files = [_entry(e) for e in entries]
    for f in files:
        if not Path(f["path"]).is_file():
            raise FileNotFoundError(f["path"])
    timeout = timeout if timeout is not None else 120 + 5 * len(files)
    with tempfile.TemporaryDirectory(dir=ss._session_dir()) as tmp:
        work = Path(tmp)
        profile = work / "profile"
        (profile / "user").mkdir(parents=True)  # load as stored: calculateAll does it once
        (profile / "user" / "registrymodifications.xcu").write_text(ss._registry(False),
                                                                     encoding="utf-8")
        job, out = work / "job.json", work / "out.json"
        job.write_text(json.dumps({"profile": str(profile), "files": files, "out": str(out),
                                   "deadline_s": max(int(timeout) - 15, 30)}), encoding="utf-8")
        try:
            code, stdout, stderr = ss.run_in_group([python, str(HELPER), str(job)], timeout,
                                                   env=ss._environment())
        finally:
            left = ss.processes_mentioning(profile.as_uri(), kill=True)
        if code != 0 or not out.is_file():
            raise SpreadsheetProgramError(f"uno_batch.py failed (exit {code}): "
                                          f"{stderr[-3000:]}{stdout[-1000:]}")
        if left:
            raise SpreadsheetProgramError(f"soffice processes were left running: {left}")
        output = json.loads(out.read_text(encoding="utf-8"))
    LAST_BATCH.clear()
    LAST_BATCH.update({k: v for k, v in output.items() if k != "results"})
    LAST_BATCH["entries"] = [{k: v for k, v in r.items() if k != "sheets"}
                             for r in output["results"]]
    results = []
    for f, r in zip(files, output["results"]):
        if "exception" in r:
            raise SpreadsheetProgramError(f"LibreOffice failed on {f}:\n{r['exception']}")
        if "load_error" in r:
            results.append(LoadFailure(f"{f['path']}: {r['load_error']}"))
        else:
            results.append({name: ss._trim([[_value(v) for v in row] for row in rows])
                            for name, rows in r["sheets"].items()})
    return _checked(results, strict)


def gnumeric_batch(paths, *, jobs: int = 2, strict: bool = True) -> list[dict[str, Rows]]:
    """Per path, sheet -> rows as Gnumeric recalculates them, ``jobs`` ssconverts at a time."""
    ss.require_programs("ssconvert")

    def one(path):
        try:
            return ss.gnumeric_values(path)
        except SpreadsheetProgramError as exc:
            return LoadFailure(f"{path}: {exc}")

    with ThreadPoolExecutor(max_workers=jobs) as pool:
        return _checked(list(pool.map(one, paths)), strict)


def _entry(e) -> dict:
    if isinstance(e, dict):
        return {"path": str(Path(e["path"]).resolve()), "inputs": dict(e.get("inputs") or {})}
    return {"path": str(Path(e).resolve()), "inputs": {}}


def _value(v):
    """One cell of uno_batch.py's JSON as a Python value."""
    return CellError(v["error"]) if isinstance(v, dict) else v


def _checked(results: list, strict: bool) -> list:
    failed = [r for r in results if isinstance(r, LoadFailure)]
    if strict and failed:
        raise SpreadsheetProgramError(f"{len(failed)} of {len(results)} files did not load:\n"
                                      + "\n".join(failed))
    return results
