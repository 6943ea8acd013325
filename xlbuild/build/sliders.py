"""Which scroll bars a workbook has, their ranges for one build, and the formulas that scale
them (read from templates/controls.toml).

A form control can only hold an integer position in 0..30000 in its linked ("helper") cell, so
the parameter cell becomes a formula, value = position / divisor + offset (C4 = L41/10, as the
paper's VBA divides by 10). The helper starts at the exact position of the build's value, which
need not be a whole number: the value a teacher asked for is what the sheet shows until a
student moves the bar.
"""
from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass

from ..core.layout import SHEETS
from ..core.templates import TEMPLATES
from .controls import ScrollBar

LIMIT = 30000  # the largest position Excel allows
# A bar holds a typed value when its position gives it back to 12 significant digits. For m, c
# and k that is to the last bit, or one unit of the last place where /10 cannot hit it; a bar
# shifted for negative values (u0 = (L44-100)/10) resolves about ulp(100)/10 = 1.4e-15 and
# cannot hold 1e-200 at all, which would become 0.
HOLDS = 1e-12


def _load() -> tuple[dict, dict]:
    """The bars by sheet key and name, in helper-row order, and the Animation button."""
    with open(TEMPLATES / "controls.toml", "rb") as f:
        raw = tomllib.load(f)
    button = raw.pop("animation_button")
    return raw, button


SPEC, BUTTON = _load()


@dataclass(frozen=True)
class Slider:
    """One scroll bar of one build: the cell it drives and how positions map to values."""

    key: str
    label: str
    cell: str  # the parameter cell, e.g. "C4"
    helper: str  # the linked cell holding the position, e.g. "L41"
    anchor: str  # the cells the bar covers
    divisor: float  # value = (position + shift) / divisor
    shift: int  # a whole number of positions: min < 0 puts position 0 at the bar's minimum
    pmin: int
    pmax: int
    position: float  # the helper's starting content
    rows: bool = False  # a table-row bar: the value is the row's time
    holds: bool = True  # False: no position gives the value back (see HOLDS)

    def formula(self, rows_span: str = "", sheet: str = "") -> str:
        """The parameter cell's formula, e.g. '=L41/10', '=(L44-100)/10', '=L43*10'; with
        `sheet`, for a cell on another sheet than the helper: '=Numerics!R4/2000'."""
        helper = f"{sheet}!{self.helper}" if sheet else self.helper
        if self.rows:
            return f"=INDEX({rows_span},{helper}+1)"
        pos = f"({helper}{self.shift:+d})" if self.shift else helper
        if self.divisor == 1:
            return f"={helper}{self.shift:+d}" if self.shift else f"={helper}"
        if self.divisor > 1:
            return f"={pos}/{self.divisor:g}"
        return f"={pos}*{1 / self.divisor:g}"

    def value(self) -> float:
        """What the parameter formula computes at the starting position (IEEE, as a sheet does)."""
        return scaled(self.position, self.divisor, self.shift)

    @property
    def start(self) -> int:
        """The bar's own starting position: the helper's, rounded into the bar's range."""
        return max(self.pmin, min(self.pmax, round(self.position)))


def scaled(position: float, divisor: float, shift: int) -> float:
    """What the parameter formula computes from a helper position (IEEE, as a sheet does)."""
    pos = position + shift if shift else position
    return pos if divisor == 1 else pos / divisor if divisor > 1 else pos * (1 / divisor)


def exact_position(value: float, divisor: float, shift: int) -> float:
    """The helper position whose scaled value is `value` itself, bit for bit: a whole number when
    one does (the value is on the bar's grid), else the nearest double that does, else the
    closest there is. Never a neighbouring grid value: the sheet holds what was typed."""
    guess = value * divisor - shift
    candidates = [float(round(guess)), guess]
    up = down = guess
    for _ in range(8):
        up, down = math.nextafter(up, math.inf), math.nextafter(down, -math.inf)
        candidates += [up, down]
    for p in candidates:
        if scaled(p, divisor, shift) == value:
            return p
    return min(candidates[1:], key=lambda p: abs(scaled(p, divisor, shift) - value))


