"""Open a workbook in the real spreadsheet programs (LibreOffice, Gnumeric) and read what they show.

Tests import this module (``from spreadsheets import libreoffice_values``) to check a generated
.xlsx/.xlsm against the programs students use, not only against Python readers:

- :func:`libreoffice_values` -- every sheet's values as LibreOffice shows them, either as stored
  (its default: an .xlsx is *not* recalculated on load) or recalculated on load;
- :func:`gnumeric_values` -- the same, computed by Gnumeric's ``ssconvert --recalc``;
- :func:`render_png` -- the printed pages as PNGs, plus pixel counters for chart tests;
- :func:`require_programs` -- the programs, or a clear error naming the Debian package to
  install.  Nothing here skips a test: a missing program is a failure;
- :func:`uno_python` -- the Python that has ``uno``, for the UNO helpers (tests/support/uno_*.py):
  xlbuild's own lookup (xlbuild.grading.office), the one the checker runs its worker under, not
  a copy of it; named here too for the harness modules that import it from this one.

A cell value is ``None`` (empty), ``float`` (number), ``bool``, ``str`` (text, and in LibreOffice
dates and times, which its CSV writes as text) or :class:`CellError` (an error such as ``"#N/A"``,
a ``str`` subclass, so ``value == "#N/A"`` works).  Rows run from A1 to the last non-empty row
and column, padded with ``None`` to a rectangle; an empty sheet gives ``[]``.

This harness is the reference the product is checked against (``xlbuild check`` reads
LibreOffice's results too, through xlbuild.grading.office), so it reads the programs' results
with its own code: its :class:`CellError` is its own, not the checker's, and shares nothing with
what it checks.  Which Python has ``uno`` is no result to check, so that lookup is xlbuild's.

The programs' output on stdout/stderr is checked line by line: anything not on the documented
allow-lists below fails the call with :class:`SpreadsheetProgramError`; :data:`LAST_RUN` keeps
the last run of each program for inspection.
"""
from __future__ import annotations

import atexit
import fcntl
import functools
import os
import posixpath
import re
import shutil
import signal
import struct
import subprocess
import tempfile
import threading
import time
import xml.etree.ElementTree as ET
import zipfile
import zlib
from dataclasses import dataclass
from pathlib import Path
from urllib.parse import unquote

from xlbuild.grading.office import uno_python  # noqa: F401  (see the module's docstring)

REPO = Path(__file__).resolve().parents[2]
RENDER_DIR = REPO / "build" / "renders"
"""Rendered pages are written here (kept after the run, for a human to look at)."""
RENDER_DIR.mkdir(parents=True, exist_ok=True)

SOFFICE_TIMEOUT = 180.0
"""Seconds one soffice conversion may take (measured: ~1.0 s warm, ~1.3 s with a new profile)."""
SSCONVERT_TIMEOUT = 120.0
"""Seconds one ssconvert conversion may take."""

# LibreOffice's CSV filter options, token by token (its "Filter Options" for "Text - txt - csv"):
#  1 44     field separator ','          2 34    text delimiter '"'       3 UTF8  character set
#  4 1      first line (import only)     5 ''    column formats (import)  6 0     language: default
#  7 true   quote all text cells: a quoted field is text (or an error, told by its spelling),
#           an unquoted one a number, boolean or date.  The design notes' string has 'false'
#           here; 'true' tells the text "1" from the number 1, and "" from an empty cell.
#  8 true   detect special numbers (import only)
#  9 false  save cell contents as shown: false writes the value, not the formatted text
#           ('true' writes 0.33 for 1/3 in a "0.00" cell)
# 10 false  export formulas instead of values   11 false  remove spaces (import only)
# 12 -1     export every sheet, each to <stem>-<sheet name>.csv
LO_CSV_FILTER = "Text - txt - csv (StarCalc):44,34,UTF8,1,,0,true,true,false,false,false,-1"

