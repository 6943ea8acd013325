"""The texts a workbook shows, read from its package, and the patterns they are matched with.

- :func:`shown_texts` -- shared and inline strings, the string literals inside formulas, chart
  titles, axis titles and series names, and the controls' alternative texts;
- :func:`strings` and :func:`pattern` -- every string of a parsed TOML file, and a text as a
  pattern whose {placeholders} match anything: what a shown text is checked against;
- :func:`stray_texts` -- the shown texts no pattern accounts for.

The package is read with zipfile and regular expressions only, not with xlbuild's code.
"""
from __future__ import annotations

import re
import zipfile
from collections.abc import Iterable, Iterator
from pathlib import Path

PLACEHOLDER = re.compile(r"\{[A-Za-z_0-9]*\}")
"""A placeholder of a template text ('{limit}'), filled by the code."""

# the exercise's Tasks sheet lists each task's cells: references from the layout, not prose
REFERENCES = re.compile(r"([A-Za-z]+!)?\$?[A-Z]{1,3}\$?\d+(:\$?[A-Z]{1,3}\$?\d+)?([,;] ?([A-Za-z]+!)?"
                        r"\$?[A-Z]{1,3}\$?\d+(:\$?[A-Z]{1,3}\$?\d+)?)*")


def strings(value) -> Iterator[str]:
    """Every string in a parsed TOML value (tables and arrays walked into)."""
    if isinstance(value, str):
        yield value
    elif isinstance(value, dict):
        for v in value.values():
            yield from strings(v)
    elif isinstance(value, list):
        for v in value:
            yield from strings(v)


def pattern(text: str) -> re.Pattern:
    """`text` as a pattern: literal, but each {placeholder} matches any text."""
    return re.compile(".*".join(re.escape(p) for p in PLACEHOLDER.split(text)), re.S)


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
                out.update(literals(formula.replace("&quot;", '"')))
            out.update(re.findall(r'<c:tx>\s*<c:v>([^<]+)</c:v>', text))
            out.update(re.findall(r'<c:tx><c:v>([^<]+)</c:v>', text))
            out.update(re.findall(r'\b(?:descr|alt(?:Text)?)="([^"]+)"', text))
    return {t.replace("&lt;", "<").replace("&gt;", ">").replace("&apos;", "'").replace("&quot;", '"')
            .replace("&amp;", "&") for t in out}


def literals(formula: str) -> list[str]:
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


def stray_texts(path: Path, patterns: Iterable[re.Pattern]) -> list[str]:
    """The texts the package shows that no pattern matches whole, sorted (blank texts and the
    Tasks sheet's cell references aside)."""
    patterns = list(patterns)
    return sorted(t for t in shown_texts(path)
                  if t.strip() and not REFERENCES.fullmatch(t) and not any(p.fullmatch(t) for p in patterns))
