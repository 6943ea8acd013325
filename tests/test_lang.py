"""The student's language (issue 16): every language file has the English file's keys and no
other; a workbook in each language shows that language's texts and no other's, every one of
them, with nothing cut off (the real glyphs' widths, tests/support/text_fit.py); LibreOffice and
Gnumeric compute the texts inside formulas as the file caches them; `xlbuild check` grades a
returned file in any language; and --lang and a roster's lang column choose the language.
"""
from __future__ import annotations

import csv
import re
import tomllib
import zipfile
from pathlib import Path

import pytest
from batch import gnumeric_batch, libreoffice_batch
from command import run
from opc_check import check_package
from recalculated import differences_from_cache, error_cells
from shown import PLACEHOLDER, pattern, shown_texts, stray_texts, strings
from spreadsheets import cell, stored_values
from students import model_student, write
from text_fit import cut_texts
from workbooks import in_every_language

from xlbuild.build import exercise, workbook
from xlbuild.classroom import classset, manifest
from xlbuild.core import tasks as catalogue
from xlbuild.core import texts
from xlbuild.core.layout import MASS_SPRING as MS
from xlbuild.core.params import Params
from xlbuild.grading import check, feedback

TEMPLATES = Path(__file__).resolve().parents[1] / "templates"
LANG_DIR = TEMPLATES / "lang"


def _load(lang: str) -> dict:
    with open(LANG_DIR / f"{lang}.toml", "rb") as f:
        return tomllib.load(f)


def flat(d: dict, prefix: str = "") -> dict[str, str]:
    """'section.key' (tasks' 'tasks.U.what') -> text."""
    out = {}
    for k, v in d.items():
        if isinstance(v, dict):
            out.update(flat(v, f"{prefix}{k}."))
        else:
            out[f"{prefix}{k}"] = v
    return out


EN = flat(_load("en"))
OTHERS = [code for code in texts.LANGS if code != "en"]
# the texts a formula holds as a string: no " inside, and Excel's 255-character limit of one
IN_FORMULAS = ("regime.", "warning.", "derived.", "numerics.unstable", "numerics.stopped",
               "numerics.no_motion", "tasks.coarse")
# what no workbook shows: the gradebook's and the feedback's words, the number format
NOT_SHOWN = ("grading.", "feedback.", "workbook.decimal")


def test_the_languages_offered_are_the_files_there_are():
    assert sorted(p.stem for p in LANG_DIR.glob("*.toml")) == sorted(texts.LANGS)
    assert texts.LANGS[0] == "en"


@pytest.mark.parametrize("lang", OTHERS)
def test_every_key_in_every_language_and_no_other(lang):
    keys = set(flat(_load(lang)))
    assert sorted(set(EN) - keys) == [] and sorted(keys - set(EN)) == []


@pytest.mark.parametrize("lang", OTHERS)
def test_placeholders_are_the_englishs(lang):
    """{name} is filled by the code: a translation keeps each one and adds none."""
    other = flat(_load(lang))
    wrong = {k: (PLACEHOLDER.findall(EN[k]), PLACEHOLDER.findall(v)) for k, v in other.items()
             if sorted(PLACEHOLDER.findall(EN[k])) != sorted(PLACEHOLDER.findall(v))}
    assert not wrong


@pytest.mark.parametrize("lang", texts.LANGS)
def test_texts_inside_formulas_are_formula_strings(lang):
    said = flat(_load(lang))
    bad = {k: v for k, v in said.items() if k.startswith(IN_FORMULAS) and ('"' in v or len(v) > 255)}
    assert not bad
    assert all(isinstance(v, str) and v.strip() for v in said.values())


def test_the_key_check_finds_a_missing_and_an_extra_key():
    """The harness: flat() sees the tasks' nested keys, so a task text left out is caught."""
    de = _load("de")
    del de["tasks"]["RK4"]["hint"]
    de["charts"]["extra"] = "x"
    assert set(EN) - set(flat(de)) == {"tasks.RK4.hint"} and set(flat(de)) - set(EN) == {"charts.extra"}


