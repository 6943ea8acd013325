"""One workbook: its sheets built for the inputs (build), then packaged (package): XlsxWriter's
package from writer.py, the form controls XlsxWriter cannot write (controls), and in the .xlsm
the VBA project and the Animation button; save() writes it atomically.
"""
from __future__ import annotations

import io
import os
from dataclasses import dataclass, replace
from pathlib import Path

from ..core.layout import MASS_SPRING
from ..core.params import Params
from ..core.texts import EN, Texts
from . import charts, controls, output, sliders, writer
from .macros import animation_macro
from .sheets import Sheet, mass_spring, numerics, time_state


@dataclass(frozen=True)
class Identity:
    """Whom a class set's workbook is for: written to the document's custom properties, so that
    a returned file is matched to its student even when renamed."""

    id: str
    name: str
    seed: int

    def properties(self) -> dict[str, str | int]:
        """The custom properties, by the names `xlbuild check` reads."""
        return {"xlbuild.student_id": self.id, "xlbuild.student_name": self.name,
                "xlbuild.seed": self.seed}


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


def package(sheets: list[Sheet], macros: bool = False, module: str | None = None,
            identity: Identity | None = None) -> bytes:
    """The .xlsx bytes of `sheets` (.xlsm with `macros`): XlsxWriter's package plus the form
    controls it cannot write as Excel 2010+ stores them; in the .xlsm the Animation button, and
    every scroll bar runs the macro that resets the animation. `module` replaces the Animation
    module's source (the exercise's, which overwrites nothing: no reset, no macro on the bars);
    `identity` marks a class set's file with its student."""
    buf = io.BytesIO()
    modules = {"Animation": animation_macro(sheets) if module is None else module} if macros else None
    writer.write(sheets, buf, modules, identity.properties() if identity else None)
    found: list[controls.Control] = [bar for sheet in sheets for bar in sheet.scroll_bars]
    if macros:
        if module is None:
            found = [replace(bar, macro=BUTTON["on_scroll"]) for bar in found]
        say = sheets[0].texts["controls"]
        found.append(controls.Button(MASS_SPRING.name, MASS_SPRING.cells["button"], say["caption"],
                                     BUTTON["macro"], BUTTON["width"], BUTTON["height"],
                                     say["button"].format(caption=say["caption"])))
    return controls.add_controls(buf.getvalue(), found) if found else buf.getvalue()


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
