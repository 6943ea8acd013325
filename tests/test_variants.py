"""Each student's parameters (issue 13, item 3): from (seed, id) alone, inside the config's
ranges and on its steps, in its regime, checked; a roster's columns override them."""
from __future__ import annotations

import math
from pathlib import Path

import pytest

from xlbuild.classroom.variants import draw, load_config, problems, with_overrides
from xlbuild.core import model
from xlbuild.core.errors import VariantError
from xlbuild.core.params import Params

CONFIG = load_config()
IDS = [f"s{i:03d}" for i in range(300)]


def test_the_same_seed_and_id_give_the_same_parameters_whoever_else_is_there():
    first = {i: draw(7, i, CONFIG) for i in IDS[:30]}
    again = {i: draw(7, i, CONFIG) for i in ["new student", *reversed(IDS[:31])]}
    assert all(again[i] == first[i] for i in first)
    assert draw(8, "s000", CONFIG) != draw(7, "s000", CONFIG)
    assert len({(p.m, p.c, p.k, p.u0, p.v0) for p in first.values()}) == 30  # no two the same


def test_every_default_variant_is_in_range_on_its_steps_and_under_damped():
    for i in IDS:
        p = draw(1, i, CONFIG)
        assert problems(p, CONFIG) == [], (i, p, problems(p, CONFIG))
        assert model.regime(p.m, p.c, p.k) is model.Regime.UNDER
        for name, step in (("m", 0.1), ("k", 1), ("u0", 0.1), ("v0", 0.1), ("c", 0.1)):
            x = getattr(p, name) / step
            assert abs(x - round(x)) < 1e-9 and len(repr(getattr(p, name))) <= 6, (name, p)
        assert 1 <= p.m <= 10 and 50 <= p.k <= 400 and (p.u0, p.v0) != (0, 0) and p.dt == 0.04
        zeta = p.c / (2 * math.sqrt(p.m * p.k))
        assert 0.015 < zeta < 0.21, (i, zeta)


def test_overrides_replace_a_drawn_value_an_empty_cell_keeps_it():
    p = draw(1, "s001", CONFIG)
    q = with_overrides(p, {"m": "2.5", "c": "", "k": " ", "dt": "0.02"}, "class.csv row 3")
    assert (q.m, q.c, q.k, q.dt, q.u0) == (2.5, p.c, p.k, 0.02, p.u0)
    with pytest.raises(VariantError, match=r"class.csv row 3: column k: --k \(stiffness\) must be"):
        with_overrides(p, {"k": "-4"}, "class.csv row 3")


def test_problems_name_what_is_wrong():
    assert any("not under-damped" in x for x in problems(Params(c=107.1), CONFIG))
    assert any("outside its scroll bar" in x for x in problems(Params(m=50), CONFIG))
    assert any("too coarse" in x for x in problems(Params(dt=1), CONFIG))
    assert problems(Params(), CONFIG) == []  # figure 2 itself is a fine variant
    # the spring of figure 9 (L0 = 6, S = 1.5, N = 20): its coiled length 0.85·L0 − u must stay
    # above 0 (u < 5.1 m) and its pitch at most S (u ≥ 5.1 − 21·1.5 = −26.4 m)
    wide = Params(m=1, c=0.2, k=50, u0=5, v0=10)  # amplitude √(25 + 100/50) ≈ 5.2 m
    assert any("pass the spring's fixed end" in x for x in problems(wide, CONFIG))
    assert not any("spring" in x for x in problems(Params(m=1, c=0.2, k=50, u0=5, v0=0), CONFIG))


def test_bad_configs(tmp_path):
    path = tmp_path / "c.toml"
    ranges = (Path(__file__).resolve().parents[1] / "templates" / "class.toml").read_text()
    ranges = ranges[ranges.index("[m]"):]
    for text, words in (('regime = "wobbly"', "regime must be one of"),
                        ('regime = "under-damped"\n[m]\nmin = 1', r"\[m\] needs min, max and step"),
                        ("regime = ", "cannot read the config"),
                        ('regime = "under-damped"\nkey_times = "1 s"\n' + ranges, "key_times must be a list"),
                        ('regime = "under-damped"\nkey_times = [-1]\n' + ranges, "key_times must be a list")):
        path.write_text(text)
        with pytest.raises(VariantError, match=words):
            load_config(path)
    path.write_text('regime = "under-damped"\nkey_times = [0.5, 3]\n' + ranges)
    assert load_config(path).key_times == (0.5, 3.0)


def test_a_config_with_no_valid_variant_says_so(tmp_path):
    """ζ from 2 to 3 is over-damped: no draw can be under-damped, and draw says so, not loops."""
    path = tmp_path / "over.toml"
    default = (Path(__file__).resolve().parents[1] / "templates" / "class.toml").read_text()
    assert "min = 0.02\nmax = 0.2" in default
    path.write_text(default.replace("min = 0.02\nmax = 0.2", "min = 2\nmax = 3"))
    with pytest.raises(VariantError, match="no valid parameters"):
        draw(1, "s1", load_config(path))
