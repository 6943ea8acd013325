"""Assemble one workbook from its sheets and write it atomically and reproducibly.

XlsxWriter writes the package; a fixed document date makes identical inputs give identical
bytes. The file appears under its final name only once complete (temporary file, then rename).
"""
from __future__ import annotations

import datetime as _dt
import io
import os
import re
from dataclasses import dataclass, replace
from pathlib import Path

import xlsxwriter
import xlsxwriter.worksheet

from ..core.layout import MASS_SPRING, SHEETS
from ..core.params import Params
from ..core.templates import TEMPLATES
from ..core.texts import EN, Texts
from . import charts, controls, output, sliders, vba
from .sheets import Sheet, col_index, col_name, mass_spring, numerics, rc, time_state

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
    "label_left": {"bold": True},
    "identity": {"bold": True, "font_size": 12, "font_color": "#1F4E79"},  # "Prepared for …"
    "warning": {"bold": True, "font_color": "#C00000"},
    # the array blocks of TimeState: T filled blue (figure 17), the projections
    "rotation": {"num_format": "0.000", "bg_color": "#9DC3E6", "border": 1},
    "projection": {"num_format": "0.00"},
    "axes": {"num_format": "0.00"},
    # Numerics: u, v and RK4's stages, then errors and energies (from 1E-12 to 1E+100)
    "numerics": {"num_format": "0.000"},
    "numerics_small": {"num_format": "0.00E+00"},
    "helper": {"num_format": "0", "font_color": "#7F7F7F", "border": 1, "border_color": "#BFBFBF"},
    # the exercise: a cell the student fills in, the Tasks sheet's texts and its checks
    "todo": {"bg_color": "#FCE4D6", "border": 4, "border_color": "#C65911"},
    "wrap": {"text_wrap": True, "valign": "top"},
    "task": {"bold": True, "text_wrap": True, "valign": "top"},
    "check": {"num_format": '[=1]"✓";[=0]"✗";General', "bold": True, "align": "center",
              "valign": "vcenter", "font_size": 14, "border": 1},
}
# ✓ blue, ✗ vermilion (Okabe–Ito): apart under deuteranopia and protanopia, where green and red
# are not; the symbols differ too, so neither relies on colour alone
CHECK_COLOURS = {1: "#0072B2", 0: "#D55E00"}
NA_STYLE = {"font_color": "#BFBFBF"}  # #N/A chart gaps, shown discreetly
SCIENTIFIC, LARGE = {"num_format": "0.00E+00"}, 1e6  # beyond ±LARGE a 0.000 cell turns 1.23E+08


@dataclass(frozen=True)
class Identity:
    """Whom a class set's workbook is for (issue 13): written to the document's custom
    properties, so that a returned file is matched to its student even when renamed."""

    id: str
    name: str
    seed: int

    def properties(self) -> dict[str, str | int]:
        """The custom properties, by the names `xlbuild check` reads (issue 14)."""
        return {"xlbuild.student_id": self.id, "xlbuild.student_name": self.name,
                "xlbuild.seed": self.seed}


LAYOUTS = {sheet.name: sheet for sheet in SHEETS.values()}  # print area, column widths by sheet
DEFAULT_WIDTH = 8.43  # Excel's default column width, in characters


class _Worksheet(xlsxwriter.worksheet.Worksheet):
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


def build(params: Params | None = None, axes: charts.Axes | None = None,
          time_row: int | None = None, texts: Texts = EN) -> list[Sheet]:
    """The sheets of the workbook for `params` (the paper's figure 2 by default), the t scroll
    bar at `time_row` of the table (by default the last), in `texts`' language."""
    params = params or Params()
    ms = mass_spring.build(params, time_row=time_row, texts=texts)
    ms.axes = axes or charts.Axes()
    nu = numerics.build(ms.params, ms)
    nu.axes = ms.axes
    return [ms, time_state.build(ms.params, ms), nu]


BUTTON = sliders.BUTTON
VBA_SOURCE = TEMPLATES / "vba" / "Animation.bas"


