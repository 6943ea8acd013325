"""Every text a built workbook shows comes from templates/ data (issue 12, item 6), so that a
translation is one more data file: cell texts, the texts inside formulas, chart titles, axis
titles and series names, and the controls' alternative texts, of the finished workbook, the
.xlsm and the exercise, each match a string of some templates/*.toml (its placeholders such as
{limit} standing for anything).
"""
from __future__ import annotations

import re
import tomllib
import zipfile
from pathlib import Path

import pytest

from xlbuild.build import exercise, workbook
from xlbuild.classroom import classset
from xlbuild.core.params import Params

TEMPLATES = Path(__file__).resolve().parents[1] / "templates"


def _strings(value):
    if isinstance(value, str):
        yield value
    elif isinstance(value, dict):
        for v in value.values():
            yield from _strings(v)
    elif isinstance(value, list):
        for v in value:
            yield from _strings(v)


def template_patterns() -> list[re.Pattern]:
    """Each string of every templates/**/*.toml as a pattern: {name} matches any text."""
    out = []
    for path in sorted(TEMPLATES.rglob("*.toml")):
        with open(path, "rb") as f:
            for s in _strings(tomllib.load(f)):
                parts = re.split(r"\{[A-Za-z_0-9]*\}", s)
                out.append(re.compile(".*".join(re.escape(p) for p in parts), re.S))
    return out


def shown_texts(path: Path) -> set[str]:
    """The texts of a package: shared and inline strings, string literals in formulas, chart
    titles, axis titles and series names, and controls' alternative texts (descr, alt)."""
    out: set[str] = set()
    with zipfile.ZipFile(path) as z:
        for name in z.namelist():
            if not name.endswith((".xml", ".vml")):
                continue
            text = z.read(name).decode("utf-8")
            out.update(re.findall(r"<(?:a:)?t(?: [^>]*)?>([^<]+)</(?:a:)?t>", text))
            for formula in re.findall(r"<f[^>]*>([^<]*)</f>", text):
                out.update(_literals(formula.replace("&quot;", '"')))
            out.update(re.findall(r'<c:tx>\s*<c:v>([^<]+)</c:v>', text))
            out.update(re.findall(r'<c:tx><c:v>([^<]+)</c:v>', text))
            out.update(re.findall(r'\b(?:descr|alt(?:Text)?)="([^"]+)"', text))
    return {t.replace("&lt;", "<").replace("&gt;", ">").replace("&apos;", "'").replace("&quot;", '"')
            .replace("&amp;", "&") for t in out}


# the exercise's Tasks sheet lists each task's cells: references from the layout, not prose
REFERENCES = re.compile(r"([A-Za-z]+!)?\$?[A-Z]{1,3}\$?\d+(:\$?[A-Z]{1,3}\$?\d+)?([,;] ?([A-Za-z]+!)?"
                        r"\$?[A-Z]{1,3}\$?\d+(:\$?[A-Z]{1,3}\$?\d+)?)*")


def _literals(formula: str) -> list[str]:
    """The string literals of a formula ("" inside one is a quote)."""
    out, i = [], 0
    while (i := formula.find('"', i)) >= 0:
        j, text = i + 1, ""
        while j < len(formula):
            if formula[j] == '"':
                if formula[j + 1:j + 2] == '"':
                    text, j = text + '"', j + 2
                    continue
                break
            text, j = text + formula[j], j + 1
        out.append(text)
        i = j + 1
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
    assert _literals('=IF(A1="",NA(),"a ""b"" c")') == ["", 'a "b" c']
    patterns = template_patterns()  # and a text the templates lack is one the test reports
    assert any(p.fullmatch("Scroll-bar positions (0–30000)") for p in patterns)
    assert not any(p.fullmatch("a sentence written in the code") for p in patterns)
    assert REFERENCES.fullmatch("MassSpring!L16, L17, N13:N37") and not REFERENCES.fullmatch("ω and α")


@pytest.mark.parametrize("name", ["finished.xlsx", "finished.xlsm", "exercise.xlsm", "class.xlsx"])
def test_every_text_shown_comes_from_the_templates(books, name):
    patterns = template_patterns()
    stray = sorted(t for t in shown_texts(books[name])
                   if t.strip() and not REFERENCES.fullmatch(t) and not any(p.fullmatch(t) for p in patterns))
    assert not stray, stray
