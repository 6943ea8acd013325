"""The runnable examples under examples/ still run and write what they say."""
from __future__ import annotations

import subprocess
import sys
from pathlib import Path

from workbooks import cached

from xlbuild.core.layout import MASS_SPRING as L
from xlbuild.core.studies import studies

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def test_figure3_example(tmp_path):
    subprocess.run([sys.executable, str(EXAMPLES / "figure3.py")], cwd=tmp_path, check=True,
                   capture_output=True, timeout=60)
    values = cached(tmp_path / "figure3.xlsx")[L.name]
    assert tuple(values[L.cells[n]] for n in ("m", "c", "k", "u0")) == (1.9, 0.4, 51, 5)


def test_parameter_studies_example(tmp_path):
    """One workbook per study of templates/studies.toml, named after it, holding its inputs (the
    captions' k = 8 of figure 13 (a) and c = 0 of 14 (b); test_paper_figures.py checks the rest
    of the list against the paper)."""
    subprocess.run([sys.executable, str(EXAMPLES / "parameter_studies.py"), str(tmp_path)],
                   check=True, capture_output=True, timeout=120)
    books = sorted(p.name for p in tmp_path.glob("*.xlsx"))
    assert books == sorted(f"{name}.xlsx" for name in studies())
    assert len(books) == 7 and books[0].startswith("figure13a")
    assert cached(tmp_path / "figure13a_k8.xlsx")[L.name][L.cells["k"]] == 8
    assert cached(tmp_path / "figure14b_c0.xlsx")[L.name][L.cells["c"]] == 0