def plan(sheet_key: str, values: dict[str, float]) -> list[Slider]:
    """The sheet's sliders for a build whose controlled values are `values` (key -> value; a
    'rows' slider takes the row index, over the sheet's table). Ranges widen to include each
    value. Where each goes is the layout's: the cell it drives, the range it covers, its row of
    the helper block."""
    spec, layout = SPEC[sheet_key], SHEETS[sheet_key]
    helpers = layout.tables["helpers"]
    keys = list(spec)
    if len(keys) > helpers.rows:
        raise ValueError(f"layout.toml: {sheet_key}.helpers has {helpers.rows} rows for "
                         f"{len(keys)} scroll bars")
    missing = [k for k in keys if k not in layout.scroll_bars or k not in layout.cells]
    if missing:
        raise ValueError(f"layout.toml: no cell or scroll_bars range for {sheet_key} {missing}")
    out = []
    for i, key in enumerate(keys):
        s = spec[key]
        cell, anchor, helper = layout.cells[key], layout.scroll_bars[key], helpers.cell("position", i)
        v = values[key]
        if s.get("rows"):
            n = layout.tables["table"].rows
            out.append(Slider(key, s.get("label", ""), cell, helper, anchor, 1, 0, 0, n - 1, float(v),
                              rows=True))
            continue
        lo, hi = min(s["min"], v), max(s["max"], v)
        divisor = 1 / s["step"]
        divisor = round(divisor) if divisor >= 1 else divisor
        while (hi - lo) * divisor > LIMIT:
            divisor /= 10
        if s.get("positive"):  # refine the step when the value is below it, room permitting
            while v < 1 / divisor and (hi - lo) * divisor * 10 <= LIMIT:
                divisor *= 10
        shift = math.floor(lo * divisor + 1e-9) if lo < 0 else 0
        pmin = max(math.ceil(lo * divisor - shift - 1e-9), 1 if s.get("positive") else 0)
        pmax = min(math.floor(hi * divisor - shift + 1e-9), LIMIT)
        position = exact_position(v, divisor, shift)
        got = scaled(position, divisor, shift)
        holds = got == v or abs(got - v) <= HOLDS * abs(v)
        out.append(Slider(key, s["label"], cell, helper, anchor, divisor, shift, pmin, pmax,
                          position, holds=holds))
    return out


def put(sheet, sheet_key: str, values: dict[str, float]) -> dict[str, Slider]:
    """Write a sheet's helper block (title, a label and a position per bar), list its scroll
    bars in ``sheet.scroll_bars``, and return the sliders by key; the parameter cells
    themselves are the sheet module's to write, with ``Slider.formula`` and ``Slider.value``.

    A value no position can hold (a shifted bar absorbs 1e-200 into its offset) gets no bar:
    it is left out of the result, its cell holds the typed value, and its key is listed in
    ``sheet.unbarred`` for the CLI to say so; the other bars keep their rows."""
    cells, helpers = SHEETS[sheet_key].cells, SHEETS[sheet_key].tables["helpers"]
    plan_ = plan(sheet_key, values)
    kept = [s for s in plan_ if s.holds]
    sheet.unbarred.extend(s.key for s in plan_ if not s.holds)
    words = sheet.texts["sliders"]
    sheet.put(cells["helper_title"], words["title"].format(limit=LIMIT), style="label_left")
    if "helper_note" in cells:
        sheet.put(cells["helper_note"], words["note"], style="text")
    for i, s in enumerate(plan_):
        if s.holds:
            word = SPEC[sheet_key][s.key].get("word")
            sheet.put(helpers.cell("label", i), words[word] if word else s.label, style="label")
            sheet.put(s.helper, s.position, style="helper")
    sheet.scroll_bars.extend(
        ScrollBar(sheet.name, s.anchor, s.helper, s.pmin, s.pmax, 1, max(1, (s.pmax - s.pmin) // 20),
                  s.start, True, alternative_text(s, sheet.texts)) for s in kept)
    return {s.key: s for s in kept}


def alternative_text(s: Slider, texts) -> str:
    """What a screen reader says of bar `s`, in the language of `texts`: what it sets, and its
    range in the parameter's own values ("Scroll bar for the mass m (kg), from 0.1 to 20")."""
    say = texts["controls"]
    if s.rows:
        return say["rows_bar"].format(what=say[s.key])
    point = texts["workbook"]["decimal"]
    low, high = (f"{scaled(p, s.divisor, s.shift):g}".replace(".", point) for p in (s.pmin, s.pmax))
    return say["scroll_bar"].format(what=say[s.key], low=low, high=high)
