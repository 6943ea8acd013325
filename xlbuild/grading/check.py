"""A batch of returned files: each through the gate (gate.inspect), matched to its student,
graded in one LibreOffice session (office.Calculator), with its verdict."""
from __future__ import annotations

from pathlib import Path

from ..classroom.manifest import Entry
from ..classroom.roster import Student
from ..core.strangers import SHOWN, printable
from ..core.tasks import TASKS, Task, named
from . import gate, office
from .expected import area, formula_area
from .judge import grade_book
from .results import Graded, Said, Unchecked

Identified = dict[Path, tuple[Student | None, tuple[str, ...]]]


def identify(packages: list[gate.Package], manifest: tuple[Entry, ...] | None) -> Identified:
    """Each file's student, from its document properties, else from its file name through the
    manifest; flags for a file whose name is another student's, and for one identity twice."""
    by_id = {e.id: e for e in manifest or ()}
    by_file = {e.file.casefold(): e for e in manifest or ()}
    out: dict[Path, tuple[Student | None, list[str]]] = {}
    for pkg in packages:
        flags = []
        sid = pkg.properties.get("xlbuild.student_id", "").strip()
        named = by_file.get(pkg.path.name.casefold())
        if sid and named and named.id != sid:
            flags.append(Said("other_file", named=printable(named.id, SHOWN), student=printable(sid, SHOWN)))
        if not sid and named:
            sid = named.id
        if sid and manifest is not None and sid not in by_id:
            flags.append(Said("not_in_manifest", student=printable(sid, SHOWN)))
        entry = by_id.get(sid)
        name = entry.name if entry and entry.name else pkg.properties.get("xlbuild.student_name", "")
        columns = dict(entry.columns) if entry else {}
        student = Student(sid, name, entry.email if entry else "", columns=columns) if sid else None
        out[pkg.path] = (student, flags)
    _flag_twice(out)
    return {path: (student, tuple(flags)) for path, (student, flags) in out.items()}


def _flag_twice(out: dict[Path, tuple[Student | None, list[str]]]) -> None:
    """Flag every file of a student who has more than one, naming the others."""
    seen: dict[str, list[Path]] = {}
    for path, (student, _) in out.items():
        if student:
            seen.setdefault(student.id, []).append(path)
    for paths in seen.values():
        for path in paths if len(paths) > 1 else ():
            others = ", ".join(p.name for p in paths if p != path)
            out[path][1].append(Said("twice", others=printable(others, SHOWN)))


def assigned(student: Student | None, manifest: tuple[Entry, ...] | None) -> tuple[Task, ...]:
    """The tasks a student's workbook asked for: the manifest's `tasks` (empty: the finished
    workbook, every task as if it were one), else every task."""
    names = (student.columns.get("tasks", "") if student else "").strip()
    if not names or manifest is None:
        return TASKS
    return named(names) or TASKS


def grade_files(paths, manifest: tuple[Entry, ...] | None = None,
                timeout: float = office.TIMEOUT_S, progress=None) -> tuple[list[Graded], list[Unchecked]]:
    """Grade every spreadsheet of `paths` (files or folders) in one LibreOffice session: each
    inspected by the gate first (grading/gate/), only the bytes it passed opened.
    `progress`, if given, is called once with the number of files found and returns what to
    call after each file (or None)."""
    files, refused = gate.find(paths)
    tick = progress(len(files)) if progress else None
    unchecked = [Unchecked(r.path, r.reason) for r in refused]
    packages = []
    graded = []
    spans, texts = area(), formula_area()  # the same for every file
    with office.Calculator(timeout) as calc:
        if files:
            calc.start()  # soffice starts (~1 s) while the gate reads the files
        for path in files:
            verdict = gate.inspect(path)
            if isinstance(verdict, gate.Refused):
                unchecked.append(Unchecked(verdict.path, verdict.reason))
            else:
                packages.append(verdict)
        who = identify(packages, manifest)
        for pkg in packages:
            student, flags = who[pkg.path]
            try:
                with calc.open(pkg.path, spans, texts, pkg.sha256) as book:
                    results = grade_book(book, assigned(student, manifest))
            except office.Failed as e:
                results = str(e)
            if isinstance(results, str):
                unchecked.append(Unchecked(pkg.path, results))
            else:
                graded.append(Graded(pkg.path, student, results, flags))
            if tick:
                tick()
    return graded, sorted(unchecked, key=lambda u: str(u.file))