# -- the workbooks ------------------------------------------------------------------------------

KINDS = ("finished", "exercise")
# inputs whose formulas show the other strings: over-damped, a Δt too coarse (and Numerics
# unstable), a table too short to show the motion
SHOWN_TOO = {"over": Params(c=107.1), "coarse": Params(dt=0.5), "short": Params(m=20, k=0.1, dt=0.0005)}


@pytest.fixture(scope="module")
def books(tmp_path_factory) -> dict[tuple[str, str], Path]:
    """(lang, kind) -> the .xlsm of the default inputs; (lang, 'class') a class set's file."""
    folder = tmp_path_factory.mktemp("lang")
    out = in_every_language(folder)
    for lang in texts.LANGS:
        words = texts.load(lang)
        some = catalogue.choose("U")[0]  # the other tasks "filled in for you"
        out[lang, "some tasks"] = _put(folder / f"{lang}-some.xlsx",
                                       exercise.package(exercise.build(Params(), some, texts=words)))
        for name, p in SHOWN_TOO.items():
            data = workbook.package(workbook.build(p, texts=words))
            out[lang, name] = _put(folder / f"{lang}-{name}.xlsx", data)
        out[lang, "class"] = folder / f"{lang}-class.xlsx"
        classset.build_one(classset.Job(Params(m=2), "s1", "Ada Lovelace", 0, None, False,
                                        str(out[lang, "class"]), lang))
    return out


def _put(path: Path, data: bytes) -> Path:
    path.write_bytes(data)
    return path


def _patterns(lang: str) -> list[re.Pattern]:
    """Each text of `lang`'s file and of the language-free templates (layout.toml's symbols,
    controls.toml's bar labels) as a pattern, {name} matching anything."""
    sources = [_load(lang)]
    for name in ("layout.toml", "controls.toml"):
        with open(TEMPLATES / name, "rb") as f:
            sources.append(tomllib.load(f))
    return [pattern(s) for source in sources for s in strings(source)]


@pytest.mark.parametrize("kind", [*KINDS, "class"])
@pytest.mark.parametrize("lang", texts.LANGS)
def test_every_text_shown_is_the_languages(books, lang, kind):
    """Fully translated: each text of the package (cells, formulas' strings, chart titles and
    series, alternative texts) is one of its language's, or a language-free symbol."""
    stray = stray_texts(books[lang, kind], _patterns(lang))
    assert not stray, stray


@pytest.mark.parametrize("lang", texts.LANGS)
def test_every_text_of_the_language_is_shown(books, lang):
    """The other way round: each text of the language file that a workbook shows is in one of
    them (a key the code forgot to read would leave its English, or nothing, in its place)."""
    shown = set()
    for kind in (*KINDS, *SHOWN_TOO, "some tasks", "class"):
        shown |= shown_texts(books[lang, kind])
    with zipfile.ZipFile(books[lang, "finished"]) as z:  # the document's title
        shown |= set(re.findall(r"<dc:title>([^<]+)</dc:title>", z.read("docProps/core.xml").decode()))
    haystack = "\n".join(shown)
    said = flat(_load(lang))
    missing = []
    for key, text in said.items():
        if key.startswith(NOT_SHOWN) or key == "class.prepared_for_id":  # a roster row without a name
            continue
        fragments = [f for f in PLACEHOLDER.split(text) if len(f.strip()) >= 3]
        if not all(f in haystack for f in fragments):
            missing.append(key)
    assert not missing, missing


@pytest.mark.parametrize("kind", [*KINDS, "class"])
@pytest.mark.parametrize("lang", texts.LANGS)
def test_every_language_passes_the_package_checks(books, lang, kind):
    """Every part well-formed, every relationship resolved, every content type declared (the
    Open XML SDK's rules are tests/test_openxml_audit.py's, for every language too)."""
    check_package(books[lang, kind])


