"""Reading for everyone (issue 16, item 3): every chart and every control carries alternative text
in the workbook's language; the colours that carry meaning stay apart under deuteranopia and
protanopia; ✓ and ✗ are two glyphs, not one glyph in two colours.

The colours are read from the package (chart series, the check cells' conditional formats), not
from xlbuild's constants, and simulated with colorspacious (Machado, Oliveira & Fernandes 2009,
severity 100, i.e. dichromacy); their distance is CAM02-UCS ΔE, where 1 is about a just
noticeable difference.
"""
from __future__ import annotations

import itertools
import re
import tomllib
import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path

import numpy as np
import pytest
from colorspacious import cspace_convert, deltaE
from workbooks import in_every_language

from xlbuild.core import texts

LANG_DIR = Path(__file__).resolve().parents[1] / "templates" / "lang"
NS = {"c": "http://schemas.openxmlformats.org/drawingml/2006/chart",
      "a": "http://schemas.openxmlformats.org/drawingml/2006/main",
      "xdr": "http://schemas.openxmlformats.org/drawingml/2006/spreadsheetDrawing",
      "s": "http://schemas.openxmlformats.org/spreadsheetml/2006/main"}
DEFICIENCIES = ("deuteranomaly", "protanomaly")  # at severity 100: deuteranopia, protanopia
MIN_DELTA_E = 15  # two line colours at least this far apart, with normal vision and each deficiency


def _said(lang: str) -> dict:
    with open(LANG_DIR / f"{lang}.toml", "rb") as f:
        return tomllib.load(f)


@pytest.fixture(scope="module")
def books(tmp_path_factory) -> dict[tuple[str, str], Path]:
    return in_every_language(tmp_path_factory.mktemp("access"))


def _parts(path: Path, pattern: str) -> dict[str, str]:
    with zipfile.ZipFile(path) as z:
        return {n: z.read(n).decode("utf-8") for n in z.namelist() if re.fullmatch(pattern, n)}


def alternative_texts(path: Path) -> dict[str, list[str]]:
    """'chart', 'shape' (the DrawingML copy of a control), 'vml' (a control's VML shape),
    'control' (a sheet's <controlPr>) -> the alternative text of each, '' where it has none."""
    out = {"chart": [], "shape": [], "vml": [], "control": []}
    for text in _parts(path, r"xl/drawings/drawing\d+\.xml").values():
        root = ET.fromstring(text)
        for frame in root.iter(f"{{{NS['xdr']}}}graphicFrame"):
            out["chart"].append(frame.find("xdr:nvGraphicFramePr/xdr:cNvPr", NS).get("descr", ""))
        for sp in root.iter(f"{{{NS['xdr']}}}sp"):
            out["shape"].append(sp.find("xdr:nvSpPr/xdr:cNvPr", NS).get("descr", ""))
    for text in _parts(path, r"xl/drawings/vmlDrawing\d+\.vml").values():
        out["vml"] += [re.search(r'\balt="([^"]*)"', shape).group(1) if ' alt="' in shape else ""
                       for shape in re.findall(r"<v:shape\b[^>]*>", text)]
    for text in _parts(path, r"xl/worksheets/sheet\d+\.xml").values():
        out["control"] += [re.search(r'\baltText="([^"]*)"', c).group(1) if "altText=" in c else ""
                           for c in re.findall(r"<controlPr\b[^>]*>", text)]
    return out


@pytest.mark.parametrize("kind", ["finished", "exercise"])
@pytest.mark.parametrize("lang", texts.LANGS)
def test_every_chart_and_control_has_alternative_text_in_its_language(books, lang, kind):
    found = alternative_texts(books[lang, kind])
    charts = _said(lang)["charts"]
    assert sorted(found["chart"]) == sorted(v for k, v in charts.items() if k.endswith("_alt"))
    # seven bars and the Animation button, each in its three places
    assert len(found["shape"]) == len(found["vml"]) == len(found["control"]) == 11
    assert all(found["shape"]) and found["shape"] == found["vml"] == found["control"]
    words = _said(lang)["controls"]
    for alt in found["shape"]:
        assert any(words[key] in alt for key in words if key not in ("scroll_bar", "rows_bar", "button")), alt


