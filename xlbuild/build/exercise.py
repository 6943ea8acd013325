"""The exercise variant (xlbuild --exercise): the finished workbook with the cells of the chosen
tasks left for the students to fill in, and a Tasks sheet whose self-checks test properties the
right answer must have (paper section 1, stages 4-5: the students build it themselves).

The tasks are core/tasks.py's catalogue (templates/exercise.toml), their texts
templates/lang/<code>.toml's [tasks]; the checks are sheets/tasks.py's.
"""
from __future__ import annotations

from ..core.params import Params
from ..core.tasks import TASKS, Task, empty_cells
from ..core.texts import EN, Texts
from . import charts, workbook
from .macros import exercise_macro
from .sheets import Sheet, mass_spring, numerics, time_state
from .sheets import tasks as tasks_sheet


def package(sheets: list[Sheet], macros: bool = False, identity: workbook.Identity | None = None) -> bytes:
    """The exercise's .xlsx bytes (.xlsm with `macros`: its Animate moves the t scroll bar,
    so the students' own formulas animate; nothing is overwritten, so nothing is reset);
    `identity` marks a class set's file with its student."""
    return workbook.package(sheets, macros, exercise_macro(sheets) if macros else None, identity)


def build(params: Params | None = None, tasks: tuple[Task, ...] = TASKS,
          axes: charts.Axes | None = None, texts: Texts = EN) -> list[Sheet]:
    """The exercise's sheets: MassSpring, TimeState and Numerics with the tasks' cells empty,
    then Tasks, in `texts`' language."""
    params = params or Params()
    empty = empty_cells(tasks)
    ms = mass_spring.build(params, empty["mass_spring"], texts=texts)
    ms.axes = axes or charts.Axes()
    ts = time_state.build(ms.params, ms, empty["time_state"])
    nu = numerics.build(ms.params, ms, empty["numerics"])
    nu.axes = ms.axes
    return [ms, ts, nu, tasks_sheet.build(ms, ts, nu, tasks)]
