"""XlsxWriter, and only here: the sheets' cells (each formula with its cached value), array
blocks, conditional formats, names, column widths, charts, print setup and the VBA project,
with a fixed document date so that identical inputs give identical bytes.

Worksheet overrides two private methods of XlsxWriter's (number digits, a formula memo):
pyproject.toml bounds XlsxWriter to the versions the tests have run, and tests/test_writer.py
fails, naming the method, when XlsxWriter's own code of either changes.
"""
from __future__ import annotations

import datetime as _dt
import io

import xlsxwriter
import xlsxwriter.worksheet

from ..core.address import rc
from ..core.layout import SHEETS
from . import charts, vba
from .fit import DEFAULT_WIDTH, fit_texts
from .sheets import Sheet
from .styles import CHECK_COLOURS, LARGE, NA_STYLE, SCIENTIFIC, STYLES

# Fixed so that two builds with the same inputs are byte-identical.
DOCUMENT_DATE = _dt.datetime(2010, 1, 1)
LAYOUTS = {sheet.name: sheet for sheet in SHEETS.values()}  # print area, column widths by sheet


class Worksheet(xlsxwriter.worksheet.Worksheet):
    """XlsxWriter's worksheet, writing each number cell with its shortest exact digits (repr),
    as Excel writes 17: XlsxWriter's 16 would move a 17-digit input, and a scroll bar's helper
    position, by a unit of the last place, so the cached values would not be what the cells
    compute from the file.

    It also remembers, per process, the text XlsxWriter stores for each plain formula (one it
    keeps as a normal formula: not dynamic-array, not ``{...}``): its checks and rewrites
    (``_has_dynamic_function``, ``_prepare_formula``, regexes over the whole text) were ~30 % of
    writing a workbook, and a class set's workbooks all have the same formula texts. The text
    depends only on the formula and the workbook's ``use_future_functions``; every other case,
    and every first sight of a formula, is XlsxWriter's own code."""

    _stored: dict[tuple[str, bool], str] = {}  # (formula, use_future_functions) -> stored text
    _STORED_MAX = 100_000  # a bound, for processes that write many different formulas

    def _write_formula(self, row, col, formula, cell_format=None, value=0):
        key = (formula, self.use_future_functions)
        stored = self._stored.get(key)
        if stored is None:
            error = super()._write_formula(row, col, formula, cell_format, value)
            cell = self.table.get(row, {}).get(col) if error == 0 else None
            if type(cell) is xlsxwriter.worksheet.CellFormulaTuple and len(self._stored) < self._STORED_MAX:
                self._stored[key] = cell.formula
            return error
        # XlsxWriter's _write_formula for a plain formula, with its stored text known
        if self._check_dimensions(row, col):
            return -1
        if self.constant_memory and row > self.previous_row:
            self._write_single_row(row)
        self.table[row][col] = xlsxwriter.worksheet.CellFormulaTuple(stored, cell_format, value)
        return 0

    def _xml_number_element(self, number, attributes=[]) -> None:  # noqa: B006 (XlsxWriter's)
        text = repr(float(number))
        text = text[:-2] if text.endswith(".0") else text
        attr = "".join(f' {key}="{self._escape_attributes(value)}"' for key, value in attributes)
        self.fh.write(f"<c{attr}><v>{text}</v></c>")


