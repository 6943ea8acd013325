"""Class sets (issue 13): one workbook per student of a roster, with the student's own
parameters, a manifest and a key.

Each student's workbook depends on (seed, config, the student's id and name, the workbook kind)
alone, so a rebuild is byte-identical and adding a student changes no other file. The set is
built on every core into a temporary folder beside DIR and moved into place only complete: a
failure half-way leaves no half set and an earlier set intact.
"""
from __future__ import annotations

import csv
import hashlib
import io
import math
import os
import re
import shutil
import signal
import tempfile
import unicodedata
from collections.abc import Callable
from concurrent.futures import FIRST_EXCEPTION, ProcessPoolExecutor, wait
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from . import model, output, texts, variants
from .address import col_name
from .layout import MASS_SPRING
from .params import ParameterError, Params, shown
from .roster import Roster, Student

MANIFEST, KEY = "manifest.csv", "key.csv"
ERRORS = ("#DIV/0!", "#NUM!", "#VALUE!", "#REF!", "#NAME?", "#NULL!")  # #N/A is a chart gap
PROPERTY_LIMIT = 255  # UTF-16 units in a document property's value (Excel's limit)


class ClassSetError(ParameterError):
    """A class set that cannot be written as asked: one line naming the option or the row."""


@dataclass(frozen=True)
class Order:
    """What the teacher asks for: the roster, the seed and config the parameters are drawn
    from, the workbook kind (the exercise's task names, or None for the finished one), and the
    workbooks' language (a roster's lang column overrides it per student)."""

    roster: Roster
    seed: int
    config: variants.Config
    tasks: tuple[str, ...] | None = None
    macros: bool = False
    lang: str = "en"


@dataclass(frozen=True)
class Variant:
    """One student's workbook: the parameters it is built with, its file name in DIR and its
    language."""

    student: Student
    params: Params
    file: str
    lang: str = "en"


@dataclass(frozen=True)
class Job:
    """What a worker process needs to build one workbook (small, so cheap to send)."""

    params: Params
    student_id: str
    name: str
    seed: int
    tasks: tuple[str, ...] | None
    macros: bool
    path: str
    lang: str = "en"


@dataclass(frozen=True)
class Written:
    """A class set in place: its folder and each variant with its file's sha256."""

    folder: Path
    variants: tuple[Variant, ...]
    sha256: tuple[str, ...]


# -- file names -------------------------------------------------------------------------------

PLAIN_ID = re.compile(r"[A-Za-z0-9][A-Za-z0-9.-]{0,39}")  # no '_': it ends the id in a file name
RESERVED = {"CON", "PRN", "AUX", "NUL", *(f"{d}{i}" for d in ("COM", "LPT") for i in range(10))}
NAME_PART = 40  # characters of the name kept in a file name


def file_name(student: Student, suffix: str) -> str:
    """'<id>_<Name>.xlsx' with only ASCII letters, digits, '.', '-', '_' and '+': an id that is
    not already such a word (a slash, a space, a Windows device name such as CON, too long)
    becomes its safe form plus '+' and a hash of the id, so two ids never share a file; the
    name part is only decoration."""
    sid = student.id
    plain = PLAIN_ID.fullmatch(sid) and not sid.endswith(".") and sid.split(".")[0].upper() not in RESERVED
    head = sid if plain else f"{_ascii(sid)[:24]}+{hashlib.sha256(sid.encode()).hexdigest()[:10]}"
    name = _ascii(student.name)[:NAME_PART].strip("-")
    return f"{head}_{name}{suffix}" if name else f"{head}{suffix}"


def _ascii(text: str) -> str:
    """`text` in ASCII letters and digits, runs of anything else as one '-' ('Inês Côrte-Real'
    -> 'Ines-Corte-Real', '../../x' -> 'x')."""
    plain = unicodedata.normalize("NFKD", text).encode("ascii", "ignore").decode()
    return re.sub(r"[^A-Za-z0-9]+", "-", plain).strip("-")


# -- planning ---------------------------------------------------------------------------------