# LibreOffice writes 15 significant digits (its xlsx export too): over 3000 random numbers in
# 1e-30..1e30 the largest relative error was 4.9e-15.  For 1e-15 <= |x| < 1e-5 it writes plain
# decimals with at most 20 places (7.26e-13 -> 0.00000000000072624958, 8 digits), so compare
# with abs(got - want) <= LO_CSV_RELATIVE_PRECISION * abs(want) + LO_CSV_ABSOLUTE_PRECISION.
LO_CSV_RELATIVE_PRECISION = 5e-15
"""Relative error of a number in LibreOffice's CSV: 15 significant digits."""
LO_CSV_ABSOLUTE_PRECISION = 6e-21
"""Absolute error of its plain decimals for tiny numbers: 20 places (5e-21, plus rounding)."""

GNUMERIC_RELATIVE_PRECISION = 2.0**-53
"""Gnumeric writes its (long double) results with 21 digits: we read the nearest double."""

ERROR_RE = re.compile(r"#NULL!|#DIV/0!|#VALUE!|#REF!|#NAME\?|#NUM!|#N/A|#SPILL!|#CALC!|Err:\d{3}")
"""Error values as the programs write them; LibreOffice's own codes read ``Err:502`` etc."""

# Known harmless output, one regular expression per entry, each matching whole lines (an entry
# may span several).  Any other non-blank line on stdout or stderr fails the run.
SOFFICE_NOISE = {
    # The launcher looks for a Java runtime for Java-based extensions; none is installed, and
    # loading a workbook and the CSV and PDF export filters do not use Java.
    "javaldx": r"Warning: failed to launch javaldx - java may not function correctly",
    # Progress reports of --convert-to (stdout), one per input file and one per sheet written.
    "convert": r"convert .+ using filter : .+",
    "writing sheet": r"Writing sheet .+ -> .+",
}
SSCONVERT_NOISE = {
    # Gnumeric's VML reader skips VML elements it has no model for, inside <v:shape>: the
    # font of a button's caption, a button's macro name (x:FmlaMacro), the caption's alignment.
    # Only the look of a drawn shape is lost; no cell value depends on it.
    "vml element":
        r"Unexpected element '[^']+' in state : \n\t\{catch all\)\} -> shape(?: -> [^\n]+)?",
    # The VML shape that draws a cell comment (x:ClientData ObjectType="Note"): Gnumeric reads
    # the comment from the comments part instead, and keeps it.
    "vml note": r"Unhandled object of type Note",
}

_RE_CELL = re.compile(r"([A-Z]+)([0-9]+)")
_NS_MAIN = "{http://schemas.openxmlformats.org/spreadsheetml/2006/main}"
_NS_REL = "{http://schemas.openxmlformats.org/officeDocument/2006/relationships}"
_NS_PKG_REL = "{http://schemas.openxmlformats.org/package/2006/relationships}"

Rows = list[list]


class CellError(str):
    """An error value (``#DIV/0!``, ``#N/A``, LibreOffice's ``Err:502`` ...), distinct from text,
    as this harness reads it; the reference's own, apart from the checker's (module docstring)."""

    def __repr__(self) -> str:
        return f"CellError({str(self)!r})"


class SpreadsheetProgramError(RuntimeError):
    """A spreadsheet program failed, timed out, complained, or wrote no output."""

    def __init__(self, message: str, run: ProgramRun | None = None):
        if run is not None:
            message += (f"\n  command: {' '.join(run.command)}\n  exit status: {run.returncode}"
                        f"\n  stdout: {run.stdout.strip()!r}\n  stderr: {run.stderr.strip()!r}")
        super().__init__(message)
        self.run = run


@dataclass(frozen=True)
class ProgramRun:
    """One run of soffice, ssconvert or pdftoppm: command, exit status, output, seconds taken."""

    command: tuple[str, ...]
    returncode: int
    stdout: str
    stderr: str
    seconds: float


LAST_RUN: dict[str, ProgramRun] = {}
"""The last run of each program ("soffice", "ssconvert", "pdftoppm"), for tests to inspect."""

