"""The exercise variant (xlbuild --exercise): the finished workbook with the cells of the chosen
tasks left for the students to fill in, and a Tasks sheet whose self-checks test properties the
right answer must have (paper section 1, stages 4-5: the students build it themselves).

The tasks and their order are templates/exercise.toml's, their texts templates/lang/<code>.toml's
[tasks]; their cells are named in exercise.toml and placed by templates/layout.toml; the checks
are sheets/tasks.py's.
"""
from __future__ import annotations

import tomllib
from dataclasses import dataclass

from .layout import SHEETS
from .params import TEMPLATES, Params
from .texts import EN, Texts


@dataclass(frozen=True)
class Task:
    """One task: its stable name and the layout names of its cells (what the Tasks sheet says of
    it is texts.Texts.task's, in the workbook's language)."""

    name: str
    cells: tuple[str, ...]  # "mass_spring.omega", "mass_spring.table.u", "time_state.rotation"

    @property
    def defined_name(self) -> str:
        """The workbook-level name of its check cell, e.g. CHECK_U."""
        return f"CHECK_{self.name}"


def _load() -> tuple[Task, ...]:
    with open(TEMPLATES / "exercise.toml", "rb") as f:
        raw = tomllib.load(f)
    tasks = tuple(Task(t["name"], tuple(t["cells"])) for t in raw["task"])
    for task in tasks:
        for name in task.cells:
            sheet, _, rest = name.partition(".")
            if sheet not in SHEETS or not rest:
                raise ValueError(f"exercise.toml: task {task.name}: no sheet in {name!r}")
    return tasks


TASKS = _load()
BY_NAME = {t.name: t for t in TASKS}

# A task whose finished formulas would turn an error on another task's empty cells is left empty
# with it: u(t) and v(t) divide by ω (#DIV/0!), and MMULT over an empty t, u, v or T is
# #VALUE! in LibreOffice and Excel (and a number in Gnumeric: no cache could match both).
NEEDS_WITH = {"OMEGA_ALPHA": ("U", "V"), "TIME": ("PROJECTION",), "U": ("PROJECTION",),
              "V": ("PROJECTION",), "ROTATION": ("PROJECTION",)}


class TaskError(ValueError):
    """A --tasks list that names no task (the CLI prints it and exits 2)."""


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
    while True:
        more = {n for name in chosen for n in NEEDS_WITH.get(name, ())} - chosen
        if not more:
            break
        chosen |= more
    order = list(BY_NAME)
    added = tuple(sorted(chosen - set(names), key=order.index))
    return tuple(t for t in TASKS if t.name in chosen), added


def empty_cells(tasks: tuple[Task, ...]) -> dict[str, frozenset[str]]:
    """Sheet key -> the names its builder leaves empty, from the tasks' cells
    ('mass_spring.table.u' -> 'table.u' on mass_spring)."""
    out: dict[str, set[str]] = {key: set() for key in SHEETS}
    for task in tasks:
        for name in task.cells:
            sheet, _, rest = name.partition(".")
            out[sheet].add(rest)
    return {key: frozenset(v) for key, v in out.items()}


MACRO = TEMPLATES / "vba" / "ExerciseAnimation.bas"


def package(sheets: list, macros: bool = False, identity=None) -> bytes:
    """The exercise's .xlsx bytes (.xlsm with `macros`: its Animate moves the t scroll bar,
    so the students' own formulas animate; nothing is overwritten, so nothing is reset);
    `identity` (a workbook.Identity) marks a class set's file with its student."""
    from . import workbook

    return workbook.package(sheets, macros, macro(sheets) if macros else None, identity)


def macro(sheets: list) -> str:
    """templates/vba/ExerciseAnimation.bas for the built sheets: the t bar's cell and range."""
    ms = sheets[0]
    anchor = SHEETS["mass_spring"].scroll_bars["time"]
    bar = next(b for b in ms.scroll_bars if b.anchor == anchor)
    text = MACRO.read_text(encoding="cp1252")
    return text.format_map({"ms": ms.name, "helper": bar.link, "last": bar.max})


def build(params: Params | None = None, tasks: tuple[Task, ...] = TASKS, axes=None,
          texts: Texts = EN) -> list:
    """The exercise's sheets: MassSpring, TimeState and Numerics with the tasks' cells empty,
    then Tasks, in `texts`' language."""
    from . import charts
    from .sheets import mass_spring, numerics, time_state
    from .sheets import tasks as tasks_sheet

    params = params or Params()
    empty = empty_cells(tasks)
    ms = mass_spring.build(params, empty["mass_spring"], texts=texts)
    ms.axes = axes or charts.Axes()
    ts = time_state.build(ms.params, ms, empty["time_state"])
    nu = numerics.build(ms.params, ms, empty["numerics"])
    nu.axes = ms.axes
    return [ms, ts, nu, tasks_sheet.build(ms, ts, nu, tasks)]
