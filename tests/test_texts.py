"""Every text a built workbook shows comes from templates/ data (issue 12, item 6), so that a
translation is one more data file: cell texts, the texts inside formulas, chart titles, axis
titles and series names, and the controls' alternative texts, of the finished workbook, the
.xlsm and the exercise, each match a string of some templates/*.toml (its placeholders such as
{limit} standing for anything).
"""
from __future__ import annotations

import re
import tomllib
from pathlib import Path

import pytest
from shown import REFERENCES, literals, pattern, shown_texts, stray_texts, strings

from xlbuild.build import exercise, workbook
from xlbuild.classroom import classset
from xlbuild.core.params import Params

TEMPLATES = Path(__file__).resolve().parents[1] / "templates"


def template_patterns() -> list[re.Pattern]:
    """Each string of every templates/**/*.toml as a pattern: {name} matches any text."""
    out = []
    for path in sorted(TEMPLATES.rglob("*.toml")):
        with open(path, "rb") as f:
            out += [pattern(s) for s in strings(tomllib.load(f))]
    return out


@pytest.fixture(scope="module")
def books(tmp_path_factory):
    folder = tmp_path_factory.mktemp("texts")
    out = {}
    for name, data in (("finished.xlsx", workbook.package(workbook.build(Params()))),
                       ("finished.xlsm", workbook.package(workbook.build(Params(c=107.1)), True)),
                       ("exercise.xlsm", exercise.package(exercise.build(Params()), True))):
        (folder / name).write_bytes(data)
        out[name] = folder / name
    job = classset.Job(Params(m=2), "s1", "Ada Lovelace", 0, None, False, str(folder / "class.xlsx"))
    classset.build_one(job)  # a class set's workbook: its "Prepared for" line
    out["class.xlsx"] = folder / "class.xlsx"
    return out


def test_the_text_reader_reads_texts(books):
    """The harness: it finds a label, a formula's text, a chart title and an alt text."""
    texts = shown_texts(books["finished.xlsm"])
    assert {"Parameters", "over-damped", "Time–displacement",
            "Scroll bar for the mass m (kg), from 0.1 to 20"} <= texts
    assert len(shown_texts(books["exercise.xlsm"])) > 80
    assert "Prepared for Ada Lovelace (id s1)" in shown_texts(books["class.xlsx"])
    assert literals('=IF(A1="",NA(),"a ""b"" c")') == ["", 'a "b" c']
    patterns = template_patterns()  # and a text the templates lack is one the test reports
    assert any(p.fullmatch("Scroll-bar positions (0–30000)") for p in patterns)
    assert not any(p.fullmatch("a sentence written in the code") for p in patterns)
    assert REFERENCES.fullmatch("MassSpring!L16, L17, N13:N37") and not REFERENCES.fullmatch("ω and α")


@pytest.mark.parametrize("name", ["finished.xlsx", "finished.xlsm", "exercise.xlsm", "class.xlsx"])
def test_every_text_shown_comes_from_the_templates(books, name):
    stray = stray_texts(books[name], template_patterns())
    assert not stray, stray