_PACKAGES = {"soffice": "libreoffice-calc-nogui (or libreoffice-calc)", "ssconvert": "gnumeric",
             "pdftoppm": "poppler-utils"}


def require_programs(*names: str) -> None:
    """Raise (never skip) naming the Debian package if soffice, ssconvert or pdftoppm is missing."""
    missing = [f"{n} (apt-get install {_PACKAGES[n]})" for n in names or _PACKAGES
               if shutil.which(n) is None]
    if missing:
        raise RuntimeError("spreadsheet tests need these programs on PATH: " + "; ".join(missing))


def run_in_group(cmd: list[str], timeout: float, **kw) -> tuple[int, str, str]:
    """Run `cmd` in its own process group: (exit status, stdout, stderr). On timeout SIGTERM it
    (the UNO helpers stop their soffice on it), then SIGKILL the whole group, and raise."""
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            start_new_session=True, **kw)
    try:
        out, err = proc.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        proc.terminate()
        try:
            proc.wait(timeout=30)
        except subprocess.TimeoutExpired:
            pass
        try:
            os.killpg(proc.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
        proc.communicate()
        raise SpreadsheetProgramError(
            f"timed out after {timeout} s: {' '.join(map(str, cmd[:3]))}") from None
    return proc.returncode, out.decode(errors="replace"), err.decode(errors="replace")


def processes_mentioning(text: str, kill: bool = False) -> list[int]:
    """The pids of the processes whose command line holds `text` (a private profile's path),
    SIGKILLed first with `kill`: what a UNO helper may have left running."""
    found = []
    for pid in os.listdir("/proc"):
        if pid.isdigit():
            try:
                with open(f"/proc/{pid}/cmdline", "rb") as f:
                    if text.encode() in f.read():
                        if kill:
                            os.kill(int(pid), signal.SIGKILL)
                        found.append(int(pid))
            except (OSError, ProcessLookupError):
                pass
    return found


# -- running the programs --------------------------------------------------------------------

def _environment() -> dict[str, str]:
    """The programs' environment: English messages and number formats, no desktop services."""
    env = dict(os.environ, LC_ALL="C.UTF-8", LANG="C.UTF-8", SAL_USE_VCLPLUGIN="svp",
               GSETTINGS_BACKEND="memory")
    env.pop("LANGUAGE", None)
    return env


def _run(program: str, args: list[str], timeout: float, noise: dict[str, str]) -> ProgramRun:
    """Run a program in its own process group; raise on timeout, exit status or unknown output."""
    require_programs(program)
    command = (shutil.which(program), *args)
    start = time.monotonic()
    proc = subprocess.Popen(command, stdin=subprocess.DEVNULL, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, env=_environment(), start_new_session=True,
                            text=True, errors="replace")
    try:
        out, err = proc.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)  # the group we started: the launcher and its child
        out, err = proc.communicate()
        run = ProgramRun(command, proc.returncode, out, err, time.monotonic() - start)
        LAST_RUN[program] = run
        raise SpreadsheetProgramError(f"{program} timed out after {timeout:g} s", run) from None
    run = ProgramRun(command, proc.returncode, out, err, time.monotonic() - start)
    LAST_RUN[program] = run
    if proc.returncode != 0:
        raise SpreadsheetProgramError(f"{program} failed", run)
    unknown = unexpected_output(out + "\n" + err, noise)
    if unknown:
        raise SpreadsheetProgramError(f"{program} printed something unexpected: {unknown!r} "
                                      "(if it is harmless, allow-list it in tests/support/spreadsheets.py)",
                                      run)
    return run


def unexpected_output(text: str, noise: dict[str, str]) -> list[str]:
    """The non-blank lines of ``text`` that no allow-list entry of ``noise`` accounts for."""
    for pattern in noise.values():
        text = re.sub(rf"(?m)^(?:{pattern})$", "", text)
    return [line for line in text.splitlines() if line.strip()]


