"""A scroll bar's helper position gives back the value typed on the command line (issue 9):
never a neighbouring value of the bar's grid, whatever the number of digits typed."""
from __future__ import annotations

import math
import random

import pytest

from xlbuild.build import sliders

DEFAULTS = {"m": 5.1, "c": 2.3, "k": 250, "u0": 1.9, "v0": 1.6, "time": 500}
RANGES = {"m": (0.001, 1000), "c": (0, 1000), "k": (0.001, 100000), "u0": (-100, 100),
          "v0": (-1000, 1000)}


def bar(key: str, value: float) -> sliders.Slider:
    return next(s for s in sliders.plan("mass_spring", dict(DEFAULTS, **{key: value}))
                if s.key == key)


@pytest.mark.parametrize("key", list(RANGES))
def test_typed_values_come_back_to_their_last_place(key):
    """m, c, k to the last bit or one unit of the last place; u0 and v0, whose bars are shifted
    by (position − 100)/10, to the shift's resolution: ulp(|shift|)/divisor, about 1.4e-15."""
    rng = random.Random(key)
    lo, hi = RANGES[key]
    exact = 0
    for _ in range(2000):
        v = float(f"{rng.uniform(lo, hi):.{rng.randint(1, 17)}g}")
        v = min(max(v, lo), hi)
        s = bar(key, v)
        if s.shift:
            assert abs(s.value() - v) <= 2 * math.ulp(max(-s.shift, s.position)) / s.divisor, (v, s)
        else:
            assert abs(s.value() - v) <= 2.3e-16 * abs(v), (v, s)
        assert s.holds or abs(v) < 1e-3, (v, s)
        exact += s.value() == v
    assert exact >= 1000  # most hit the typed double exactly


@pytest.mark.parametrize("key,value,position", [("m", 5.1, 51), ("c", 2.3, 23), ("k", 250, 2500),
                                                ("u0", 1.9, 119), ("v0", -1.6, 184)])
def test_a_value_on_the_grid_gets_a_whole_position(key, value, position):
    s = bar(key, value)
    assert s.position == position and s.value() == value and s.start == position


@pytest.mark.parametrize("key,value", [("c", 1e-11), ("m", 5.1000000001), ("c", 1.999999998)])
def test_a_value_off_the_grid_is_not_moved_onto_it(key, value):
    s = bar(key, value)
    assert s.position != round(s.position)
    assert abs(s.value() - value) <= 2.3e-16 * value


def test_a_value_below_a_shifted_bars_resolution_gets_no_bar():
    assert not bar("u0", 1e-200).holds  # (position − 100)/10 cannot give 1e-200
    assert bar("c", 1e-200).holds  # an unshifted bar can: position 1e-199
