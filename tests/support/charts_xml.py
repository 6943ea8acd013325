"""Reading charts back from a workbook's package: series ranges, caches, axes, anchors."""
from __future__ import annotations

import re
import zipfile
from pathlib import Path
from xml.etree import ElementTree as ET

NS = {
    "c": "http://schemas.openxmlformats.org/drawingml/2006/chart",
    "a": "http://schemas.openxmlformats.org/drawingml/2006/main",
    "xdr": "http://schemas.openxmlformats.org/drawingml/2006/spreadsheetDrawing",
    "r": "http://schemas.openxmlformats.org/officeDocument/2006/relationships",
}


def _cache(ref) -> tuple[str, dict[int, float], int]:
    f = ref.find("c:f", NS).text
    cache = ref.find("c:numCache", NS)
    count = int(cache.find("c:ptCount", NS).get("val"))
    pts = {int(p.get("idx")): float(p.find("c:v", NS).text) for p in cache.findall("c:pt", NS)}
    return f, pts, count


def charts(path: Path) -> dict[str, dict]:
    """Chart title -> {series: [{name, x, y, x_cache, y_cache, count}], axes: [{min, max}],
    size_emu: (cx, cy), plot_layout: {x, y, w, h}} for every chart in the package."""
    out = {}
    with zipfile.ZipFile(path) as z:
        names = sorted(n for n in z.namelist() if re.fullmatch(r"xl/charts/chart\d+\.xml", n))
        sizes = _sizes(z)
        for n in names:
            root = ET.fromstring(z.read(n))
            title = "".join(t.text or "" for t in root.find("c:chart/c:title", NS).iter(f"{{{NS['a']}}}t"))
            series = []
            for ser in root.iter(f"{{{NS['c']}}}ser"):
                fx, cx, count = _cache(ser.find("c:xVal/c:numRef", NS))
                fy, cy, _ = _cache(ser.find("c:yVal/c:numRef", NS))
                name = ser.find("c:tx/c:v", NS)
                series.append(dict(name=name.text if name is not None else None, x=fx, y=fy,
                                   x_cache=cx, y_cache=cy, count=count))
            axes = []
            for ax in root.iter(f"{{{NS['c']}}}valAx"):
                sc = ax.find("c:scaling", NS)
                axes.append({k: float(sc.find(f"c:{k}", NS).get("val")) for k in ("min", "max")
                             if sc.find(f"c:{k}", NS) is not None})
            lay = root.find("c:chart/c:plotArea/c:layout/c:manualLayout", NS)
            layout = None if lay is None else {
                k: float(lay.find(f"c:{k}", NS).get("val")) for k in ("x", "y", "w", "h")}
            out[title] = dict(series=series, axes=axes, size_emu=sizes.get(n), plot_layout=layout,
                              anchor=_anchors(z).get(n))
    return out


def _drawing_rels(z) -> dict[str, str]:
    """chart part -> (drawing part, rId)."""
    rels = {}
    for n in z.namelist():
        m = re.fullmatch(r"xl/drawings/_rels/(drawing\d+\.xml)\.rels", n)
        if m:
            for rel in ET.fromstring(z.read(n)):
                target = rel.get("Target").replace("../", "xl/")
                rels[target] = (f"xl/drawings/{m.group(1)}", rel.get("Id"))
    return rels


EMU_PER_PX = 9525
DEFAULT_COL_PX, DEFAULT_ROW_PX = 64, 20


def _chart_anchors(z):
    """(chart part, its drawing's two-cell anchor element) for every chart in the package."""
    for chart, (drawing, rid) in _drawing_rels(z).items():
        for anchor in ET.fromstring(z.read(drawing)):
            chart_el = anchor.find(".//c:chart", NS)
            if chart_el is not None and chart_el.get(f"{{{NS['r']}}}id") == rid:
                yield chart, anchor.find("xdr:from", NS), anchor.find("xdr:to", NS)


def _g(e, k: str) -> int:
    return int(e.find(f"xdr:{k}", NS).text)


def _anchors(z) -> dict[str, tuple[int, int, int, int]]:
    """chart part -> (from col, from row, to col, to row), zero-based, of its drawing anchor."""
    return {chart: (_g(fr, "col"), _g(fr, "row"), _g(to, "col"), _g(to, "row"))
            for chart, fr, to in _chart_anchors(z)}


def _sizes(z) -> dict[str, tuple[int, int]]:
    """chart part -> (width, height) in EMU from its two-cell anchor, over default-size cells."""
    out = {}
    for chart, fr, to in _chart_anchors(z):
        cx = ((_g(to, "col") - _g(fr, "col")) * DEFAULT_COL_PX * EMU_PER_PX
              + _g(to, "colOff") - _g(fr, "colOff"))
        cy = ((_g(to, "row") - _g(fr, "row")) * DEFAULT_ROW_PX * EMU_PER_PX
              + _g(to, "rowOff") - _g(fr, "rowOff"))
        out[chart] = (cx, cy)
    return out
