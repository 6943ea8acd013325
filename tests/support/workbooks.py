"""Reading a built workbook back: cached values and formulas by sheet and cell (via openpyxl)."""
from __future__ import annotations

from pathlib import Path

import openpyxl

from xlbuild.build.workbook import save
from xlbuild.core.layout import MASS_SPRING as L
from xlbuild.core.params import Params

TABLE = L.tables["table"]  # MassSpring's t, u(t), v(t) table, as the layout places it
TABLE_ROWS = TABLE.rows


def table_span(table, first: str, last: str | None = None) -> str:
    """A table's columns `first` to `last` (named as the layout names them) over all its rows:
    table_span(TABLE, "t", "v") is 'B13:D513' in the paper's layout."""
    return f"{table.cell(first, 0)}:{table.cell(last or first, table.rows - 1)}"


def build(tmp_path: Path, name: str = "wb.xlsx", **params) -> Path:
    return save(Params(**params), tmp_path / name)


def in_every_language(folder: Path) -> dict[tuple[str, str], Path]:
    """(lang, 'finished' or 'exercise') -> that language's .xlsm of figure 2, in `folder`."""
    from xlbuild.build import exercise, workbook
    from xlbuild.core import texts

    out = {}
    for lang in texts.LANGS:
        words = texts.load(lang)
        for kind, sheets, package in (("finished", workbook.build(Params(), texts=words), workbook.package),
                                      ("exercise", exercise.build(Params(), texts=words), exercise.package)):
            out[lang, kind] = folder / f"{lang}-{kind}.xlsm"
            out[lang, kind].write_bytes(package(sheets, True))
    return out


def cached(path: Path) -> dict[str, dict[str, object]]:
    """Sheet -> cell -> the value stored in the file (what a student sees without recalc)."""
    wb = openpyxl.load_workbook(path, data_only=True)
    return {ws.title: {c.coordinate: c.value for row in ws.iter_rows() for c in row
                       if c.value is not None} for ws in wb}


def formulas_of(path: Path) -> dict[str, dict[str, str]]:
    """Sheet -> cell -> formula text, for formula cells only."""
    wb = openpyxl.load_workbook(path)
    out = {}
    for ws in wb:
        out[ws.title] = {c.coordinate: c.value for row in ws.iter_rows() for c in row
                         if isinstance(c.value, str) and c.value.startswith("=")}
    return out


def column_scales(values: dict[str, object]) -> dict[str, float]:
    """Largest magnitude of the numbers in each column: the scale errors are measured against."""
    scale: dict[str, float] = {}
    for ref, v in values.items():
        if isinstance(v, (int, float)) and not isinstance(v, bool):
            col = ref.rstrip("0123456789")
            scale[col] = max(scale.get(col, 0.0), abs(float(v)))
    return scale


def recalculate(engine, inputs: dict[str, float]) -> dict[str, dict[str, object]]:
    """Sheet -> cell -> value the engine computes with the given MassSpring input cells."""
    path, xl = engine
    key = lambda cell: f"'[{path.name}]{L.name.upper()}'!{cell}"  # noqa: E731
    sol = xl.calculate(inputs={key(c): v for c, v in inputs.items()})
    out: dict[str, dict[str, object]] = {}
    for k, v in sol.items():
        sheet, cell = k.split("]", 1)[1].split("!")
        if ":" in cell:
            continue
        out.setdefault(sheet.strip("'"), {})[cell] = v.value[0, 0]
    return out


def formulas_rows(cells: dict[str, object]) -> list[list]:
    """`formulas`' {'C13': value} of one sheet as rows from A1, as the programs' readers give
    them: XlError as CellError, numbers as float, "" as empty."""
    import numpy as np
    from formulas.functions import XlError
    from spreadsheets import CellError, parse_ref

    grid = {}
    for ref, v in cells.items():
        if isinstance(v, XlError) or str(v).startswith("#"):
            v = CellError(str(v))
        elif isinstance(v, (np.floating, np.integer, int, float)) and not isinstance(v, bool):
            v = float(v)
        elif isinstance(v, str) and v == "":
            v = None
        grid[parse_ref(ref)] = v
    rows = [[None] * (max(c for _, c in grid) + 1) for _ in range(max(r for r, _ in grid) + 1)]
    for (r, c), v in grid.items():
        rows[r][c] = v
    return rows
