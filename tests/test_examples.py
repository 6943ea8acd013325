"""The runnable examples under examples/ still run and write what they say."""
from __future__ import annotations

import subprocess
import sys
from pathlib import Path

from workbooks import cached

from xlbuild.core.layout import MASS_SPRING as L

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def test_figure3_example(tmp_path):
    subprocess.run([sys.executable, str(EXAMPLES / "figure3.py")], cwd=tmp_path, check=True,
                   capture_output=True, timeout=60)
    values = cached(tmp_path / "figure3.xlsx")[L.name]
    assert tuple(values[L.cells[n]] for n in ("m", "c", "k", "u0")) == (1.9, 0.4, 51, 5)


def test_parameter_studies_example(tmp_path):
    subprocess.run([sys.executable, str(EXAMPLES / "parameter_studies.py"), str(tmp_path)],
                   check=True, capture_output=True, timeout=120)
    books = sorted(p.name for p in tmp_path.glob("*.xlsx"))
    assert len(books) == 6 and books[0].startswith("figure13a")
    assert cached(tmp_path / "figure13a_stiffness_k8.xlsx")[L.name][L.cells["k"]] == 8
    assert cached(tmp_path / "figure14b_no_damping_c0.xlsx")[L.name][L.cells["c"]] == 0
