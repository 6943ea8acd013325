"""Text from strangers as xlbuild writes it into a CSV a teacher opens in a spreadsheet: a cell
that a spreadsheet would take for a formula, even behind white space, is written as text."""
from __future__ import annotations

import csv
import io

import pytest

from xlbuild.core.strangers import csv_bytes, csv_cell, printable, uncell

FORMULAS = ["=1+2", "+A1", "-cmd", "@SUM(A1)", "\t=1+2", "\r=1+2", "\xa0=1+2", "\n+A1", " @x", "  =A1"]
KEPT = ["Ana Silva", "-2.3", " -2.3", "+1", "\n+1", "1e5", "a=b", "", "O'Brien"]  # numbers stay numbers


@pytest.mark.parametrize("text", FORMULAS)
def test_a_formula_behind_white_space_is_written_as_text(text):
    for clean in (False, True):
        data = csv_bytes(["name"], [[text]], clean=clean).decode("utf-8-sig")
        (cell,), = list(csv.reader(io.StringIO(data)))[1:]
        assert cell.startswith("'"), (text, clean, cell)
        if clean:
            assert "\n" not in cell and "\r" not in cell
        assert uncell(cell) == (printable(text) if clean else text)


@pytest.mark.parametrize("text", KEPT)
def test_names_and_numbers_are_kept_as_they_are(text):
    assert csv_cell(text) == text
