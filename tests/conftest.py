"""Shared fixtures: the `formulas` engine loaded once per run (loading costs ~20 s)."""
from __future__ import annotations

import formulas
import pytest
from workbooks import build


@pytest.fixture(scope="session")
def engine(tmp_path_factory):
    """(path, model) of the default workbook loaded into the `formulas` engine."""
    path = build(tmp_path_factory.mktemp("engine"), name="engine.xlsx")
    return path, formulas.ExcelModel().loads(str(path)).finish()