def write(sheets: list[Sheet], target, vba_modules: dict[str, str] | None = None,
          properties: dict[str, str | int] | None = None) -> None:
    """Write `sheets` with XlsxWriter to a path or a binary file object (no form controls:
    controls.add_controls adds them); with `vba_modules` (name -> source), the VBA project too;
    `properties` in the custom document properties."""
    wb = xlsxwriter.Workbook(target, {"in_memory": True})
    if vba_modules is not None:
        documents = {"ThisWorkbook": "workbook"}
        documents.update({f"Sheet{i + 1}": "worksheet" for i in range(len(sheets))})
        wb.add_vba_project(io.BytesIO(vba.build_vba_project(vba_modules, document_modules=documents)),
                           is_stream=True)
        wb.set_vba_name("ThisWorkbook")
    wb.set_properties({"title": sheets[0].texts["workbook"]["title"], "created": DOCUMENT_DATE})
    for key, value in (properties or {}).items():
        wb.set_custom_property(key, value)
    formats = {key: wb.add_format(spec) for key, spec in STYLES.items()}
    for i, sheet in enumerate(sheets):
        ws = wb.add_worksheet(sheet.name, worksheet_class=Worksheet)
        if vba_modules is not None:
            ws.set_vba_name(f"Sheet{i + 1}")
        _write_sheet(wb, ws, sheet, formats)
    wb.close()


def _write_sheet(wb, ws, sheet: Sheet, formats: dict) -> None:
    """One sheet: its columns and rows, cells, array blocks, names, conditional formats,
    charts and print setup, in the order XlsxWriter numbers its formats."""
    layout = LAYOUTS[sheet.name]
    widths = dict(layout.column_widths)
    for col, width in sheet.column_widths.items():  # the numbers' own
        widths[col] = max(widths.get(col, DEFAULT_WIDTH), width)
    for col, width in sorted(fit_texts(sheet, widths, layout.print_area).items()):
        ws.set_column(f"{col}:{col}", width)
    for row, height in sorted(sheet.row_heights.items()):
        ws.set_row(row, height)
    _write_cells(ws, sheet, formats)
    for block in sheet.arrays:
        _write_array(ws, block, formats[block.style])
        if block.style == "check":
            for value, colour in CHECK_COLOURS.items():
                ws.conditional_format(block.span, {"type": "cell", "criteria": "==", "value": value,
                                                   "format": wb.add_format({"font_color": colour})})
    for name, ref in sheet.defined_names.items():
        wb.define_name(name, f"={ref}")
    for span in sheet.na_ranges:
        ws.conditional_format(span, {"type": "errors", "format": wb.add_format(NA_STYLE)})
    for span in sheet.scientific:  # a method's growth in a column of 0.000 numbers
        ws.conditional_format(span, {"type": "cell", "criteria": "not between", "minimum": -LARGE,
                                     "maximum": LARGE, "format": wb.add_format(SCIENTIFIC)})
    charts.add(wb, ws, sheet)
    ws.print_area(layout.print_area)
    ws.set_landscape()
    ws.fit_to_pages(1, 1)


def _write_cells(ws, sheet: Sheet, formats: dict) -> None:
    """Each cell: a formula with its cached value, an empty styled cell, a text or a number."""
    for cell in sheet.cells:
        fmt = formats.get(cell.style)
        if cell.is_formula:
            ws.write_formula(cell.row, cell.col, cell.content, fmt, cell.value)
        elif cell.content is None:
            ws.write_blank(cell.row, cell.col, None, fmt)
        elif isinstance(cell.content, str):
            ws.write_string(cell.row, cell.col, cell.content, fmt)
        else:
            ws.write_number(cell.row, cell.col, cell.content, fmt)


def _write_array(ws, block, fmt) -> None:
    """One Ctrl-Shift-Enter block with every cell's cached value.

    XlsxWriter's write_array_formula caches the top-left value and pads the block's other cells
    with 0; writing those cells again with write_number replaces the 0 by their value. The file
    then has the shape Excel saves: the formula with its ref range in the first cell, values in
    the others.
    """
    values = block.values
    r0, c0 = rc(block.first)
    first = values[0, 0]
    ws.write_array_formula(block.span, block.formula, fmt, first if isinstance(first, str) else float(first))
    for i in range(values.shape[0]):
        for j in range(values.shape[1]):
            if i or j:
                ws.write_number(r0 + i, c0 + j, float(values[i, j]), fmt)