def test_the_alternative_text_reader_sees_a_missing_one(books, tmp_path):
    """The harness: a chart whose descr is taken away is reported as ''."""
    src = books["en", "finished"]
    broken = tmp_path / "broken.xlsm"
    with zipfile.ZipFile(src) as z, zipfile.ZipFile(broken, "w") as out:
        for info in z.infolist():
            data = z.read(info)
            if info.filename == "xl/drawings/drawing1.xml":
                data = re.sub(rb' descr="Chart of the displacement[^"]*"', b"", data, count=1)
            out.writestr(info, data)
    assert "" in alternative_texts(broken)["chart"] and "" not in alternative_texts(src)["chart"]


def _rgb(hex_colour: str) -> np.ndarray:
    return np.array([int(hex_colour[i:i + 2], 16) for i in (0, 2, 4)]) / 255


def distance(a: str, b: str) -> float:
    """The smallest CAM02-UCS ΔE of two colours (RRGGBB) seen with normal vision and with each
    deficiency."""
    out = [float(deltaE(_rgb(a), _rgb(b), input_space="sRGB1"))]
    for cvd in DEFICIENCIES:
        space = {"name": "sRGB1+CVD", "cvd_type": cvd, "severity": 100}
        x, y = (np.clip(cspace_convert(_rgb(c), space, "sRGB1"), 0, 1) for c in (a, b))
        out.append(float(deltaE(x, y, input_space="sRGB1")))
    return min(out)


def series_colours(path: Path) -> dict[str, dict[str, str]]:
    """Chart part -> series name -> its line colour (RRGGBB), as the package stores them."""
    out = {}
    for name, text in _parts(path, r"xl/charts/chart\d+\.xml").items():
        root = ET.fromstring(text)
        colours = {}
        for ser in root.iter(f"{{{NS['c']}}}ser"):
            label = ser.find("c:tx//c:v", NS)
            colour = ser.find("c:spPr/a:ln/a:solidFill/a:srgbClr", NS)
            if label is not None and colour is not None:
                colours[label.text] = colour.get("val")
        out[name] = colours
    return out


def test_every_pair_of_curve_colours_stays_apart(books):
    """In each chart, two series of different colours (static blue and animated orange; the
    energies; Euler, Euler–Cromer, RK4 and the exact curve) stay MIN_DELTA_E apart under both
    deficiencies. Same-coloured series (TimeState's grey axes) are told apart by their labels."""
    charts = series_colours(books["en", "finished"])
    assert len(charts) == 7
    close = {}
    for chart, colours in charts.items():
        for (a, ca), (b, cb) in itertools.combinations(colours.items(), 2):
            if ca != cb and distance(ca, cb) < MIN_DELTA_E:
                close[chart, a, b] = round(distance(ca, cb), 1)
    assert not close, close


def _check_colours(path: Path) -> dict[str, str]:
    """The font colour the Tasks sheet's check cells get for 1 and for 0 (their conditional
    formats), from the sheet and styles.xml."""
    styles = ET.fromstring(_parts(path, r"xl/styles\.xml")["xl/styles.xml"])
    dxfs = styles.findall("s:dxfs/s:dxf", NS)
    out = {}
    for text in _parts(path, r"xl/worksheets/sheet\d+\.xml").values():
        for rule in ET.fromstring(text).iter(f"{{{NS['s']}}}cfRule"):
            formula = rule.find("s:formula", NS)
            if rule.get("operator") == "equal" and formula is not None and formula.text in ("0", "1"):
                colour = dxfs[int(rule.get("dxfId"))].find("s:font/s:color", NS).get("rgb")
                out[formula.text] = colour[-6:]
    return out


def test_check_and_cross_are_two_glyphs_in_colours_apart(books):
    path = books["en", "exercise"]
    colours = _check_colours(path)
    assert set(colours) == {"0", "1"} and distance(colours["1"], colours["0"]) >= MIN_DELTA_E
    formats = [f.get("formatCode") for f in ET.fromstring(_parts(path, r"xl/styles\.xml")["xl/styles.xml"])
               .iter(f"{{{NS['s']}}}numFmt")]
    check = [f for f in formats if "✓" in f]
    assert check == ['[=1]"✓";[=0]"✗";General']  # 1 shows ✓, 0 shows ✗: the glyph says it


def test_the_distance_tells_the_old_green_and_red_apart_only_with_normal_vision():
    """The harness: the ✓ green and ✗ red of before issue 16 are far apart with normal vision
    but within MIN_DELTA_E under deuteranopia; a colour is 0 from itself."""
    green, red = "1E7B34", "C00000"
    assert float(deltaE(_rgb(green), _rgb(red), input_space="sRGB1")) > 50
    assert distance(green, red) < MIN_DELTA_E and distance(red, red) == 0