def plan(order: Order) -> tuple[Variant, ...]:
    """Each student's parameters (drawn, then the roster's own columns) and file name; refuses
    a variant with a problem, naming its row, and two files one name on any file system."""
    suffix = ".xlsm" if order.macros else ".xlsx"
    out, taken = [], {}
    for s in order.roster.students:
        where = f"roster row {s.row} (id {shown(s.id)})"
        drawn = variants.draw(order.seed, s.id, order.config)
        own = {k.casefold(): v for k, v in s.columns.items()}
        p = variants.with_overrides(drawn, own, where)
        try:
            lang = texts.check_lang((own.get("lang") or "").strip() or order.lang, "column lang")
        except texts.LanguageError as e:
            raise ClassSetError(f"{where}: {e}") from None
        trouble = variants.problems(p, order.config)
        if trouble:
            raise ClassSetError(f"{where}: {trouble[0]}")
        name = file_name(s, suffix)
        if name.casefold() in taken:  # only a hash collision: ids are unique, even by case
            raise ClassSetError(f"{where}: its file {name} is row {taken[name.casefold()]}'s too")
        taken[name.casefold()] = s.row
        out.append(Variant(s, p, name, lang))
    return tuple(out)


def prepared_for(student: Student, words: texts.Texts = texts.EN) -> str:
    """The visible "Prepared for …" line, in the language of `words`."""
    name = _shown_name(student.name)
    said = words["class"]
    return said["prepared_for"].format(name=name, id=student.id) if name else \
        said["prepared_for_id"].format(id=student.id)


def _shown_name(name: str) -> str:
    """A roster name as the workbook shows it: printable, within a document property's limit."""
    name = "".join(c for c in name if c.isprintable())
    while len(name.encode("utf-16-le")) // 2 > PROPERTY_LIMIT:
        name = name[:-1]
    return name


# -- building ---------------------------------------------------------------------------------

def build_one(job: Job) -> str:
    """Build and write one student's workbook (in a worker process); its sha256. Refuses a
    workbook with an error value in any cell."""
    from . import exercise, workbook

    words = texts.load(job.lang)
    if job.tasks is None:
        sheets = workbook.build(job.params, texts=words)
    else:
        sheets = exercise.build(job.params, tuple(exercise.BY_NAME[n] for n in job.tasks), texts=words)
    student = Student(job.student_id, job.name, "", 0)
    sheets[0].put(MASS_SPRING.cells["prepared_for"], prepared_for(student, words), style="identity")
    bad = _error_cells(sheets)
    if bad:
        raise ClassSetError(f"id {shown(job.student_id)}: the workbook would show {bad[0]}")
    identity = workbook.Identity(job.student_id, _shown_name(job.name), job.seed)
    if job.tasks is None:
        data = workbook.package(sheets, job.macros, identity=identity)
    else:
        data = exercise.package(sheets, job.macros, identity)
    with open(job.path, "wb") as f:
        f.write(data)
    return hashlib.sha256(data).hexdigest()


def _error_cells(sheets) -> list[str]:
    """Where a built workbook would show an error value or a number no program can hold."""
    def bad(x) -> bool:
        return x in ERRORS if isinstance(x, str) else isinstance(x, float) and not math.isfinite(x)

    out = []
    for sh in sheets:
        out += [f"{c.value} in {sh.name}!{col_name(c.col)}{c.row + 1}" for c in sh.cells
                if bad(c.content) or bad(c.value)]
        out += [f"{x} in {sh.name}!{block.span}" for block in sh.arrays
                for x in np.asarray(block.values).ravel().tolist() if bad(x)]
    return out


