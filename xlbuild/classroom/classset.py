"""Class sets: one workbook per student of a roster, with the student's own
parameters, a manifest and a key.

Each student's workbook depends on (seed, config, the student's id and name, the workbook kind)
alone, so a rebuild is byte-identical and adding a student changes no other file. The set is
built on every core into a temporary folder beside DIR and moved into place only complete: a
failure half-way leaves no half set and an earlier set intact.
"""
from __future__ import annotations

import hashlib
import math
import os
import shutil
import signal
import tempfile
from collections.abc import Callable
from concurrent.futures import FIRST_EXCEPTION, ProcessPoolExecutor, wait
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..build import exercise, output, workbook
from ..core import texts
from ..core.address import col_name
from ..core.errors import ClassSetError
from ..core.layout import MASS_SPRING
from ..core.params import Params
from ..core.strangers import csv_bytes, safe_name, shown
from ..core.tasks import named
from . import manifest, variants
from .manifest import KEY, MANIFEST
from .roster import Roster, Student

ERRORS = ("#DIV/0!", "#NUM!", "#VALUE!", "#REF!", "#NAME?", "#NULL!")  # #N/A is a chart gap
PROPERTY_LIMIT = 255  # UTF-16 units in a document property's value (Excel's limit)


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


def file_name(student: Student, suffix: str) -> str:
    """The student's workbook file name, '<id>_<Name>.xlsx' (strangers.safe_name)."""
    return safe_name(student.id, student.name, suffix)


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
    words = texts.load(job.lang)
    if job.tasks is None:
        sheets = workbook.build(job.params, texts=words)
    else:
        sheets = exercise.build(job.params, named(job.tasks), texts=words)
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
        (tmp / MANIFEST).write_bytes(csv_bytes(*manifest.manifest(order, chosen, sums)))
        (tmp / KEY).write_bytes(csv_bytes(*manifest.key(chosen, order.config.key_times)))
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
            ours |= {entry.file for entry in manifest.read(folder / MANIFEST)}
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
