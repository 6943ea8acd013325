"""The cell styles by key: a sheet names a key (Cell.style), the writer turns each into an
XlsxWriter format, and the text fit reads their font sizes and alignment."""
from __future__ import annotations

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