def write(order: Order, folder: str | os.PathLike,
          progress: Callable[[int], Callable[[], None] | None] | None = None,
          workers: int | None = None) -> Written:
    """Write the class set of `order` into `folder`: the workbooks, manifest.csv and key.csv,
    built by `workers` processes (default: one per core). Everything is checked before the
    first file is written; then `progress`, if given, is called with the number of workbooks
    and returns what to call after each (or None)."""
    final = Path(os.path.realpath(folder))
    refuse_foreign(final, folder)
    chosen = plan(order)
    tick = progress(len(chosen)) if progress else None
    tmp = Path(tempfile.mkdtemp(prefix=f".{final.name}.xlbuild-", dir=final.parent))
    try:
        os.chmod(tmp, 0o777 & ~output.umask())  # mkdtemp's 0o700, widened as a new folder would be
        jobs = [Job(v.params, v.student.id, v.student.name, order.seed, order.tasks, order.macros,
                    os.fspath(tmp / v.file), v.lang) for v in chosen]
        sums = _run(jobs, tick, workers)
        _write_csv(tmp / MANIFEST, *manifest(order, chosen, sums))
        _write_csv(tmp / KEY, *key(chosen, order.config.key_times))
        _swap(tmp, final)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return Written(final, chosen, tuple(sums))


def _run(jobs: list[Job], progress, workers: int | None) -> list[str]:
    """Each job's sha256, in order; on every core unless one is enough; the first failure
    stops the rest."""
    workers = min(workers or os.cpu_count() or 1, len(jobs))
    if workers <= 1:
        out = []
        for job in jobs:
            out.append(build_one(job))
            if progress:
                progress()
        return out
    pool = ProcessPoolExecutor(workers, initializer=_ignore_interrupt)
    try:
        futures = [pool.submit(build_one, job) for job in jobs]
        pending = set(futures)
        while pending:
            done, pending = wait(pending, return_when=FIRST_EXCEPTION)
            for f in done:
                if f.exception() is not None:
                    raise f.exception()
                if progress:
                    progress()
        return [f.result() for f in futures]
    finally:
        pool.shutdown(cancel_futures=True)


def _ignore_interrupt() -> None:
    """In a worker: Ctrl-C is the parent's to handle (it stops the pool and removes the
    temporary folder), not a traceback from every worker."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)


# -- the folder -------------------------------------------------------------------------------

def refuse_foreign(final: Path, given) -> None:
    """Refuse a DIR that is not a folder, or holds anything but an earlier class set (its
    manifest, its key and the files its manifest lists)."""
    if not final.exists():
        if not final.parent.is_dir():
            raise ClassSetError(f"-o/--output: cannot write {shown(os.fspath(given))}: "
                                "its parent folder does not exist")
        return
    if not final.is_dir():
        raise ClassSetError(f"-o/--output: {shown(os.fspath(given))} is a file, not a folder")
    foreign = _foreign(final)
    if foreign:
        raise ClassSetError(f"-o/--output: {shown(os.fspath(given))} holds {shown(foreign[0])}, "
                            "which is not part of an earlier class set: choose an empty or new folder")


def _foreign(folder: Path) -> list[str]:
    """What `folder` holds beyond an earlier class set, sorted."""
    names = sorted(os.listdir(folder))
    ours = {MANIFEST, KEY}
    if MANIFEST in names:
        try:
            ours |= {row["file"] for row in read_manifest(folder / MANIFEST)}
        except (OSError, ValueError, KeyError):
            ours = set()  # not a manifest we wrote: nothing here is ours
    return [n for n in names if n not in ours or not (folder / n).is_file() or (folder / n).is_symlink()]


def _swap(tmp: Path, final: Path) -> None:
    """Move the complete set `tmp` to `final`; an earlier set there is removed only after."""
    old = None
    if final.exists():
        old = Path(tempfile.mkdtemp(prefix=f".{final.name}.old-", dir=final.parent))
        os.rename(final, old / final.name)
    try:
        os.rename(tmp, final)
    except BaseException:
        if old is not None:
            os.rename(old / final.name, final)
        raise
    if old is not None:
        shutil.rmtree(old, ignore_errors=True)


# -- manifest and key -------------------------------------------------------------------------

INPUT_COLUMNS = ("m", "c", "k", "u0", "v0", "dt")
MANIFEST_COLUMNS = ("id", "name", "email", "file", "sha256", *INPUT_COLUMNS, "seed", "tasks", "lang")
READ_COLUMNS = MANIFEST_COLUMNS[:-1]  # a manifest from before issue 16 has no lang column


def manifest(order: Order, chosen, sums) -> tuple[list[str], list[list[str]]]:
    """The manifest's header and rows: our columns, then every roster column whose name is not
    one of ours (an override column m, say, is the m column already)."""
    extra = [h for h in order.roster.header if h not in MANIFEST_COLUMNS]
    rows = []
    for v, digest in zip(chosen, sums):
        s = v.student
        rows.append([s.id, s.name, s.email, v.file, digest,
                     *(number(getattr(v.params, n)) for n in INPUT_COLUMNS), str(order.seed),
                     ",".join(order.tasks or ()), v.lang, *(s.columns.get(h, "") for h in extra)])
    return [*MANIFEST_COLUMNS, *extra], rows


def key(chosen, times) -> tuple[list[str], list[list[str]]]:
    """The key's header and rows: what a teacher checks by hand, from the model (u and v at
    the table's rows nearest `times`)."""
    header = ["id", "name", "file", *INPUT_COLUMNS, "omega", "alpha", "zeta", "regime", "period"]
    for i in range(len(times)):
        header += [f"t{i + 1}", f"u(t{i + 1})", f"v(t{i + 1})"]
    rows = []
    for v in chosen:
        p = v.params
        period = model.period(p.m, p.c, p.k)
        row = [v.student.id, v.student.name, v.file, *(number(getattr(p, n)) for n in INPUT_COLUMNS),
               _sig(model.omega(p.m, p.c, p.k)), _sig(model.alpha(p.m, p.c)),
               _sig(model.zeta(p.m, p.c, p.k)), model.regime(p.m, p.c, p.k),
               "" if period is None else _sig(period)]
        t = key_times(times, p.dt)
        u, vel = model.motion(p.m, p.c, p.k, p.u0, p.v0, t)
        for ti, ui, vi in zip(t, u, vel):
            row += [_sig(ti), _sig(ui), _sig(vi)]
        rows.append(row)
    return header, rows