# LibreOffice profiles: one per process and recalc mode, created on first use (a first start
# takes ~0.3 s more than a warm one) and removed at exit.  One profile must not serve two
# soffice processes at once: the second hands its job to the first over the profile's pipe and
# exits 0 with "Error: source file could not be loaded" and no output.  So each has a lock.
_SESSION: dict[str, Path] = {}
_SESSION_LOCK = threading.Lock()
_LOCKS = {True: threading.Lock(), False: threading.Lock()}
_RECALC_PATH = "/org.openoffice.Office.Calc/Formula/Load"


def _session_dir() -> Path:
    with _SESSION_LOCK:
        if "dir" not in _SESSION:
            _SESSION["dir"] = Path(tempfile.mkdtemp(prefix="xlbuild-spreadsheets-"))
            atexit.register(shutil.rmtree, _SESSION["dir"], True)
        return _SESSION["dir"]


def _registry(recalc: bool) -> str:
    """registrymodifications.xcu: OOXMLRecalcMode 0 (always recalc) or 1 (never, the default)."""
    mode = 0 if recalc else 1
    items = [(_RECALC_PATH, "OOXMLRecalcMode", mode), (_RECALC_PATH, "ODFRecalcMode", mode),
             ("/org.openoffice.Setup/L10N", "ooLocale", "en-US"),
             ("/org.openoffice.Setup/L10N", "ooSetupSystemLocale", "en-US")]
    body = "".join(f'<item oor:path="{p}"><prop oor:name="{n}" oor:op="fuse"><value>{v}</value>'
                   "</prop></item>\n" for p, n, v in items)
    return ('<?xml version="1.0" encoding="UTF-8"?>\n<oor:items xmlns:oor="http://openoffice.org/'
            '2001/registry" xmlns:xs="http://www.w3.org/2001/XMLSchema" xmlns:xsi="http://www.w3.'
            f'org/2001/XMLSchema-instance">\n{body}</oor:items>\n')


def _recalc_mode(xcu: Path) -> str | None:
    """The OOXMLRecalcMode value a profile's registrymodifications.xcu sets, if any."""
    try:
        root = ET.parse(xcu).getroot()
    except (OSError, ET.ParseError):
        return None
    oor = "{http://openoffice.org/2001/registry}"
    for item in root.iter("item"):
        if item.get(oor + "path") == _RECALC_PATH:
            for prop in item.iter("prop"):
                if prop.get(oor + "name") == "OOXMLRecalcMode":
                    return prop.findtext("value")
    return None


def _profile(recalc: bool) -> Path:
    """This process's LibreOffice profile for the mode, (re)written if its setting is missing."""
    profile = _session_dir() / ("lo-recalc" if recalc else "lo-as-stored")
    xcu = profile / "user" / "registrymodifications.xcu"
    if _recalc_mode(xcu) != str(0 if recalc else 1):
        shutil.rmtree(profile, ignore_errors=True)
        xcu.parent.mkdir(parents=True)
        xcu.write_text(_registry(recalc), encoding="utf-8")
    return profile


def _soffice(src: Path, outdir: Path, convert_to: str, recalc: bool) -> ProgramRun:
    """``soffice --convert-to`` with the mode's private profile, one conversion at a time."""
    with _LOCKS[recalc]:
        profile = _profile(recalc)
        with open(profile / "lock", "w") as lock:
            fcntl.flock(lock, fcntl.LOCK_EX)  # also against another process given this profile
            try:
                return _run("soffice", [f"-env:UserInstallation={profile.as_uri()}", "--headless",
                                        "--norestore", "--nologo", "--nodefault",
                                        "--convert-to", convert_to, "--outdir", str(outdir),
                                        str(src)], SOFFICE_TIMEOUT, SOFFICE_NOISE)
            except SpreadsheetProgramError as exc:
                if "timed out" in str(exc):  # a killed soffice may leave a broken profile
                    shutil.rmtree(profile, ignore_errors=True)
                raise


