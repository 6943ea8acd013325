"""A batch of returned files: loose, in folders, or in a platform's all-submissions zip (each
of its spreadsheets written out by the gate and inspected on its own), matched to its student
(who the platform says handed it in beside who the file says it is), graded in one LibreOffice
session (office.Calculator), with its verdict."""
from __future__ import annotations

import os
import tempfile
from dataclasses import dataclass
from pathlib import Path

from ..classroom.manifest import Entry
from ..classroom.roster import Student
from ..core.strangers import SHOWN, printable
from ..core.tasks import TASKS, Task, named
from . import gate, office
from .expected import area, formula_area
from .judge import grade_book
from .results import Graded, Said, Unchecked
from .submissions import Submitter, same_person, submitter

PLATFORMS = {"moodle": "Moodle", "canvas": "Canvas"}


@dataclass(frozen=True)
class Origin:
    """Where a file came from: the path the teacher knows ('submissions.zip/<entry>' for a
    zip's) and who handed it in, as the platform names it (nobody for a loose file)."""

    shown: Path
    submitter: Submitter

    @property
    def file_name(self) -> str:
        """The file's name as the student gave it (a flat Moodle entry's, without its prefix)."""
        return self.submitter.file or self.shown.name


def loose(path: Path) -> Origin:
    return Origin(path, Submitter("", "", "", False, "", path.name))


Identified = dict[Path, tuple[Student | None, tuple[str, ...]]]


def identify(packages: list[gate.Package], manifest: tuple[Entry, ...] | None,
             origins: dict[Path, Origin] | None = None) -> Identified:
    """Each file's student: who handed it in, as the platform says (a zip's entry), matched to
    the manifest; else who the file says (its document properties); else its file name through
    the manifest. Flags: a file handed in by one student but prepared for another (graded for
    the one who handed it in), a late submission, a submitter or an id the manifest does not
    have, a file named as another student's, one student twice."""
    origins = origins or {}
    by_id = {e.id: e for e in manifest or ()}
    by_file = {e.file.casefold(): e for e in manifest or ()}
    out: dict[Path, tuple[Student | None, list[str]]] = {}
    for pkg in packages:
        origin = origins.get(pkg.path) or loose(pkg.path)
        flags: list[str] = []
        sid = pkg.properties.get("xlbuild.student_id", "").strip()
        named_as = by_file.get(origin.file_name.casefold())
        if sid and named_as and named_as.id != sid:
            flags.append(Said("other_file", named=printable(named_as.id, SHOWN),
                              student=printable(sid, SHOWN)))
        if not sid and named_as:
            sid = named_as.id
        sid, unknown = _submitted(origin.submitter, sid, pkg, manifest, flags)
        if sid and manifest is not None and sid not in by_id and not unknown:
            flags.append(Said("not_in_manifest", student=printable(sid, SHOWN)))
        out[pkg.path] = (_student(sid, unknown, by_id.get(sid), pkg), flags)
    _flag_twice(out, origins)
    return {path: (student, tuple(flags)) for path, (student, flags) in out.items()}


def _submitted(sub: Submitter, sid: str, pkg: gate.Package, manifest: tuple[Entry, ...] | None,
               flags: list[str]) -> tuple[str, str]:
    """The id to grade for, once the platform's word is heard: its submitter's (from the
    manifest) over the file's own, unless the platform grades anonymously; and the submitter's
    name when the manifest lacks them."""
    if not sub.platform:
        return sid, ""
    platform = PLATFORMS[sub.platform]
    if sub.late:
        flags.append(Said("late", platform=platform))
    if sub.anonymous:  # the platform hides who: the file's own word is all there is
        return sid, ""
    who = printable(sub.name, SHOWN)
    if manifest is None:
        named = pkg.properties.get("xlbuild.student_name", "")
        if sub.name and named and not same_person(sub.name, named):
            flags.append(Said("handed_in_by", submitter=who, platform=platform,
                              student=printable(sid or named, SHOWN)))
        return sid, ""
    entry = platform_student(sub, manifest)
    if entry is None:
        flags.append(Said("submitter_unknown", submitter=who, platform=platform))
        return "", who
    if sid and entry.id != sid:
        flags.append(Said("handed_in_by", submitter=printable(entry.id, SHOWN), platform=platform,
                          student=printable(sid, SHOWN)))
    return entry.id, ""


def platform_student(sub: Submitter, manifest: tuple[Entry, ...]) -> Entry | None:
    """The manifest's student the platform names: Canvas's user id in the roster's ID column,
    else the one student whose name is the platform's."""
    if sub.platform == "canvas" and sub.id:
        by_canvas_id = [e for e in manifest if e.columns.get("ID", "").strip() == sub.id]
        if len(by_canvas_id) == 1:
            return by_canvas_id[0]
    alike = [e for e in manifest if sub.name and same_person(sub.name, e.name)]
    return alike[0] if len(alike) == 1 else None


