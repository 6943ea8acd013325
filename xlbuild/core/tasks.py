"""The exercise's task catalogue, read from templates/exercise.toml: each task's name (the key
of its texts in templates/lang/<code>.toml [tasks] and of its check cell CHECK_<NAME>), its
cells by layout name, the tasks its cells read and the tasks it takes along.

One record serves three readers: the exercise leaves a task's cells empty (empty_cells), the
Tasks sheet lists them and checks them in the sheet, and the grader judges them from outside
(places, reads).
"""
from __future__ import annotations

from dataclasses import dataclass

from .address import block
from .errors import TaskError
from .layout import SHEETS, SheetLayout
from .templates import read_toml


@dataclass(frozen=True)
class Task:
    """One task: its stable name, the layout names of its cells ("mass_spring.omega",
    "mass_spring.table.u", "time_state.rotation"), the tasks whose cells its formulas read,
    and the tasks left empty with it."""

    name: str
    cells: tuple[str, ...]
    reads: tuple[str, ...] = ()
    takes: tuple[str, ...] = ()

    @property
    def defined_name(self) -> str:
        """The workbook-level name of its check cell, e.g. CHECK_U."""
        return f"CHECK_{self.name}"

    def places(self) -> list[tuple[str, str]]:
        """(sheet name, span) of each block of the task's cells, in the order of its cells."""
        out = []
        for name in self.cells:
            key, _, rest = name.partition(".")
            lay = SHEETS[key]
            out += [(lay.name, s) for s in span(lay, rest).split(", ")]
        return out


def span(lay: SheetLayout, rest: str) -> str:
    """The cells a task's layout name covers on its sheet ('table.u' -> 'C13:C513'; the
    rotation's four blocks separated by ', ')."""
    kind, _, col = rest.partition(".")
    if kind in lay.tables and col:
        return lay.tables[kind].span(col)
    if rest == "rotation":
        return ", ".join(block(lay.cells[n]) for n in ("Rv", "Ru", "Rt", "T"))
    if rest == "projection":
        tab = lay.tables["table"]
        return f"{tab.cell('x', 0)}:{tab.cell('z', tab.rows - 1)}"
    return lay.cells[rest]


def _load() -> tuple[Task, ...]:
    tasks = tuple(Task(t["name"], tuple(t["cells"]), tuple(t.get("reads", ())), tuple(t.get("takes", ())))
                  for t in read_toml("exercise.toml")["task"])
    names = {t.name for t in tasks}
    for task in tasks:
        for name in task.cells:
            sheet, _, rest = name.partition(".")
            if sheet not in SHEETS or not rest:
                raise ValueError(f"exercise.toml: task {task.name}: no sheet in {name!r}")
        unknown = set(task.reads + task.takes) - names
        if unknown:
            raise ValueError(f"exercise.toml: task {task.name}: no task {sorted(unknown)[0]!r}")
    return tasks


TASKS = _load()
BY_NAME = {t.name: t for t in TASKS}


def choose(text: str | None) -> tuple[tuple[Task, ...], tuple[str, ...]]:
    """The tasks of a --tasks list (names separated by commas, any case; all when None), in
    the paper's order, and the names added because a chosen task takes them along."""
    if text is None:
        return TASKS, ()
    names = [n.strip().upper() for n in text.split(",") if n.strip()]
    unknown = [n for n in names if n not in BY_NAME]
    if unknown or not names:
        raise TaskError(f"--tasks: {'unknown task ' + repr(unknown[0]) if unknown else 'no task'}; "
                        f"the tasks are {', '.join(BY_NAME)}")
    chosen = set(names)
    while more := {n for name in chosen for n in BY_NAME[name].takes} - chosen:
        chosen |= more
    added = tuple(t.name for t in TASKS if t.name in chosen - set(names))
    return tuple(t for t in TASKS if t.name in chosen), added


def named(names: tuple[str, ...] | str) -> tuple[Task, ...]:
    """The tasks of `names` (a tuple of names, or a manifest's comma-separated text) in the
    catalogue's order; unknown names are left out."""
    if isinstance(names, str):
        names = tuple(n.strip() for n in names.split(","))
    return tuple(t for t in TASKS if t.name in names)


def empty_cells(tasks: tuple[Task, ...]) -> dict[str, frozenset[str]]:
    """Sheet key -> the names its builder leaves empty, from the tasks' cells
    ('mass_spring.table.u' -> 'table.u' on mass_spring)."""
    out: dict[str, set[str]] = {key: set() for key in SHEETS}
    for task in tasks:
        for name in task.cells:
            sheet, _, rest = name.partition(".")
            out[sheet].add(rest)
    return {key: frozenset(v) for key, v in out.items()}
