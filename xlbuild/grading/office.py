"""LibreOffice as the checker's calculator: one headless soffice serves a whole
batch of returned workbooks, through xlbuild/office_worker.py under the Python that has `uno`.

The profile is private and fresh for each batch, with macros disabled and links never updated;
each file is a private copy in a temporary folder (no lock file beside the student's file, no
odd name on a command line). A file that takes longer than the timeout has the worker and its
soffice killed (their process group) and the next file starts a fresh pair.
"""
from __future__ import annotations

import hashlib
import json
import os
import selectors
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

from ..core.address import rc
from ..core.errors import OfficeError

WORKER = Path(__file__).with_name("office_worker.py")
TIMEOUT_S = 60.0  # one file: load, two recalculations, reads (a good one takes ~1-2 s)
START_S = 90.0  # soffice's first start with a fresh profile


class CellError(str):
    """An error value as LibreOffice computed it, in Excel's spelling ('#N/A', '#NUM!')."""


class Failed(Exception):
    """A file LibreOffice could not evaluate (damaged, not a spreadsheet, timed out): its
    message is one line saying why."""


Grid = dict[str, dict[tuple[int, int], object]]  # sheet -> (row, col) zero-based -> what it holds


@dataclass
class Book:
    """A file open in LibreOffice: the formulas of the spans asked for, as the file holds them
    ('' where none), and the values of the others recalculated (float, str, CellError; '' for
    an empty cell), each by sheet and (row, col); recalculate() writes other inputs and gives
    the values again."""

    calculator: Calculator
    boxes: dict[str, list[list[int]]]  # what the values are read from (_boxes of the area)
    formulas: Grid
    values: Grid
    deadline: float
    formula_cells: dict[str, list[tuple[int, int, int, int]]]  # where the area holds formulas

    def is_formula(self, sheet: str, row: int, col: int) -> bool:
        """Whether the cell holds a formula (as the file was loaded)."""
        return any(t <= row <= b and lo <= col <= r for t, lo, b, r in self.formula_cells.get(sheet, ()))

    def recalculate(self, inputs: dict[str, float | list[list[float]]]) -> Grid:
        """The values with `inputs` written into the file's cells ({'MassSpring!C4': 5.1}, or a
        block of numbers for a range {'MassSpring!C13:C15': [[1], [2], [3]]}); what an earlier
        call wrote stays."""
        return self.send(inputs)()

    def send(self, inputs: dict[str, float | list[list[float]]]):
        """recalculate(), started: the returned callable waits for and gives the values."""
        waiting = self.calculator._send({"set": inputs}, self.deadline)
        return lambda: _grid(self.boxes, waiting()["values"])


# Security settings of the private profile: macros never run (the very high level, and
# execution disabled), links to other files or the web never updated, no recalculation on load
# (calculateAll does it once the inputs are set).
SETTINGS = [
    ("/org.openoffice.Office.Common/Security/Scripting", "MacroSecurityLevel", "int", 3),
    ("/org.openoffice.Office.Common/Security/Scripting", "DisableMacrosExecution", "boolean", "true"),
    ("/org.openoffice.Office.Common/Security/Scripting", "BlockUntrustedRefererLinks", "boolean", "true"),
    ("/org.openoffice.Office.Calc/Content/Update", "Link", "int", 1),
    ("/org.openoffice.Office.Calc/Formula/Load", "OOXMLRecalcMode", "int", 1),
    ("/org.openoffice.Office.Calc/Formula/Load", "ODFRecalcMode", "int", 1),
    ("/org.openoffice.Office.Common/Misc", "UseLocking", "boolean", "false"),
    ("/org.openoffice.Setup/L10N", "ooLocale", "string", "en-US"),
    ("/org.openoffice.Setup/L10N", "ooSetupSystemLocale", "string", "en-US"),
]


def _registry() -> str:
    items = "".join(f'<item oor:path="{path}"><prop oor:name="{name}" oor:op="fuse" oor:type="xs:{kind}">'
                    f"<value>{value}</value></prop></item>\n" for path, name, kind, value in SETTINGS)
    return ('<?xml version="1.0" encoding="UTF-8"?>\n<oor:items xmlns:oor="http://openoffice.org/2001/'
            'registry" xmlns:xs="http://www.w3.org/2001/XMLSchema" xmlns:xsi="http://www.w3.org/2001/'
            f'XMLSchema-instance">\n{items}</oor:items>\n')


