"""One workbook as a teacher asks for it, from the options' plain text: checked here once for
the command line and the page alike, every refusal one line naming its option (ParameterError),
then built into sheets and packaged.

    order = request({"m": "1.9", "c": "0.4"}, exercise=True, tasks="U,V", lang="pt")
    data = order.package(order.sheets(), xlsm=False)

Checking imports only the core; the writer (NumPy, XlsxWriter) is imported when the workbook is
built, so that a refusal is quick.
"""
from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

from ..core import tasks as catalogue
from ..core import texts
from ..core.errors import ParameterError
from ..core.params import SPECS, Params, check, number
from ..core.strangers import shown
from ..core.tasks import Task

# chart axis overrides: option --NAME-axis, what it bounds, unit
AXES = (("t", "time", "s"), ("u", "displacement", "m"), ("v", "velocity", "m/s"))
AXIS_LIMIT = 1e6


@dataclass(frozen=True)
class Request:
    """A workbook to build: its inputs, fixed chart axes, the exercise's tasks (None: the
    finished workbook) and those a chosen task took along, and its language."""

    params: Params
    axes: dict[str, float | None]  # charts.Axes's t_max, u_max, v_max; None: automatic
    tasks: tuple[Task, ...] | None
    added: tuple[str, ...]
    lang: str

    def sheets(self) -> list:
        """The workbook's sheets (sheets.Sheet), each cell a formula with its cached value."""
        from . import charts, exercise, workbook

        words, axes = texts.load(self.lang), charts.Axes(**self.axes)
        if self.tasks is None:
            return workbook.build(self.params, axes, texts=words)
        return exercise.build(self.params, self.tasks, axes, texts=words)

    def package(self, sheets: list, xlsm: bool) -> bytes:
        """The file's bytes for the built `sheets`: .xlsx, or .xlsm with the Animation button."""
        from . import exercise, workbook

        if self.tasks is None:
            return workbook.package(sheets, macros=xlsm)
        return exercise.package(sheets, macros=xlsm)


def axis(name: str, value: str | None) -> float | None:
    """A chart bound from its option's text: a positive finite number up to AXIS_LIMIT, or None
    (automatic)."""
    if value is None:
        return None
    unit = {n: u for n, _, u in AXES}[name]
    want = f"--{name}-axis must be a number greater than 0 and at most {AXIS_LIMIT:.0f} {unit}"
    x = number(value)
    if x is None or not 0 < x <= AXIS_LIMIT:  # also refuses NaN
        raise ParameterError(f"{want}; got {shown(value)}")
    return x


def request(values: Mapping[str, str | float | None], axes: Mapping[str, str | None] | None = None, *,
            exercise: bool = False, tasks: str | None = None, lang: str = "en") -> Request:
    """The Request of the options' values: `values` by input name (m, c, k, u0, v0, dt,
    theta_v, …; None or absent: the default), `axes` by axis name (t, u, v), the exercise and
    its --tasks list, the language; a ParameterError naming the first bad option."""
    params = Params(**{n: check(n, v) for n, v in values.items() if n in SPECS and v is not None})
    unknown = sorted(set(values) - set(SPECS))
    if unknown:
        raise ParameterError(f"no input named {shown(unknown[0])}; the inputs are {', '.join(SPECS)}")
    bounds = {f"{n}_max": axis(n, (axes or {}).get(n)) for n, _, _ in AXES}
    if not exercise:
        if tasks is not None:
            raise ParameterError("--tasks needs --exercise")
        chosen, added = None, ()
    else:
        chosen, added = catalogue.choose(tasks)
    return Request(params, bounds, chosen, added, texts.check_lang(lang))