def test_the_languages_differ_where_they_should(books):
    """The harness: a German workbook's title, regime and a task text are not the English ones."""
    en, de = (shown_texts(books[lang, "exercise"]) for lang in ("en", "de"))
    for key in ("mass_spring.title", "regime.under", "tasks.U.title"):
        assert EN[key] in en and EN[key] not in de and flat(_load("de"))[key] in de


def test_the_fit_check_finds_a_cut_label_and_a_cut_wrapped_text(tmp_path):
    """The harness: a label runs over an empty neighbour but is cut by a filled one; a wrapped
    text longer than its row is cut; a short one is not."""
    import openpyxl
    from openpyxl.styles import Alignment

    wb = openpyxl.Workbook()
    ws = wb.active
    ws["A1"], ws["A2"], ws["B2"] = "Federkonstante des Systems", "Federkonstante des Systems", "k="
    ws["A3"], ws["A4"] = "word " * 40, "short"
    ws.print_area = "A1:H10"
    for ref in ("A3", "A4"):
        ws[ref].alignment = Alignment(wrap_text=True)
    wb.save(tmp_path / "fit.xlsx")
    assert sorted(c.cell for c in cut_texts(tmp_path / "fit.xlsx")) == ["A2", "A3"]


@pytest.mark.parametrize("kind", [*KINDS, "class"])
@pytest.mark.parametrize("lang", texts.LANGS)
def test_nothing_is_cut_off(books, lang, kind):
    """No label runs into a filled neighbour, none past the page, no wrapped text past its
    row, measured with Carlito's glyphs against the file's column widths and row heights."""
    cut = cut_texts(books[lang, kind])
    assert not cut, "\n".join(map(str, cut))


@pytest.fixture(scope="module")
def recalculated(books):
    """(lang, kind) -> (LibreOffice's values, Gnumeric's values, the cached values)."""
    keys = [k for k in books if k[1] != "class"]
    paths = [books[k] for k in keys]
    lo, gn = libreoffice_batch(paths), gnumeric_batch(paths)
    return {k: (lo[i], gn[i], stored_values(books[k])) for i, k in enumerate(keys)}


@pytest.mark.parametrize("lang", texts.LANGS)
def test_programs_compute_the_languages_texts_as_cached(recalculated, lang):
    """The regime, the Δt warnings, "none", "complex", "unstable": each language's strings
    inside the formulas are what LibreOffice and Gnumeric compute, and no cell is an error."""
    checked = 0
    for (code, kind), (lo, gn, stored) in recalculated.items():
        if code != lang:
            continue
        checked += 1
        p = vars(SHOWN_TOO.get(kind, Params()))
        for program, rows in (("LibreOffice", lo), ("Gnumeric", gn)):
            assert error_cells(rows) == [], (program, kind)
            assert differences_from_cache(rows, stored, p) == [], (program, kind)
    assert checked == 3 + len(SHOWN_TOO)  # finished, exercise, some tasks and each of SHOWN_TOO


def test_the_recalculated_texts_are_the_languages(recalculated):
    """The harness: the over-damped Portuguese workbook's regime cell reads Portuguese."""
    lo, _, _ = recalculated["pt", "over"]
    assert cell(lo[MS.name], MS.cells["regime"]) == flat(_load("pt"))["regime.over"]