def uno_python() -> str:
    """A Python that can import uno: this one, or the system's (Debian's python3-uno)."""
    for candidate in (sys.executable, "/usr/bin/python3", shutil.which("python3")):
        if candidate and os.path.exists(candidate):
            try:
                ok = subprocess.run([candidate, "-c", "import uno"], capture_output=True, timeout=30)
            except (OSError, subprocess.TimeoutExpired):
                continue
            if ok.returncode == 0:
                return candidate
    raise OfficeError("no Python with LibreOffice's uno module (Debian: apt-get install python3-uno)")


class Calculator:
    """One soffice (started on first use) for many files; a context manager that always stops it."""

    def __init__(self, timeout: float = TIMEOUT_S):
        if not shutil.which("soffice"):
            raise OfficeError("LibreOffice (soffice) is not installed (Debian: apt-get install "
                              "libreoffice-calc-nogui python3-uno)")
        self.timeout = timeout
        self.python = uno_python()
        self.folder = Path(tempfile.mkdtemp(prefix="xlbuild-check-"))
        self.proc: subprocess.Popen | None = None
        self.files = 0
        self.unanswered = 0  # commands sent whose answer is not read yet
        self.ready = False  # the worker said it is connected to its soffice

    def __enter__(self) -> Calculator:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def close(self) -> None:
        self._stop()
        shutil.rmtree(self.folder, ignore_errors=True)

    @contextmanager
    def open(self, path: Path, area: dict[str, list[str]], formulas: dict[str, list[str]],
             sha256: str | None = None):
        """The file at `path` open and recalculated, reading the values of `area` and the
        formulas of `formulas` ({sheet: ['C4', 'B13:D513']}); Failed when it cannot be, when
        it takes longer than the timeout in all, or when its bytes are no longer those the
        gate inspected (`sha256`)."""
        self.files += 1
        copy = self.folder / f"file{self.files}{path.suffix.lower()}"
        shutil.copyfile(path, copy)
        if sha256 is not None and hashlib.sha256(copy.read_bytes()).hexdigest() != sha256:
            copy.unlink()
            raise Failed("changed while being checked: not the file inspected")
        deadline = time.monotonic() + self.timeout
        try:
            self._start()
            boxes, formula_boxes = _boxes(area), _boxes(formulas)
            answer = self._command({"open": str(copy), "area": boxes, "formulas": formula_boxes}, deadline)
            yield Book(self, boxes, _grid(formula_boxes, answer["formulas"]), _grid(boxes, answer["values"]),
                       deadline, {k: [tuple(b) for b in v] for k, v in answer["formula_cells"].items()})
        finally:
            copy.unlink(missing_ok=True)

    def _command(self, command: dict, deadline: float) -> dict:
        """The worker's answer to one command; Failed (and the worker stopped) on a refusal,
        a crash or the deadline."""
        return self._send(command, deadline)()

    def _send(self, command: dict, deadline: float):
        """Send one command now; the returned callable waits for its answer (so Python's own
        work can go on while LibreOffice computes). An answer nobody waited for (an exception
        in between) is read and dropped first, so answers never shift."""
        assert self.proc and self.proc.stdin
        while self.unanswered:
            self._answer(deadline)
        try:
            self.proc.stdin.write(json.dumps(command) + "\n")
            self.proc.stdin.flush()
        except OSError:
            return lambda: self._answer(deadline, broken=True)
        self.unanswered += 1
        return lambda: self._answer(deadline)

    def _answer(self, deadline: float, broken: bool = False) -> dict:
        self.unanswered = max(0, self.unanswered - 1)
        try:
            line = None if broken else self._read(deadline - time.monotonic())
        except TimeoutError:
            self._stop()
            raise Failed(f"timed out: LibreOffice took over {self.timeout:g} s") from None
        except OSError:
            line = None
        if line is None:
            self._stop()
            raise Failed("damaged: LibreOffice stopped while reading it")
        answer = json.loads(line)
        if "refused" in answer:
            raise Failed(answer["refused"])
        if "error" in answer:
            self._stop()  # a half-open document: start afresh for the next file
            raise Failed(f"damaged: {answer['error'][:80]}")
        return answer

    def start(self) -> None:
        """Start the worker and its soffice now, without waiting for them (the first file
        waits): the caller's own work goes on meanwhile."""
        if self.proc is not None:
            return
        profile = self.folder / f"profile{self.files}"
        (profile / "user").mkdir(parents=True)
        (profile / "user" / "registrymodifications.xcu").write_text(_registry(), encoding="utf-8")
        env = {k: v for k, v in os.environ.items() if not k.startswith("PYTHON")}
        self.proc = subprocess.Popen([self.python, str(WORKER), str(profile)], stdin=subprocess.PIPE,
                                     stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True,
                                     start_new_session=True, env=env, cwd=self.folder)
        self.ready = False

    def _start(self) -> None:
        self.start()
        if self.ready:
            return
        try:
            ready = self._read(START_S)
        except TimeoutError:
            self._stop()
            raise OfficeError(f"LibreOffice did not start within {START_S:g} s") from None
        if ready is None or not json.loads(ready).get("ready"):
            self._stop()
            raise OfficeError("LibreOffice did not start")
        self.ready = True

    def _read(self, timeout: float) -> str | None:
        """The worker's next line, None if it has gone; TimeoutError after `timeout` seconds."""
        assert self.proc and self.proc.stdout
        with selectors.DefaultSelector() as sel:
            sel.register(self.proc.stdout, selectors.EVENT_READ)
            deadline = time.monotonic() + timeout
            while True:
                left = deadline - time.monotonic()
                if left <= 0:
                    raise TimeoutError
                if sel.select(left):
                    line = self.proc.stdout.readline()
                    return line or None

    def _stop(self) -> None:
        """Kill the worker's process group (the worker and its soffice) and reap it."""
        proc, self.proc, self.unanswered, self.ready = self.proc, None, 0, False
        if proc is None:
            return
        try:
            os.killpg(proc.pid, signal.SIGKILL)
        except (ProcessLookupError, PermissionError):
            pass
        for stream in (proc.stdin, proc.stdout):
            try:
                stream.close()
            except OSError:
                pass
        proc.wait()