def _private_copy(path: Path | str, workdir: Path) -> Path:
    """A copy named book.<suffix>: no lock files beside the original, no odd names in output."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(path)
    copy = workdir / ("book" + path.suffix.lower())
    shutil.copyfile(path, copy)
    return copy


# -- LibreOffice -----------------------------------------------------------------------------

def libreoffice_values(path: Path | str, *, recalc: bool) -> dict[str, Rows]:
    """Sheet name -> rows of values as LibreOffice shows them, stored or (recalc=True) recalculated.

    recalc=False is a student's view: by default LibreOffice does not recalculate an .xlsx on load.
    """
    # As stored, LibreOffice ignores XlsxWriter's fullCalcOnLoad="1" but does recompute the cells
    # whose stored value is an error: a stale error cannot be seen this way.
    names = sheet_names(path)
    with tempfile.TemporaryDirectory(dir=_session_dir()) as tmp:
        work = Path(tmp)
        src = _private_copy(path, work)
        out = work / "out"
        _soffice(src, out, "csv:" + LO_CSV_FILTER, recalc)
        files = {out / f"{src.stem}-{name}.csv": name for name in names}
        written = set(out.glob("*.csv")) if out.is_dir() else set()
        if written != set(files):
            raise SpreadsheetProgramError(
                f"soffice wrote {sorted(p.name for p in written)}, expected one CSV per sheet "
                f"{sorted(p.name for p in files)}", LAST_RUN.get("soffice"))
        return {name: _trim([[_lo_value(text, quoted) for text, quoted in row]
                             for row in split_csv(file.read_text(encoding="utf-8"))])
                for file, name in files.items()}


def _lo_value(text: str, quoted: bool):
    """One field of LibreOffice's CSV (text cells quoted) as a Python value."""
    if ERROR_RE.fullmatch(text):  # errors are written like text, quoted
        return CellError(text)
    if quoted:
        return text
    if text == "":
        return None
    if text in ("TRUE", "FALSE"):
        return text == "TRUE"
    try:
        return float(text)
    except ValueError:
        pass
    if text.endswith("%"):  # a percent-formatted cell keeps its % sign even unformatted
        try:
            return float(text[:-1]) / 100
        except ValueError:
            pass
    return text  # a date or time, written as formatted


_CSV_FIELD = re.compile(r'"((?:[^"]|"")*)"|([^,\r\n]*)')


def split_csv(text: str) -> list[list[tuple[str, bool]]]:
    """Rows of (field, was_quoted) of a comma-separated text; the csv module forgets the quoting."""
    rows: list[list[tuple[str, bool]]] = []
    row: list[tuple[str, bool]] = []
    pos = 0
    while pos < len(text):
        m = _CSV_FIELD.match(text, pos)
        quoted = m.group(1) is not None
        row.append((m.group(1).replace('""', '"') if quoted else m.group(2), quoted))
        pos = m.end()
        if pos == len(text):
            break
        if text[pos] == ",":
            pos += 1
            if pos == len(text):
                row.append(("", False))
        elif text[pos] in "\r\n":
            pos += 2 if text.startswith("\r\n", pos) else 1
            rows.append(row)
            row = []
        else:
            raise ValueError(f"malformed CSV at offset {pos}: {text[pos:pos + 20]!r}")
    if row:
        rows.append(row)
    return rows


# -- Gnumeric --------------------------------------------------------------------------------

def gnumeric_values(path: Path | str, *, recalc: bool = True) -> dict[str, Rows]:
    """Sheet name -> rows of values as Gnumeric computes them (``ssconvert --recalc``)."""
    # ssconvert converts to .xlsx, read back here: its CSV export starts at the first non-empty
    # row and column (B2 alone comes out as A1), which loses the addresses.
    with tempfile.TemporaryDirectory(dir=_session_dir()) as tmp:
        work = Path(tmp)
        src = _private_copy(path, work)
        out = work / "gnumeric.xlsx"
        _run("ssconvert", ["-I", "Gnumeric_Excel:xlsx", "-T", "Gnumeric_Excel:xlsx2",
                           *(["--recalc"] if recalc else []), str(src), str(out)],
             SSCONVERT_TIMEOUT, SSCONVERT_NOISE)
        if not out.is_file():
            raise SpreadsheetProgramError("ssconvert wrote no file", LAST_RUN["ssconvert"])
        return stored_values(out)