def key_times(times, dt: float):
    """The table's times nearest `times` (row n holds n·Δt), within the table."""
    last = MASS_SPRING.tables["table"].rows - 1
    return np.array([min(round(t / dt), last) * dt for t in times])


def number(x: float) -> str:
    """A parameter as typed: its shortest exact digits ('5.1', '250')."""
    text = repr(float(x))
    return text[:-2] if text.endswith(".0") else text


def _sig(x: float) -> str:
    return f"{float(x):.7g}"


FORMULA_START = ("=", "+", "-", "@", "\t", "\r")


def csv_cell(text: str) -> str:
    """A roster text made safe for a spreadsheet that opens the CSV: one that would start a
    formula ('=HYPERLINK(…)', a name a student typed) gets a leading apostrophe; numbers stay."""
    if text.startswith(FORMULA_START):
        try:
            float(text)
        except ValueError:
            return "'" + text
    return text


def _uncell(text: str) -> str:
    return text[1:] if text.startswith("'") and text[1:].startswith(FORMULA_START) else text


def _write_csv(path: Path, header: list[str], rows: list[list[str]]) -> None:
    """UTF-8 with a BOM (Excel then reads the accents), comma-separated, CRLF rows."""
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\r\n")
    w.writerow([csv_cell(h) for h in header])
    w.writerows([[csv_cell(v) for v in row] for row in rows])
    path.write_bytes(buf.getvalue().encode("utf-8-sig"))


def read_manifest(path: str | os.PathLike) -> list[dict[str, str]]:
    """The rows of a manifest.csv this module wrote, by column (the apostrophes it added
    taken away again)."""
    with open(path, encoding="utf-8-sig", newline="") as f:
        rows = list(csv.reader(f))
    header = [_uncell(h) for h in rows[0]]
    if tuple(header[:len(READ_COLUMNS)]) != READ_COLUMNS:
        raise ValueError(f"{path}: not an xlbuild manifest")
    return [dict(zip(header, (_uncell(v) for v in row))) for row in rows[1:]]
