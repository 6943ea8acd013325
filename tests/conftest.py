"""Shared fixtures: the `formulas` engine loaded once per run (loading costs ~20 s); and the
slowest test files first, so that two workers (scripts/test: pytest -n 2 --dist loadfile) end
together rather than one waiting on the sweep at the end."""
from __future__ import annotations

import formulas
import pytest
from workbooks import build

# measured with --durations (README, Tests): the sweep ~5 min, the formulas engine ~4 min, …
SLOWEST_FIRST = ("test_sweep.py", "test_formulas_engine.py", "test_interactivity.py",
                 "test_exercise.py", "test_check.py", "test_lang.py", "test_openxml_audit.py",
                 "test_real_programs.py",
                 "test_time_state.py", "test_paper_figures.py", "test_classset.py", "test_gate.py")


def pytest_collection_modifyitems(items) -> None:
    rank = {name: i for i, name in enumerate(SLOWEST_FIRST)}
    items.sort(key=lambda item: rank.get(item.path.name, len(rank)))  # stable: order kept within


@pytest.fixture(scope="session")
def engine(tmp_path_factory):
    """(path, model) of the default workbook loaded into the `formulas` engine."""
    path = build(tmp_path_factory.mktemp("engine"), name="engine.xlsx")
    return path, formulas.ExcelModel().loads(str(path)).finish()
