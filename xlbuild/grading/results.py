"""The typed results a check passes on, to the terminal table, the feedback texts, the
gradebook files and the JSON (gradebook.py): each task's verdict, each file's, and the words of
a verdict that can be said again in a student's language."""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from ..classroom.roster import Student
from ..core.texts import EN
from .submissions import Submitter


@dataclass(frozen=True)
class TaskResult:
    """One task of one file: passed or not, and if not, the first wrong cell ('MassSpring!C14')
    and the likely mistake in plain words."""

    task: str  # an exercise task name: OMEGA_ALPHA, TIME, U, …, PROJECTION, EULER, EULER_CROMER, RK4
    passed: bool
    cell: str | None = None
    why: str = ""


@dataclass(frozen=True)
class Graded:
    """A file that was checked: its student (None when it cannot be told), each task's result,
    what is wrong with its identity (handed in by one student, prepared for another; late;
    another student's file; the same identity twice), and who the platform says handed it in
    (None for a file that came loose)."""

    file: Path  # as the teacher knows it: a zip's entry is 'submissions.zip/<entry>'
    student: Student | None  # classroom.roster.Student: from the file's properties or the manifest
    tasks: tuple[TaskResult, ...]
    flags: tuple[str, ...] = ()
    submitter: Submitter | None = None

    @property
    def score(self) -> int:
        return sum(t.passed for t in self.tasks)

    @property
    def max_score(self) -> int:
        return len(self.tasks)


@dataclass(frozen=True)
class Unchecked:
    """A file that could not be checked, and why, in one line (not a spreadsheet, damaged,
    password-protected, too large, layout not recognised, timed out)."""

    file: Path
    reason: str


WHY = EN["grading"]  # the words of each verdict, templates/lang/en.toml


class Said(str):
    """A verdict in English words (the gradebook's, the JSON's, the console's) that keeps its
    key of [grading] and its fields, so that a student's feedback can say it again in the
    student's language (`in_language`)."""

    def __new__(cls, key: str, **fields: str):
        text = super().__new__(cls, WHY[key].format(**fields))
        text.key, text.fields = key, fields
        return text

    def __reduce__(self):
        return _said, (self.key, self.fields)

    def in_language(self, words) -> str:
        """The same verdict in the language of `words` (a texts.Texts)."""
        return words["grading"][self.key].format(**self.fields)


def _said(key: str, fields: dict) -> Said:
    return Said(key, **fields)


ONLY_OWN = Said("own_only")