def _student(sid: str, unknown: str, entry: Entry | None, pkg: gate.Package) -> Student | None:
    """The Student graded: the manifest's row for `sid`; a submitter the manifest lacks, by the
    name the platform gives (no id: no platform's file can take their row); or nobody."""
    if unknown:
        return Student("", unknown)
    if not sid:
        return None
    name = entry.name if entry and entry.name else pkg.properties.get("xlbuild.student_name", "")
    return Student(sid, name, entry.email if entry else "", columns=dict(entry.columns) if entry else {})


def _flag_twice(out: dict[Path, tuple[Student | None, list[str]]], origins: dict[Path, Origin]) -> None:
    """Flag every file of a student who has more than one, naming the others."""
    seen: dict[str, list[Path]] = {}
    for path, (student, _) in out.items():
        if student and student.id:
            seen.setdefault(student.id, []).append(path)
    for paths in seen.values():
        for path in paths if len(paths) > 1 else ():
            others = ", ".join((origins.get(p) or loose(p)).file_name for p in paths if p != path)
            out[path][1].append(Said("twice", others=printable(others, SHOWN)))


def assigned(student: Student | None, manifest: tuple[Entry, ...] | None) -> tuple[Task, ...]:
    """The tasks a student's workbook asked for: the manifest's `tasks` (empty: the finished
    workbook, every task as if it were one), else every task."""
    names = (student.columns.get("tasks", "") if student else "").strip()
    if not names or manifest is None:
        return TASKS
    return named(names) or TASKS


def gather(paths, folder: Path) -> tuple[list[Path], dict[Path, Origin], list[Unchecked]]:
    """The spreadsheets among `paths` (files, folders, platforms' zips, each zip's written out
    into `folder`), where each came from, and what is not graded and why."""
    given = [Path(p) for p in ([paths] if isinstance(paths, (str, os.PathLike)) else paths)]
    zips = [p for p in given if p.suffix.lower() == ".zip" and p.is_file()]
    files, refused = gate.find([p for p in given if p not in zips])
    origins = {p: loose(p) for p in files}
    unchecked = [Unchecked(r.path, r.reason) for r in refused]
    for n, z in enumerate(zips):
        inside = folder / f"zip{n}"
        inside.mkdir()
        found = gate.unpack(z, inside)
        if isinstance(found, gate.Refused):
            unchecked.append(Unchecked(found.path, found.reason))
            continue
        kept, skipped = found
        unchecked += [Unchecked(r.path, r.reason) for r in skipped]
        for u in kept:
            files.append(u.path)
            origins[u.path] = Origin(z / u.entry, submitter(u.entry))
    return files, origins, unchecked


def grade_files(paths, manifest: tuple[Entry, ...] | None = None,
                timeout: float = office.TIMEOUT_S, progress=None) -> tuple[list[Graded], list[Unchecked]]:
    """Grade every spreadsheet of `paths` (files, folders, platforms' all-submissions zips) in
    one LibreOffice session: each inspected by the gate first (grading/gate/), only the bytes
    it passed opened. `progress`, if given, is called once with the number of files found and
    returns what to call after each file (or None)."""
    with tempfile.TemporaryDirectory(prefix="xlbuild-check-") as tmp:
        files, origins, unchecked = gather(paths, Path(tmp))
        graded = _grade(files, origins, unchecked, manifest, timeout, progress)
    return graded, sorted(unchecked, key=lambda u: str(u.file))


def _grade(files: list[Path], origins: dict[Path, Origin], unchecked: list[Unchecked],
           manifest: tuple[Entry, ...] | None, timeout: float, progress) -> list[Graded]:
    tick = progress(len(files)) if progress else None
    packages, graded = [], []
    spans, texts = area(), formula_area()  # the same for every file
    with office.Calculator(timeout) as calc:
        if files:
            calc.start()  # soffice starts (~1 s) while the gate reads the files
        for path in files:
            verdict = gate.inspect(path)
            if isinstance(verdict, gate.Refused):
                unchecked.append(Unchecked(origins[path].shown, verdict.reason))
            else:
                packages.append(verdict)
        who = identify(packages, manifest, origins)
        for pkg in packages:
            student, flags = who[pkg.path]
            origin = origins[pkg.path]
            try:
                with calc.open(pkg.path, spans, texts, pkg.sha256) as book:
                    results = grade_book(book, assigned(student, manifest))
            except office.Failed as e:
                results = str(e)
            if isinstance(results, str):
                unchecked.append(Unchecked(origin.shown, results))
            else:
                sub = origin.submitter if origin.submitter.platform else None
                graded.append(Graded(origin.shown, student, results, flags, sub))
            if tick:
                tick()
    return graded
