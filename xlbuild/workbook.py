"""Assemble one workbook from its sheets and write it atomically and reproducibly.

XlsxWriter writes the package; a fixed document date makes identical inputs give identical
bytes. The file appears under its final name only once complete (temporary file, then rename).
"""
from __future__ import annotations

import datetime as _dt
import io
import os
import tempfile
from pathlib import Path

import xlsxwriter

from .params import Params
from . import charts
from .sheets import Sheet, mass_spring, time_state

# Fixed so that two builds with the same inputs are byte-identical.
DOCUMENT_DATE = _dt.datetime(2010, 1, 1)

# Cell styles by key (sheets name a key; only this module knows XlsxWriter formats).
STYLES: dict[str, dict] = {
    "title": {"bold": True, "font_size": 14},
    "label": {"bold": True, "align": "right"},
    "text": {"italic": True},
    "input": {"bg_color": "#FFF2CC", "border": 1},
    "omega": {"num_format": "0.00", "bg_color": "#DDEBF7"},
    "alpha": {"num_format": "0.00000#", "bg_color": "#DDEBF7"},
    "derived": {"num_format": "0.000", "font_color": "#404040"},
    "time": {"num_format": "0.00", "bg_color": "#E2EFDA", "border": 1},
    "flag": {"num_format": "0", "align": "center"},
    "table": {"num_format": "0.00"},
    "geometry": {"num_format": "0.00"},
    "index": {"num_format": "0", "align": "center"},
}
NA_STYLE = {"font_color": "#BFBFBF"}  # #N/A chart gaps, shown discreetly

# What a page (and a rendered PNG) shows: the paper's cells, the blocks beside them, the charts.
PRINT_AREAS = {"MassSpring": "A1:AM38"}

COLUMN_WIDTHS = {"MassSpring": {"A": 10, "Q": 9, "S": 6}}


def build(params: Params | None = None, axes: charts.Axes | None = None) -> list[Sheet]:
    """The sheets of the workbook for `params` (the paper's figure 2 by default)."""
    params = params or Params()
    ms = mass_spring.build(params)
    ms.data["axes"] = axes or charts.Axes()
    return [ms, time_state.build(params, ms)]


def write(sheets: list[Sheet], target) -> None:
    """Write `sheets` with XlsxWriter to a path or a binary file object."""
    wb = xlsxwriter.Workbook(target, {"in_memory": True})
    wb.set_properties({"title": "Mass-spring system", "created": DOCUMENT_DATE})
    formats = {key: wb.add_format(spec) for key, spec in STYLES.items()}
    for sheet in sheets:
        ws = wb.add_worksheet(sheet.name)
        for col, width in COLUMN_WIDTHS.get(sheet.name, {}).items():
            ws.set_column(f"{col}:{col}", width)
        for cell in sheet.cells:
            fmt = formats.get(cell.style)
            if cell.is_formula:
                ws.write_formula(cell.row, cell.col, cell.content, fmt, cell.value)
            elif isinstance(cell.content, str):
                ws.write_string(cell.row, cell.col, cell.content, fmt)
            else:
                ws.write_number(cell.row, cell.col, cell.content, fmt)
        for span in sheet.data.get("na_ranges", ()):
            ws.conditional_format(span, {"type": "errors", "format": wb.add_format(NA_STYLE)})
        charts.add(wb, ws, sheet)
        ws.print_area(PRINT_AREAS.get(sheet.name, "A1:Z40"))
        ws.set_landscape()
        ws.fit_to_pages(1, 1)
    wb.close()


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def save(params: Params, path: str | os.PathLike, axes: charts.Axes | None = None) -> Path:
    """Build the workbook for `params` and write it to `path` atomically; return the path."""
    path = Path(path)
    buf = io.BytesIO()
    write(build(params, axes), buf)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent or ".")
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(buf.getbuffer())
        os.chmod(tmp, 0o666 & ~_umask())
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
    return path