def package(sheets: list[Sheet], macros: bool = False, module: str | None = None,
            identity: Identity | None = None) -> bytes:
    """The .xlsx bytes of `sheets` (.xlsm with `macros`): XlsxWriter's package plus the form
    controls it cannot write as Excel 2010+ stores them; in the .xlsm the Animation button, and
    every scroll bar runs the macro that resets the animation. `module` replaces the Animation
    module's source (the exercise's, which overwrites nothing: no reset, no macro on the bars);
    `identity` marks a class set's file with its student."""
    buf = io.BytesIO()
    write(sheets, buf, macros, module, identity)
    found: list[controls.Control] = [bar for sheet in sheets for bar in sheet.scroll_bars]
    if macros:
        if module is None:
            found = [replace(bar, macro=BUTTON["on_scroll"]) for bar in found]
        say = sheets[0].texts["controls"]
        found.append(controls.Button(MASS_SPRING.name, MASS_SPRING.cells["button"], say["caption"],
                                     BUTTON["macro"], BUTTON["width"], BUTTON["height"],
                                     say["button"].format(caption=say["caption"])))
    return controls.add_controls(buf.getvalue(), found) if found else buf.getvalue()


def animation_macro(sheets: list[Sheet]) -> str:
    """templates/vba/Animation.bas with the layout's sheets, ranges, rows and columns and the
    workbook's own formulas filled in (ResetAnimation puts them back after Animate has
    overwritten them with values)."""
    ms, ts = sheets[0], sheets[1]
    TS = SHEETS["time_state"]
    ms_tab, ts_tab = MASS_SPRING.tables["table"], TS.tables["table"]
    formulas = {
        "time": ms.content(MASS_SPRING.cells["time"]), "flag": ms.content(MASS_SPRING.cells["flag"]),
        **{n: ms.content(ms_tab.cell(n, 0)) for n in ("anim_u", "anim_state_u", "anim_state_v")},
        **{f"anim_{a}": ts.content(ts_tab.cell(f"anim_{a}", 0)) for a in "xyz"},
    }
    missing = [k for k, v in formulas.items() if not isinstance(v, str)]
    if missing:
        raise ValueError(f"no formula for {missing} in the sheets")
    fill = {f"formula_{k}": v.replace('"', '""') for k, v in formulas.items()}
    fill.update(_vba_places(ms_tab, ("t", "u", "v", "anim_u", "anim_state_u", "anim_state_v")))
    fill.update(_vba_places(ts_tab, ("x", "y", "z", "anim_x", "anim_y", "anim_z")))
    for name in ("time", "flag"):
        row, col = rc(MASS_SPRING.cells[name])
        fill.update({f"{name}_cell": MASS_SPRING.cells[name], f"{name}_row": row + 1,
                     f"{name}_col": col + 1})
    for name, tab, first, last in (("tuv", ms_tab, "t", "v"), ("anim_state", ms_tab, "anim_state_u",
                                   "anim_state_v"), ("anim_xyz", ts_tab, "anim_x", "anim_z")):
        a, b = tab.cell(first, 0), tab.cell(last, tab.rows - 1)
        fill.update({name: f"{a}:{b}", f"{name}_first": a, f"{name}_last": b})
    fill["xyz_cols"] = f"{ts_tab.columns['x']}:{ts_tab.columns['z']}"
    fill["anim_xyz_cols"] = f"{ts_tab.columns['anim_x']}:{ts_tab.columns['anim_z']}"
    fill.update(ms=MASS_SPRING.name, ts=TS.name, first_row=ms_tab.first_row, last_row=ms_tab.last_row)
    if (ts_tab.first_row, ts_tab.last_row) != (ms_tab.first_row, ms_tab.last_row):
        raise ValueError("layout.toml: the macro copies TimeState's rows beside MassSpring's")
    return VBA_SOURCE.read_text(encoding="cp1252").format_map(fill)


def _vba_places(tab, names) -> dict:
    """Each column's span ('F13:F513'), first and last cell, and number (Cells(row, 6))."""
    out = {}
    for n in names:
        out.update({n: tab.span(n), f"{n}_first": tab.cell(n, 0), f"{n}_last": tab.cell(n, tab.rows - 1),
                    f"{n}_col": col_index(tab.columns[n]) + 1})
    return out