def sheet_names(path: Path | str) -> list[str]:
    """The workbook's sheet names, in tab order, from its workbook part."""
    try:
        with zipfile.ZipFile(path) as z:
            workbook = _workbook_part(z)
            return [s.get("name") for s in ET.fromstring(z.read(workbook)).iter(_NS_MAIN + "sheet")]
    except (zipfile.BadZipFile, KeyError, ET.ParseError) as exc:
        raise ValueError(f"{path}: not a readable workbook package ({exc})") from exc


def stored_values(path: Path | str) -> dict[str, Rows]:
    """Sheet name -> rows of the values stored in an .xlsx (what a file previewer shows)."""
    with zipfile.ZipFile(path) as z:
        workbook = _workbook_part(z)
        targets = _relationships(z, workbook)
        shared = []
        for rel_type, target in targets.values():
            if rel_type.endswith("/sharedStrings"):
                shared = [_text(si) for si in ET.fromstring(z.read(target)).iter(_NS_MAIN + "si")]
        result = {}
        for sheet in ET.fromstring(z.read(workbook)).iter(_NS_MAIN + "sheet"):
            part = targets[sheet.get(_NS_REL + "id")][1]
            result[sheet.get("name")] = _sheet_rows(ET.fromstring(z.read(part)), shared)
        return result


def _workbook_part(z: zipfile.ZipFile) -> str:
    for rel_type, target in _relationships(z, "").values():
        if rel_type.endswith("/officeDocument"):  # transitional or strict namespace
            return target
    raise ValueError("the package has no officeDocument relationship")


def _relationships(z: zipfile.ZipFile, part: str) -> dict[str, tuple[str, str]]:
    """Id -> (type, target part name) of a part's internal relationships ('' is the package)."""
    folder, name = posixpath.split(part)
    try:
        root = ET.fromstring(z.read(posixpath.join(folder, "_rels", name + ".rels")))
    except KeyError:
        return {}
    rels = {}
    for rel in root.iter(_NS_PKG_REL + "Relationship"):
        if rel.get("TargetMode") != "External":
            target = unquote(rel.get("Target"))
            target = target[1:] if target.startswith("/") else posixpath.normpath(
                posixpath.join(folder, target))
            rels[rel.get("Id")] = (rel.get("Type"), target)
    return rels


def _text(element) -> str:
    """The text of a shared or inline string: its <t>, or its runs' <t>s; phonetic runs left out."""
    parts = []
    for child in element:
        if child.tag == _NS_MAIN + "t":
            parts.append(child.text or "")
        elif child.tag == _NS_MAIN + "r":
            parts.append(child.findtext(_NS_MAIN + "t") or "")
    return "".join(parts)


def _sheet_rows(sheet, shared: list[str]) -> Rows:
    cells: dict[tuple[int, int], object] = {}
    row_no = -1
    for row in sheet.iter(_NS_MAIN + "row"):
        row_no = int(row.get("r")) - 1 if row.get("r") else row_no + 1
        col_no = -1
        for c in row.iter(_NS_MAIN + "c"):
            col_no = parse_ref(c.get("r"))[1] if c.get("r") else col_no + 1
            cells[row_no, col_no] = _cell_value(c, shared)
    if not cells:
        return []
    rows = [[None] * (max(c for _, c in cells) + 1) for _ in range(max(r for r, _ in cells) + 1)]
    for (r, c), value in cells.items():
        rows[r][c] = value
    return _trim(rows)


