"""The paper's sheet 2, TimeState: rotation matrices and the MMULT projection (paper section 6).

Placeholder until the TimeState issue lands: the sheet exists so that references to
Sheets(2) (the paper's Animation macro) have a target.
"""
from __future__ import annotations

from ..params import Params
from . import Sheet

NAME = "TimeState"


def build(p: Params, mass_spring: Sheet) -> Sheet:
    """All cells of TimeState for parameters `p`, given the built MassSpring sheet."""
    return Sheet(NAME)
