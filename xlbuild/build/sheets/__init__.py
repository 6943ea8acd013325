"""Sheet modules: each turns parameters into cells, a formula text and its cached value apiece,
and returns a typed result (MassSpringSheet, TimeStateSheet) that charts, controls and the
writer read by attribute: a missing piece is an error, never an empty default."""
from __future__ import annotations

from dataclasses import dataclass, field
from dataclasses import fields as dataclass_fields

from ...core.address import col_index, col_name, rc  # noqa: F401  (the sheet modules' helpers)
from ...core.texts import Texts


@dataclass(frozen=True, slots=True)
class Cell:
    """One cell to write: a number, a text, a formula ('=…') with the value it computes, or None:
    an empty cell with only its style (the exercise's to-do cells)."""

    row: int
    col: int
    content: float | str | None
    value: float | str | None = None  # the cached result of a formula
    style: str | None = None  # a key of styles.STYLES

    @property
    def is_formula(self) -> bool:
        return isinstance(self.content, str) and self.content.startswith("=")


@dataclass
class Sheet:
    """The cells of one worksheet and what the writer adds beside them: scroll bars (and the
    keys of values no bar can hold), Ctrl-Shift-Enter blocks, ranges whose #N/A is shown grey,
    and column widths; `texts` is the workbook's language, which its charts and controls speak."""

    name: str
    texts: Texts
    cells: list[Cell] = field(default_factory=list)
    scroll_bars: list = field(default_factory=list)  # controls.ScrollBar, from sliders.put
    unbarred: list[str] = field(default_factory=list)
    arrays: list = field(default_factory=list)  # sheets.time_state.ArrayFormula
    na_ranges: list[str] = field(default_factory=list)
    scientific: list[str] = field(default_factory=list)  # ranges shown as 1.23E+08 beyond ±1e6
    column_widths: dict[str, float] = field(default_factory=dict)
    defined_names: dict[str, str] = field(default_factory=dict)  # workbook-level name -> cell here
    row_heights: dict[int, float] = field(default_factory=dict)  # zero-based row -> points

    def result(self, cls, **fields):
        """This sheet's cells and parts as a `cls` (a Sheet subclass) with its own `fields`."""
        base = {f.name: getattr(self, f.name) for f in dataclass_fields(Sheet)}
        return cls(**base, **fields)

    def values(self, span: str) -> list:
        """The values a range shows, top to bottom then left to right: a formula's cached value,
        a number, or None for an empty or #N/A cell (what a chart's cache leaves out)."""
        return [None if v is None or isinstance(v, str) else float(v)
                for v in self.cached(span, by_column=True)]

    def cached(self, span: str, by_column: bool = False) -> list:
        """What a range holds as a file caches it, row by row (column by column with
        `by_column`): a number, a text (an error such as '#N/A' included), or None for an empty
        cell."""
        first, _, last = span.partition(":")
        (r0, c0), (r1, c1) = rc(first), rc(last or first)
        grid = self._grid()
        places = [(r, c) for c in range(c0, c1 + 1) for r in range(r0, r1 + 1)] if by_column else \
            [(r, c) for r in range(r0, r1 + 1) for c in range(c0, c1 + 1)]
        cells = (grid.get(place) for place in places)
        return [None if cell is None else cell.value if cell.is_formula else cell.content
                for cell in cells]

    def content(self, ref: str):
        """What cell `ref` holds: a number, a text, or a formula's text."""
        cell = self._grid().get(rc(ref))
        return None if cell is None else cell.content

    def _grid(self) -> dict:
        if len(getattr(self, "_index", ())) != len(self.cells):
            self._index = {(c.row, c.col): c for c in self.cells}
        return self._index

    def put(self, cell: str, content, value=None, style=None) -> None:
        r, c = rc(cell)
        self.cells.append(Cell(r, c, content, value, style))

    def put_labels(self, sheet_key: str, layout) -> None:
        """A sheet's symbols and words (layout.toml [<sheet>.labels], [<sheet>.texts]), each in
        its label style, the words in this sheet's language."""
        for cell, text in {**layout.labels, **self.texts.cell_texts(sheet_key, layout)}.items():
            self.put(cell, text, style=layout.label_style(cell))
