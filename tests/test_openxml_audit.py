"""Excel's own rules without Excel: the Open XML SDK 3.5.1 finds nothing in any built variant.

`openxml-audit` (PyPI) carries the SDK's schema and semantic rules as data and runs them in pure
Python; "expected to open cleanly (no findings)" is the nearest this project gets to opening a
workbook in Excel. Every variant is checked against two formats: Microsoft 365 (the newest
rules) and Office 2010 (the first Excel to read the x14 controls and a14 DrawingML copies).

Measured on openxml-audit 0.8.0 before relying on it, and asserted again below:
`OpenXmlValidator(max_errors=0)` reports every finding (0 means unlimited, not "stop at none"):
on a package with findings in two parts it reports both, with max_errors=1 only one. The CLI
exits 0 with the line "... expected to open cleanly (no findings)" and 1 when it finds anything.

Validation costs 1 to 2 s per file and format, so each workbook is built once and all of them
are validated in one pool of worker processes (one per CPU, at most 4).
"""
from __future__ import annotations

import multiprocessing
import os
import re
import shutil
import subprocess
import sys
import zipfile
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import pytest
from audit import FORMATS, NO_FINDINGS, validate
from cases import CASES
from excel_parts import Book, X, q, read_sheet
from openxml_audit import FileFormat

from xlbuild.build.workbook import save
from xlbuild.classroom import classset
from xlbuild.core.params import Params
from xlbuild.core.tasks import TASKS

# id -> (Params keywords, suffix): the .xlsx and the .xlsm of figure 2, every damping regime,
# ranges widened from the CLI, unusual TimeState angles, and values that get no scroll bar.
VARIANTS = {
    "figure2.xlsx": (CASES["figure2"], ".xlsx"),
    "figure2.xlsm": (CASES["figure2"], ".xlsm"),
    "critical-m1-c2-k1.xlsx": (CASES["critical exact m=1 c=2 k=1"], ".xlsx"),
    "critical-m2-c8-k8.xlsm": (CASES["critical exact m=2 c=8 k=8"], ".xlsm"),
    "over-c3sqrt(mk).xlsm": (CASES["over c=3*sqrt(mk)"], ".xlsm"),
    "strongly-over-m0.1-c10-k1.xlsx": (CASES["strongly over m=0.1 c=10 k=1"], ".xlsx"),
    "widened-m0.001-c400-k90000.xlsm": (dict(m=0.001, c=400, k=90000), ".xlsm"),
    "issue-c400-k90000.xlsx": (dict(c=400, k=90000), ".xlsx"),
    "heaviest-over-c1000-widened.xlsx": (CASES["heaviest over m=0.001 c=1000 k=0.001"], ".xlsx"),
    "angles-400_-725.5_90.xlsm": (dict(theta_v=400, theta_u=-725.5, theta_t=90), ".xlsm"),
    "tiny-angle-1e-30-no-bar.xlsx": (dict(theta_v=1e-30), ".xlsx"),
    "u0-1e-200-no-bar.xlsm": (dict(u0=1e-200), ".xlsm"),
}
# a class set's workbooks (issue 13): the student in the custom document properties and a cell;
# id -> (Params keywords, the exercise's tasks or None, suffix, the roster's name)
CLASS_VARIANTS = {
    "class-finished.xlsx": (dict(m=2.5, k=90), None, ".xlsx", 'Zoë <&> "O\'Brien" 😀 ' + "é" * 200),
    "class-exercise.xlsm": ({}, ("OMEGA_ALPHA", "U", "V", "PROJECTION"), ".xlsm", "Ana Silva"),
}
# every language's workbooks (issue 16), as a class set writes them: id -> (lang, tasks)
LANG_VARIANTS = {f"{lang}-{kind}.xlsm": (lang, tasks) for lang in ("pt", "es", "fr", "de")
                 for kind, tasks in (("finished", None), ("exercise", tuple(t.name for t in TASKS)))}


def _rezip(src: Path, dest: Path, edits: dict[str, Callable[[str], str]]) -> Path:
    """A copy of `src` with each edited part's text changed by its edit; every other entry
    byte-identical, names, order and compression kept."""
    with zipfile.ZipFile(src) as z:
        infos = z.infolist()
        data = {i.filename: z.read(i) for i in infos}
    changed = {}
    for part, edit in edits.items():
        changed[part] = edit(data[part].decode()).encode()
        assert changed[part] != data[part], part
    with zipfile.ZipFile(dest, "w") as out:
        for info in infos:
            out.writestr(info, changed.get(info.filename, data[info.filename]))
    with zipfile.ZipFile(dest) as z:
        assert [i.filename for i in z.infolist()] == [i.filename for i in infos]
        assert all(z.read(n) == data[n] for n in data if n not in changed)
    return dest