def _cell_value(c, shared: list[str]):
    """One <c> element's value; a number cell with an empty <v> (XlsxWriter's "") is empty."""
    kind, v = c.get("t", "n"), c.findtext(_NS_MAIN + "v")
    if kind == "inlineStr":
        return _text(c.find(_NS_MAIN + "is"))
    if kind == "str":
        return v or ""
    if not v:
        return None
    if kind == "s":
        return shared[int(v)]
    if kind == "b":
        return v.strip() == "1"
    if kind == "e":
        return CellError(v)
    return v if kind == "d" else float(v)


# -- cells -----------------------------------------------------------------------------------

def parse_ref(ref: str) -> tuple[int, int]:
    """(row, column), 0-based, of an A1-style reference such as "C13" (``$`` signs allowed)."""
    m = _RE_CELL.fullmatch(ref.replace("$", "").upper())
    if not m:
        raise ValueError(f"not a cell reference: {ref!r}")
    col = 0
    for ch in m.group(1):
        col = col * 26 + ord(ch) - 64
    return int(m.group(2)) - 1, col - 1


def cell(rows: Rows, ref: str):
    """The value at ``ref`` ("C13") in one sheet's rows; None beyond the used area."""
    r, c = parse_ref(ref)
    return rows[r][c] if r < len(rows) and c < len(rows[r]) else None


def _trim(rows: Rows) -> Rows:
    """Rows padded to a rectangle, without trailing empty rows and columns."""
    rows = [list(r) for r in rows]
    while rows and all(v is None for v in rows[-1]):
        rows.pop()
    width = max((max((i + 1 for i, v in enumerate(r) if v is not None), default=0) for r in rows),
                default=0)
    return [r[:width] + [None] * (width - len(r)) for r in rows]


# -- pictures --------------------------------------------------------------------------------

def render_png(path: Path | str, outdir: Path | str, *, recalc: bool = False,
               dpi: int = 80) -> list[Path]:
    """Print the workbook with LibreOffice to PDF, rasterise it at `dpi`; the page PNGs in order.

    Writes ``<stem>.pdf`` and ``<stem>-<page>.png`` to ``outdir``, replacing that stem's old pages.
    """
    path, outdir = Path(path), Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    stem = path.stem
    for old in outdir.glob(f"{glob_escape(stem)}-*.png"):
        if re.fullmatch(re.escape(stem) + r"-\d+\.png", old.name):
            old.unlink()
    with tempfile.TemporaryDirectory(dir=_session_dir()) as tmp:
        work = Path(tmp)
        src = _private_copy(path, work)
        _soffice(src, work, "pdf", recalc)
        pdf = work / (src.stem + ".pdf")
        if not pdf.is_file():
            raise SpreadsheetProgramError("soffice wrote no PDF", LAST_RUN.get("soffice"))
        shutil.copyfile(pdf, outdir / f"{stem}.pdf")
    _run("pdftoppm", ["-png", "-r", str(dpi), str(outdir / f"{stem}.pdf"), str(outdir / stem)],
         SOFFICE_TIMEOUT, {})
    pages = sorted((p for p in outdir.glob(f"{glob_escape(stem)}-*.png")
                    if re.fullmatch(re.escape(stem) + r"-\d+\.png", p.name)),
                   key=lambda p: int(p.stem.rsplit("-", 1)[1]))
    if not pages:
        raise SpreadsheetProgramError(f"pdftoppm made no page of {path}", LAST_RUN["pdftoppm"])
    return pages


def glob_escape(text: str) -> str:
    """``text`` with glob's special characters bracketed, to match it literally."""
    return re.sub(r"([*?\[])", r"[\1]", text)


def count_non_white(png: Path | str, tol: int = 0) -> int:
    """Number of pixels with some channel darker than 255 - tol."""
    pixels = read_png(png)
    return int((pixels < 255 - tol).any(axis=2).sum())


def is_blank(png: Path | str) -> bool:
    """True if every pixel of the picture is white."""
    return count_non_white(png) == 0