def write(sheets: list[Sheet], target, macros: bool = False, module: str | None = None,
          identity: Identity | None = None) -> None:
    """Write `sheets` with XlsxWriter to a path or a binary file object (no form controls:
    package() adds them); with `macros`, the VBA project too (`module`: the Animation module's
    source, by default animation_macro's); `identity` in the custom document properties."""
    wb = xlsxwriter.Workbook(target, {"in_memory": True})
    if macros:
        modules = {"Animation": animation_macro(sheets) if module is None else module}
        documents = {"ThisWorkbook": "workbook"}
        documents.update({f"Sheet{i + 1}": "worksheet" for i in range(len(sheets))})
        wb.add_vba_project(io.BytesIO(vba.build_vba_project(modules, document_modules=documents)),
                           is_stream=True)
        wb.set_vba_name("ThisWorkbook")
    wb.set_properties({"title": sheets[0].texts["workbook"]["title"], "created": DOCUMENT_DATE})
    for key, value in (identity.properties() if identity else {}).items():
        wb.set_custom_property(key, value)
    formats = {key: wb.add_format(spec) for key, spec in STYLES.items()}
    for i, sheet in enumerate(sheets):
        ws = wb.add_worksheet(sheet.name, worksheet_class=_Worksheet)
        if macros:
            ws.set_vba_name(f"Sheet{i + 1}")
        layout = LAYOUTS[sheet.name]
        widths = dict(layout.column_widths)
        for col, width in sheet.column_widths.items():  # the numbers' own
            widths[col] = max(widths.get(col, DEFAULT_WIDTH), width)
        widths = fit_texts(sheet, widths, layout.print_area)
        for col, width in sorted(widths.items()):
            ws.set_column(f"{col}:{col}", width)
        for row, height in sorted(sheet.row_heights.items()):
            ws.set_row(row, height)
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
    wb.close()


# A text's width in characters of the column-width unit (Calibri 11's digit, 7 px): Carlito's
# (Calibri's metrics) letters average about 0.85 of a digit, bold and capitals more; a title is
# 14 points. tests/test_lang.py measures the real glyphs.
CHAR_WIDTH, TEXT_MARGIN = 0.9, 0.5
SIZES = {key: spec.get("font_size", 11) / 11 for key, spec in STYLES.items()}
UNWRAPPED = {key for key, spec in STYLES.items() if not spec.get("text_wrap")}
LITERAL = re.compile(r'"([^"]*)"')


def text_width(text: str, style: str | None) -> float:
    """About how many characters of column width `text` takes in `style`."""
    return len(text) * CHAR_WIDTH * SIZES.get(style, 1) + TEXT_MARGIN


def fit_texts(sheet: Sheet, widths: dict[str, float], print_area: str) -> dict[str, float]:
    """`widths` widened where a text would be cut off: a label whose text runs past its cell
    into a neighbour that is not empty (a right-aligned label leftwards, the others rightwards,
    within the print area). The last column the text reaches widens (an empty one it runs
    over, else its own), so the labels beside it keep their places. A formula's text is each
    string its formula can give, so the widest warning fits whatever the scroll bars do. The
    column widths follow the language's longest label."""
    out = dict(widths)
    last = rc(print_area.split(":")[1])[1]
    shown = [c for c in sheet.cells if isinstance(c.content, str) and c.style in UNWRAPPED
             and (not c.content.startswith("=") or '"' in c.content)]  # not a formula with no text
    rows = {c.row for c in shown}
    taken = {(c.row, c.col) for c in sheet.cells if c.row in rows and c.content is not None}
    for block in sheet.arrays:
        first, _, end = block.span.partition(":")
        (r0, c0), (r1, c1) = rc(first), rc(end or first)
        taken |= {(r, c) for r in range(r0, r1 + 1) if r in rows for c in range(c0, c1 + 1)}

    def width(col: int) -> float:
        return out.get(col_name(col), DEFAULT_WIDTH)

    for cell in shown:
        texts = LITERAL.findall(cell.content) if cell.is_formula else [cell.content]
        need = max((text_width(t, cell.style) for t in texts if t), default=0)
        step = -1 if STYLES.get(cell.style, {}).get("align") == "right" else 1
        have, col = width(cell.col), cell.col + step
        while have < need and 0 <= col <= last and (cell.row, col) not in taken:
            have, col = have + width(col), col + step
        if have < need:  # col - step: the last column the text reached
            out[col_name(col - step)] = width(col - step) + need - have
    return out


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


def save(params: Params, path: str | os.PathLike, axes: charts.Axes | None = None,
         macros: bool | None = None) -> Path:
    """Build the workbook for `params` and write it to `path` atomically; return the path.

    `macros` (default: the path ends in .xlsm) adds the Animation button and its VBA project.
    """
    path = Path(path)
    if macros is None:
        macros = path.suffix.lower() == ".xlsm"
    output.write_atomic(path, package(build(params, axes), macros))
    return path
