"""One address convention (xlbuild/address.py): A1 text <-> zero-based (row, col)."""
from __future__ import annotations

import pytest

from xlbuild.core import address


@pytest.mark.parametrize("text,rc", [("A1", (0, 0)), ("C4", (3, 2)), ("$C$4", (3, 2)),
                                     ("Z1", (0, 25)), ("AA1", (0, 26)), ("AB513", (512, 27)),
                                     ("XFD1048576", (1048575, 16383))])
def test_rc_and_back(text, rc):
    assert address.rc(text) == rc
    assert address.cell(*rc) == text.replace("$", "")


def test_columns_by_hand():
    """Column letters counted by hand, not by the code under test: A..Z, then AA = 26."""
    letters = [chr(65 + i) for i in range(26)] + ["AA", "AB"]
    assert [address.col_name(i) for i in range(28)] == letters
    assert [address.col_index(c) for c in letters] == list(range(28))


def test_split_absolute_offset():
    assert address.split("$L$41") == ("L", 41)
    assert address.absolute("B513") == "$B$513"
    assert address.offset("H2", 2, 2) == "J4" and address.offset("Z9", 0, 1) == "AA9"


@pytest.mark.parametrize("bad", ["", "C", "4", "C0", "c4", "C4:C5", "AAAA1", " C4", "C4 "])
def test_anything_but_one_cell_is_refused(bad):
    assert not address.is_cell(bad)
    with pytest.raises(ValueError):
        address.rc(bad)
