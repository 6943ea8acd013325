"""One feedback text per student, in the student's language (the manifest's lang): the score,
each wrong task's first wrong cell and the likely mistake in plain words, each right task, and
what is wrong with the file's identity. Every stranger's text printable; each file named from
letters and digits only, so it cannot leave its folder, and written atomically."""
from __future__ import annotations

import os
from pathlib import Path

from ..build.output import write_atomic
from ..classroom.roster import Student
from ..core import texts
from ..core.errors import LanguageError
from ..core.strangers import encodable, plain, safe_name
from ..core.tasks import BY_NAME
from ..core.texts import EN, Texts
from .results import Graded, Said

TEXT_CUT = 300  # characters of one stranger's text (a reason, a flag) in a feedback text


def _title(task: str, words: Texts = EN) -> str:
    """'V, the velocity v(t)': a task's name with the exercise's title for it, if it has one."""
    known = BY_NAME.get(task)
    return f"{plain(task, 60)}, {words.task(task).title}" if known else plain(task, 60)


def language(g: Graded) -> Texts:
    """The language of `g`'s student: the manifest's `lang` for them (the class set's), else
    English. The file's own word is not asked: it is a stranger's."""
    code = (g.student.columns.get("lang") or "").strip() if g.student else ""
    try:
        return texts.load(texts.check_lang(code)) if code else EN
    except LanguageError:
        return EN


def _in(words: Texts, said: str) -> str:
    """A verdict (grading.Said) in the language of `words`; any other text as it is."""
    return said.in_language(words) if isinstance(said, Said) else said


def feedback_text(g: Graded, words: Texts | None = None) -> str:
    """A short plain-text feedback for the student of `g`, in `words`' language (by default the
    student's, `language`): the score, then each wrong task with its first wrong cell and the
    likely mistake, each right task, and what is wrong with the file's identity; stranger's
    text made printable, so it can be mailed or printed as is."""
    words = words or language(g)
    say = words["feedback"]
    name = plain(g.student.name, 100) if g.student else ""
    lines = [say["hello"].format(name=name) if name else say["hello_unnamed"], ""]
    file = plain(g.file.name, 100)
    if g.max_score:
        lines.append(say["checked_one" if g.max_score == 1 else "checked"].format(
            file=file, score=g.score, max=g.max_score))
    else:
        lines.append(say["none_found"].format(file=file))
    wrong = [t for t in g.tasks if not t.passed]
    right = [t for t in g.tasks if t.passed]
    if wrong:
        lines += ["", say["again"]]
        for t in wrong:
            cell, why = plain(t.cell or "", 60), plain(_in(words, t.why), TEXT_CUT)
            where = say["first_wrong"].format(cell=cell) if cell else say["not_yet"]
            lines.append(f"- {_title(t.task, words)}: {where}" + (f": {why}" if why else "") + ".")
    if right:
        lines += ["", say["right_heading"]]
        lines += [f"- {_title(t.task, words)}: {say['right']}." for t in right]
    if g.flags:
        lines += ["", say["identity"]]
        lines += [f"- {plain(_in(words, f), TEXT_CUT)}" for f in g.flags]
    return "\n".join(lines) + "\n"


def write_feedback(folder: str | os.PathLike, graded: list[Graded]) -> list[Path]:
    """One UTF-8 .txt of feedback_text per checked file into `folder` (made if missing), named
    like the student's workbook ('<id>_<Name>.txt', a file without a student 'unidentified_
    <file>.txt'; a second file of one name gets -2, -3, even if names differ only in case), so
    the names are safe on every file system and nothing is written outside `folder`."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    taken, out = set(), []
    for g in graded:
        name = _free(_feedback_name(g), taken)
        taken.add(name.casefold())
        out.append(_write_in(folder, name, encodable(feedback_text(g)).encode("utf-8")))
    return out


def _feedback_name(g: Graded) -> str:
    student = g.student or Student("unidentified", g.file.stem)
    return safe_name(student.id, student.name, ".txt")


def _free(name: str, taken: set[str]) -> str:
    """`name`, or 'stem-2.txt', 'stem-3.txt' … the first whose casefold is not `taken`."""
    stem, suffix = name[:-len(".txt")], ".txt"
    n, candidate = 1, name
    while candidate.casefold() in taken:
        n += 1
        candidate = f"{stem}-{n}{suffix}"
    return candidate


def _write_in(folder: Path, name: str, data: bytes) -> Path:
    """Write `data` as `folder`/`name` atomically without following a symlink of that name:
    a planted link cannot send the text elsewhere."""
    if Path(name).name != name or name in (".", ".."):  # safe_name's rule makes this impossible
        raise ValueError(f"not a file name: {name!r}")
    return write_atomic(folder / name, data, follow=False)
