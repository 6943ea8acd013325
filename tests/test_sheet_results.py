"""Sheet builders hand on typed results: what charts, controls and the CLI read is an attribute,
and a missing piece is an error, never an empty default (issue 11)."""
from __future__ import annotations

import dataclasses

import pytest

from xlbuild.build import charts, workbook
from xlbuild.build.sheets import Sheet
from xlbuild.build.sheets.mass_spring import MassSpringSheet
from xlbuild.build.sheets.numerics import NumericsSheet
from xlbuild.build.sheets.time_state import TimeStateSheet
from xlbuild.core import texts


def test_the_builders_return_their_sheets_types():
    ms, ts, nu = workbook.build()
    assert isinstance(ms, MassSpringSheet) and isinstance(ts, TimeStateSheet)
    assert isinstance(nu, NumericsSheet)
    assert ms.t.shape == ms.u.shape == ms.energy.total.shape == (501,)
    assert ts.projection.shape == (501, 3)
    assert nu.marches.keys() == {"euler", "euler_cromer", "rk4"}
    assert all(m.u.shape == m.energy.shape == (501,) for m in nu.marches.values())
    assert len(nu.marches["rk4"].stages) == 4
    assert {b.link for b in ms.scroll_bars} >= {"L41", "L46"} and ts.scroll_bars
    assert [b.link for b in nu.scroll_bars] == ["R4"]  # Δt's, on Numerics
    assert ts.arrays and ms.na_ranges and ts.na_ranges and not nu.na_ranges


def test_a_missing_piece_is_an_error():
    fields = {f.name for f in dataclasses.fields(MassSpringSheet)} - {
        f.name for f in dataclasses.fields(Sheet)}
    required = {f.name for f in dataclasses.fields(MassSpringSheet)
                if f.name in fields and f.default is dataclasses.MISSING}
    assert {"params", "t", "u", "v", "energy", "warning"} <= required
    with pytest.raises(TypeError):
        Sheet("MassSpring").result(MassSpringSheet, params=None)  # t, u, v … not given


def test_a_chart_of_a_sheet_without_its_data_fails_loudly():
    """A TimeState chart asked of a plain Sheet is an AttributeError, not a silent skip."""
    import io

    import xlsxwriter

    wb = xlsxwriter.Workbook(io.BytesIO(), {"in_memory": True})
    ws = wb.add_worksheet("TimeState")
    with pytest.raises(AttributeError):
        charts.add(wb, ws, Sheet("TimeState", texts.EN))