def _out_of_order(path: Path) -> tuple[str, Callable[[str], str]]:
    """(MassSpring's sheet part, the edit moving its <pageMargins> before <sheetData>)."""
    def edit(text: str) -> str:
        margins = re.findall(r"<pageMargins\b[^>]*/>", text)
        assert len(margins) == 1 and text.count("<sheetData>") == 1
        return text.replace(margins[0], "").replace("<sheetData>", margins[0] + "<sheetData>")
    return Book.read(path).sheets()["MassSpring"], edit


def _undeclared_attribute(path: Path) -> tuple[str, Callable[[str], str]]:
    """(the first ctrlProp part of MassSpring, the edit adding fmlaMacro to <formControlPr>)."""
    def edit(text: str) -> str:
        assert text.count("<formControlPr ") == 1
        return text.replace("<formControlPr ", '<formControlPr fmlaMacro="[0]!X" ')
    return read_sheet(Book.read(path), "MassSpring").ctrl_props()[0], edit


@pytest.fixture(scope="module")
def built(tmp_path_factory) -> dict[str, Path]:
    """Every variant, and copies of figure 2's .xlsx broken as the tests below say."""
    out = tmp_path_factory.mktemp("audit")
    paths = {name: save(Params(**params), out / f"{i}{suffix}")
             for i, (name, (params, suffix)) in enumerate(VARIANTS.items())}
    for i, (name, (params, tasks, suffix, student)) in enumerate(CLASS_VARIANTS.items()):
        paths[name] = out / f"class{i}{suffix}"
        classset.build_one(classset.Job(Params(**params), f"id-{i}", student, 7, tasks,
                                        suffix == ".xlsm", str(paths[name])))
    for i, (name, (lang, tasks)) in enumerate(LANG_VARIANTS.items()):
        paths[name] = out / f"lang{i}.xlsm"
        classset.build_one(classset.Job(Params(), f"id-{lang}", "Inês Côrte-Real", 7, tasks, True,
                                        str(paths[name]), lang))
    default = paths["figure2.xlsx"]
    order, attribute = _out_of_order(default), _undeclared_attribute(default)
    paths["broken-order"] = _rezip(default, out / "order.xlsx", dict([order]))
    paths["broken-attribute"] = _rezip(default, out / "attribute.xlsx", dict([attribute]))
    paths["broken-both"] = _rezip(default, out / "both.xlsx", dict([order, attribute]))
    return paths


@pytest.fixture(scope="module")
def broken_parts(built) -> dict[str, str]:
    """The part each broken copy breaks, as the validator names parts ('/xl/...')."""
    default = built["figure2.xlsx"]
    return {"broken-order": "/" + _out_of_order(default)[0],
            "broken-attribute": "/" + _undeclared_attribute(default)[0]}


@pytest.fixture(scope="module")
def audit(built) -> dict[tuple[str, str, int], tuple[bool, list[str], list[str]]]:
    """(file, format, max_errors) -> (is_valid, findings, parts named), all in one pool."""
    jobs = [(name, f.value, 0) for name in built for f in FORMATS if name != "broken-both"]
    jobs += [("broken-both", FileFormat.MICROSOFT_365.value, m) for m in (0, 1)]
    workers = max(1, min(4, os.cpu_count() or 1))
    with ProcessPoolExecutor(workers, mp_context=multiprocessing.get_context("fork")) as pool:
        results = pool.map(validate, [(str(built[n]), f, m) for n, f, m in jobs])
        return dict(zip(jobs, results))


@pytest.mark.parametrize("file_format", [f.value for f in FORMATS])
@pytest.mark.parametrize("variant", [*VARIANTS, *CLASS_VARIANTS, *LANG_VARIANTS])
def test_every_variant_has_no_finding(audit, variant, file_format):
    """The SDK's schema and semantic rules find nothing in the workbook (all findings listed)."""
    is_valid, findings, _ = audit[variant, file_format, 0]
    assert findings == [] and is_valid, (f"{len(findings)} finding(s) in {variant} "
                                         f"({file_format}):\n  " + "\n  ".join(findings))


def _bars(path: Path) -> dict[str, list[str]]:
    """Sheet -> the <x:Max> of each of its VML scroll bars, for every sheet of the package."""
    book = Book.read(path)
    return {s: [c.client.findtext(q(X, "Max")) for c in read_sheet(book, s).controls
                if c.kind == "Scroll"] for s in book.sheets()}