def test_check_grades_a_file_in_any_language(tmp_path):
    """A model student's German and Portuguese exercises, graded together with an English one:
    every task right in each (the grader reads cells and formulas, not words). A Portuguese
    student's empty exercise gets its feedback in Portuguese, the manifest saying so; the
    gradebook's words stay English."""
    files = []
    for lang in ("en", "de", "pt"):
        words = texts.load(lang)
        fin = write(tmp_path / f"fin-{lang}.xlsx", workbook.build(Params(), texts=words))
        ex = write(tmp_path / f"ex-{lang}.xlsx", exercise.build(Params(), texts=words))
        files.append(model_student(fin, ex, tmp_path / f"back-{lang}.xlsx"))
    empty = tmp_path / "empty-pt.xlsx"
    empty.write_bytes((tmp_path / "ex-pt.xlsx").read_bytes())
    row = {"id": "p1", "name": "Inês Côrte-Real", "email": "", "file": empty.name, "tasks": "", "lang": "pt"}
    entry = manifest.Entry(**row, columns=row)  # a manifest row as manifest.read gives it
    graded, unchecked = check.grade_files([*files, empty], (entry,))
    assert not unchecked
    n = len(catalogue.TASKS)
    by_name = {g.file.name: g for g in graded}
    assert {f.name: (by_name[f.name].score, by_name[f.name].max_score) for f in files} == {
        f.name: (n, n) for f in files}
    pt = flat(_load("pt"))
    g = by_name[empty.name]
    assert g.score == 0 and all(t.why == EN["grading.empty"] for t in g.tasks)  # the gradebook's
    text = feedback.feedback_text(g)
    assert text.startswith(pt["feedback.hello"].format(name="Inês Côrte-Real"))
    assert pt["grading.empty"] in text and EN["grading.empty"] not in text
    assert pt["tasks.U.title"] in text
    assert feedback.feedback_text(by_name["back-de.xlsx"]).startswith(EN["feedback.hello_unnamed"])


# -- choosing the language ------------------------------------------------------------------------

def test_lang_option_writes_the_language(tmp_path):
    r = run(tmp_path, "--lang", "FR", "--exercise", "-o", "fr.xlsx")
    assert r.returncode == 0, r.stderr
    assert flat(_load("fr"))["tasks.title"] in shown_texts(tmp_path / "fr.xlsx")


@pytest.mark.parametrize("args", [("--lang", "xx"), ("--lang", "english"), ("--lang", ""),
                                  ("--lang", "de", "--lang", "fr")])
def test_a_bad_lang_is_one_line_exit_2_and_no_file(tmp_path, args):
    r = run(tmp_path, *args, "-o", "out.xlsx")
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1, r.stderr
    assert "--lang" in r.stderr and not (tmp_path / "out.xlsx").exists()


def test_a_rosters_lang_column_chooses_each_students_language(tmp_path):
    roster = tmp_path / "roster.csv"
    roster.write_text("id,name,lang\ns1,Ana Silva,PT\ns2,Max Muster, de \ns3,Jo Bloggs,\n", encoding="utf-8")
    r = run(tmp_path, "class", str(roster), "-o", "set", "--lang", "es")
    assert r.returncode == 0, r.stderr
    with open(tmp_path / "set" / manifest.MANIFEST, encoding="utf-8-sig") as f:
        rows = {row["id"]: row for row in csv.DictReader(f)}
    assert {i: row["lang"] for i, row in rows.items()} == {"s1": "pt", "s2": "de", "s3": "es"}
    for sid, lang in (("s1", "pt"), ("s2", "de"), ("s3", "es")):
        shown = shown_texts(tmp_path / "set" / rows[sid]["file"])
        said = flat(_load(lang))
        assert said["mass_spring.title"] in shown
        assert said["class.prepared_for"].format(name=rows[sid]["name"], id=sid) in shown


def test_a_bad_lang_in_a_roster_names_its_row(tmp_path):
    roster = tmp_path / "roster.csv"
    roster.write_text("id,name,lang\ns1,Ana,pt\ns2,Bo,klingon\n", encoding="utf-8")
    r = run(tmp_path, "class", str(roster), "-o", "set")
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1, r.stderr
    assert "roster row 3 (id 's2')" in r.stderr and "column lang" in r.stderr
    assert not (tmp_path / "set").exists()