def _boxes(area: dict[str, list[str]]) -> dict[str, list[list[int]]]:
    """Each sheet's spans as a few boxes covering them, [top, left, bottom, right] zero-based:
    two boxes merge while the union is at most twice the cells they hold (each UNO call costs
    ~2 ms, each cell read a little: a few bulk reads, not one per span nor one huge one)."""
    out = {}
    for sheet, spans in area.items():
        boxes = []  # [top, left, bottom, right, cells held]
        for span in spans:
            (r0, c0), (r1, c1) = (rc(x) for x in (span.split(":") * 2)[:2])
            boxes.append([r0, c0, r1, c1, (r1 - r0 + 1) * (c1 - c0 + 1)])
        merged = True
        while merged:
            merged = False
            for i in range(len(boxes)):
                for j in range(i + 1, len(boxes)):
                    a, b = boxes[i], boxes[j]
                    union = [min(a[0], b[0]), min(a[1], b[1]), max(a[2], b[2]), max(a[3], b[3])]
                    if (union[2] - union[0] + 1) * (union[3] - union[1] + 1) <= 2 * (a[4] + b[4]):
                        boxes[i] = [*union, a[4] + b[4]]
                        del boxes[j]
                        merged = True
                        break
                if merged:
                    break
        out[sheet] = [box[:4] for box in boxes]
    return out


def _grid(boxes: dict[str, list[list[int]]], sheets: dict[str, list]) -> Grid:
    """The worker's rows of each box, by sheet and (row, col)."""
    out: Grid = {}
    for sheet, blocks in sheets.items():
        grid = out.setdefault(sheet, {})
        for (top, left, _, _), rows in zip(boxes[sheet], blocks):
            grid.update({(top + i, left + j): CellError(v["error"]) if isinstance(v, dict) else v
                         for i, row in enumerate(rows) for j, v in enumerate(row)})
    return out