def test_the_variants_are_what_they_claim(built):
    """The widened builds have other bar ranges than figure 2, on as many bars; the angles get
    their bars; 1e-30 and 1e-200 lose exactly their own bar (TimeState's, MassSpring's); every
    .xlsm has the VBA project and its button, no .xlsx has either."""
    fig2 = _bars(built["figure2.xlsx"])
    for name in ("widened-m0.001-c400-k90000.xlsm", "issue-c400-k90000.xlsx",
                 "heaviest-over-c1000-widened.xlsx"):
        got = _bars(built[name])
        assert len(got["MassSpring"]) == len(fig2["MassSpring"]), name
        assert got["MassSpring"] != fig2["MassSpring"], name
    assert {s: len(v) for s, v in _bars(built["angles-400_-725.5_90.xlsm"]).items()} == \
        {s: len(v) for s, v in fig2.items()}
    tiny, small_u0 = _bars(built["tiny-angle-1e-30-no-bar.xlsx"]), _bars(
        built["u0-1e-200-no-bar.xlsm"])
    assert (len(tiny["MassSpring"]), len(tiny["TimeState"])) == \
        (len(fig2["MassSpring"]), len(fig2["TimeState"]) - 1)
    assert (len(small_u0["MassSpring"]), len(small_u0["TimeState"])) == \
        (len(fig2["MassSpring"]) - 1, len(fig2["TimeState"]))
    for name, (_, suffix) in VARIANTS.items():
        book = Book.read(built[name])
        workbook = next(t for kind, t in book.rels("").values() if kind == "officeDocument")
        has_vba = any(kind == "vbaProject" for kind, _ in book.rels(workbook).values())
        buttons = sum(c.kind == "Button" for s in book.sheets() for c in read_sheet(book, s).controls)
        assert (has_vba, buttons) == ((True, 1) if suffix == ".xlsm" else (False, 0)), name


@pytest.mark.parametrize("file_format", [f.value for f in FORMATS])
@pytest.mark.parametrize("broken", ["broken-order", "broken-attribute"])
def test_the_validator_reports_a_broken_copy(audit, broken_parts, broken, file_format):
    """The test above can fail: <pageMargins> moved before <sheetData>, or an undeclared
    fmlaMacro on a ctrlProp's <formControlPr>, in a copy of figure 2's .xlsx that is otherwise
    byte-identical, gives a finding naming the part broken."""
    is_valid, findings, parts = audit[broken, file_format, 0]
    assert not is_valid and broken_parts[broken] in parts, findings


def test_max_errors_0_reports_every_finding(audit, broken_parts):
    """max_errors=0 means no limit: a copy broken in two parts gets a finding in each, while
    max_errors=1 stops at one."""
    _, _, every = audit["broken-both", FileFormat.MICROSOFT_365.value, 0]
    _, _, one = audit["broken-both", FileFormat.MICROSOFT_365.value, 1]
    assert set(broken_parts.values()) <= set(every) and len(one) == 1, (every, one)


def _script(name: str) -> list[str]:
    """A console script of this Python's environment (pip install -e '.[test]' puts it there)."""
    found = shutil.which(name, path=str(Path(sys.executable).parent)) or shutil.which(name)
    assert found, f"no {name} script next to {sys.executable} or on PATH"
    return [found]


def test_the_cli_finds_nothing_in_the_issues_builds(tmp_path, built):
    """The issue's own commands: `openxml-audit -f microsoft365 -m 0 FILE` prints its no-findings
    line and exits 0 for `xlbuild -o a.xlsx`, `xlbuild -o a.xlsm` and `xlbuild --c 400 --k 90000`;
    for the copy with a ctrlProp attribute it exits 1 without that line."""
    builds = {"a.xlsx": ["-o", "a.xlsx"], "a.xlsm": ["-o", "a.xlsm"],
              "c400_k90000.xlsx": ["--c", "400", "--k", "90000", "-o", "c400_k90000.xlsx"]}
    for name, args in builds.items():
        run = subprocess.run(_script("xlbuild") + args, cwd=tmp_path, capture_output=True,
                             text=True, timeout=120)
        assert run.returncode == 0 and (tmp_path / name).is_file(), run.stderr
    files = [tmp_path / n for n in builds] + [built["broken-attribute"]]
    audits = [subprocess.Popen(_script("openxml-audit") + ["-f", "microsoft365", "-m", "0",
                                                           str(f)],
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
              for f in files]
    outcome = {}
    for f, p in zip(files, audits):
        out, err = p.communicate(timeout=120)
        outcome[f.name] = (p.returncode, out, err)
    for name in builds:
        code, out, err = outcome[name]
        assert code == 0 and any(line.endswith(NO_FINDINGS) for line in out.splitlines()), \
            (name, code, out, err)
    code, out, _ = outcome[built["broken-attribute"].name]
    assert code == 1 and NO_FINDINGS not in out and "fmlaMacro" in out, (code, out)
