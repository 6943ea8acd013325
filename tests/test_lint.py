"""The code passes the linter the project is configured with (pyproject.toml, [tool.ruff])."""
from __future__ import annotations

import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]


def test_ruff_finds_nothing():
    run = subprocess.run([sys.executable, "-m", "ruff", "check", "--no-cache", str(REPO)],
                         capture_output=True, text=True, timeout=120, cwd=REPO)
    assert run.returncode == 0, run.stdout + run.stderr


def test_ruff_would_find_an_unused_import(tmp_path):
    """The check can fail: the same configuration flags a file with an unused import."""
    bad = tmp_path / "bad.py"
    bad.write_text("import os\n")
    run = subprocess.run([sys.executable, "-m", "ruff", "check", "--no-cache", "--config",
                          str(REPO / "pyproject.toml"), str(bad)],
                         capture_output=True, text=True, timeout=120)
    assert run.returncode == 1 and "F401" in run.stdout, run.stdout + run.stderr