def count_colour_pixels(png: Path | str, rgb: tuple[int, int, int] | str, tol: int = 40) -> int:
    """Number of pixels within ``tol`` (per channel) of ``rgb`` ((r, g, b) or "#RRGGBB")."""
    import numpy as np

    if isinstance(rgb, str):
        rgb = tuple(bytes.fromhex(rgb.lstrip("#")))
    diff = np.abs(read_png(png).astype(np.int16) - np.array(rgb, dtype=np.int16))
    return int((diff <= tol).all(axis=2).sum())


def read_png(png: Path | str):
    """The picture as a (height, width, 3) uint8 array, transparency put onto white.

    A small decoder (Pillow is not installed) for 8-bit non-interlaced PNGs, as pdftoppm writes.
    """
    st = os.stat(png)
    return _read_png(str(png), st.st_mtime_ns, st.st_size).copy()


@functools.lru_cache(maxsize=16)
def _read_png(png: str, _mtime: int, _size: int):
    import numpy as np

    data = Path(png).read_bytes()
    if data[:8] != b"\x89PNG\r\n\x1a\n":
        raise ValueError(f"{png} is not a PNG")
    pos, idat, palette, header = 8, [], None, None
    while pos < len(data):
        length, kind = struct.unpack(">I4s", data[pos:pos + 8])
        body = data[pos + 8:pos + 8 + length]
        if kind == b"IHDR":
            header = struct.unpack(">IIBBBBB", body)
        elif kind == b"PLTE":
            palette = np.frombuffer(body, np.uint8).reshape(-1, 3)
        elif kind == b"IDAT":
            idat.append(body)
        elif kind == b"IEND":
            break
        pos += 12 + length
    width, height, depth, colour, _, _, interlace = header
    channels = {0: 1, 2: 3, 3: 1, 4: 2, 6: 4}[colour]
    if depth != 8 or interlace:
        raise ValueError(f"{png}: only 8-bit non-interlaced PNGs are supported")
    raw = zlib.decompress(b"".join(idat))
    stride = width * channels
    out = np.zeros((height, stride), np.uint8)
    prior = np.zeros(stride, np.int32)
    for y in range(height):
        kind = raw[y * (stride + 1)]
        line = np.frombuffer(raw, np.uint8, stride, y * (stride + 1) + 1).astype(np.int32)
        if kind == 2:  # Up: the only filter that vectorises, and pdftoppm's most common
            line = (line + prior) & 255
        elif kind in (1, 3, 4):
            line = _unfilter(kind, line.tolist(), prior.tolist(), channels)
        elif kind != 0:
            raise ValueError(f"{png}: bad PNG filter {kind}")
        prior = np.asarray(line, np.int32)
        out[y] = prior
    pixels = out.reshape(height, width, channels)
    if colour == 3:
        pixels = palette[pixels[..., 0]]
    elif colour in (0, 4):
        pixels = np.concatenate([pixels[..., :1]] * 3 + [pixels[..., 1:]], axis=2)
    if pixels.shape[2] == 4:  # alpha onto white
        alpha = pixels[..., 3:].astype(np.float64) / 255
        pixels = np.rint(pixels[..., :3] * alpha + 255 * (1 - alpha)).astype(np.uint8)
    return pixels


def _unfilter(kind: int, line: list[int], prior: list[int], bpp: int) -> list[int]:
    """Undo PNG filter Sub (1), Average (3) or Paeth (4) on one scan line."""
    for i, x in enumerate(line):
        a = line[i - bpp] if i >= bpp else 0
        b = prior[i]
        if kind == 1:
            line[i] = (x + a) & 255
        elif kind == 3:
            line[i] = (x + ((a + b) >> 1)) & 255
        else:
            c = prior[i - bpp] if i >= bpp else 0
            p = a + b - c
            pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
            line[i] = (x + (a if pa <= pb and pa <= pc else b if pb <= pc else c)) & 255
    return line
