"""The exercise workbook (issue 12): the chosen tasks' cells empty, a Tasks sheet of self-checks
named CHECK_<TASK>, and checks that pass for the right formulas and fail for the mistakes
students make, in LibreOffice and Gnumeric, recalculated.

The "model student" copies the finished workbook's own formulas into the exercise's empty cells
with openpyxl (charts dropped: what is graded is the cells); a mistake is that copy with one
formula changed the way a student gets it wrong. The checks' expected values are the paper's
point of each task (1 right, 0 wrong, "" empty), not anything the checks compute.
"""
from __future__ import annotations

import re
import tomllib
import zipfile
from pathlib import Path

import openpyxl
import pytest
from audit import FORMATS, validate
from batch import gnumeric_batch, libreoffice_batch
from command import refused, run
from opc_check import check_package
from recalculated import differences_from_cache, error_cells
from spreadsheets import cell, require_programs, stored_values
from students import MISTAKES, STUDENTS, model_student, write

from xlbuild.build import exercise, workbook
from xlbuild.core import model
from xlbuild.core import tasks as catalogue
from xlbuild.core.address import absolute
from xlbuild.core.layout import MASS_SPRING as MS
from xlbuild.core.layout import SHEETS
from xlbuild.core.params import Params

TASK_TEXTS = tomllib.loads((Path(__file__).resolve().parents[1] / "templates" / "lang" / "en.toml")
                           .read_text(encoding="utf-8"))["tasks"]
TS, TK, NU = SHEETS["time_state"], SHEETS["tasks"], SHEETS["numerics"]
TAB, TASKS = MS.tables["table"], TK.tables["table"]
NAMES = [t.name for t in catalogue.TASKS]
# the tasks whose cells read another task's: ω and α feed u and v; t, u, v the projection
BUILDS_ON = {"OMEGA_ALPHA": {"U", "V"}, "TIME": {"U", "V", "PROJECTION"}, "U": {"PROJECTION"},
             "V": {"PROJECTION"}, "ROTATION": {"PROJECTION"}}


def checks_of(rows) -> dict[str, object]:
    """Task name -> its check's value in a program's rows of the Tasks sheet."""
    return {name: cell(rows, TASKS.cell("check", i)) for i, name in enumerate(NAMES)}


def _blank(v) -> bool:
    return v is None or v == ""


@pytest.fixture(scope="module")
def books(tmp_path_factory):
    """Name -> path: the empty exercise (figure 2, over-damped, Δt = 0.1), a --tasks U one, the
    model students, and the model student of figure 2 with each mistake."""
    folder = tmp_path_factory.mktemp("exercise")
    out = {}
    fin2 = write(folder / "finished-figure2.xlsx", workbook.build(Params()))
    out["empty"] = write(folder / "empty.xlsx", exercise.build(Params()))
    out["empty over"] = write(folder / "empty-over.xlsx", exercise.build(Params(c=107.1)))
    out["empty coarse"] = write(folder / "empty-coarse.xlsx", exercise.build(Params(dt=0.1)))
    out["tasks U"] = write(folder / "tasks-u.xlsx", exercise.build(Params(), catalogue.choose("U")[0]))
    out["tasks numerics"] = write(folder / "tasks-numerics.xlsx",
                                  exercise.build(Params(), catalogue.choose("euler,Euler_Cromer,RK4")[0]))
    for name, p in STUDENTS.items():
        slug = re.sub(r"\W+", "-", name)
        fin = write(folder / f"finished-{slug}.xlsx", workbook.build(Params(**p)))
        ex = write(folder / f"exercise-{slug}.xlsx", exercise.build(Params(**p)))
        out[f"student {name}"] = model_student(fin, ex, folder / f"student-{slug}.xlsx")
    for i, (name, (edit, _)) in enumerate(MISTAKES.items()):
        out[f"mistake {name}"] = model_student(fin2, out["empty"], folder / f"mistake{i}.xlsx", edit)
    out["uncapped figure2"] = model_student(fin2, out["empty"], folder / "uncapped.xlsx", cap=False)
    fin, ex = (write(folder / f"{kind}-unstable.xlsx", build(UNSTABLE))
               for kind, build in (("finished", workbook.build), ("exercise", exercise.build)))
    out["capped unstable"] = model_student(fin, ex, folder / "capped-unstable.xlsx")
    out["uncapped unstable"] = model_student(fin, ex, folder / "uncapped-unstable.xlsx", cap=False)
    return out


# Δt = 0.5 s at figure 2's m, k: ω₀·Δt = 3.5, where all three methods grow to the cap
UNSTABLE = Params(dt=0.5)
MARCHES = ["EULER", "EULER_CROMER", "RK4"]


@pytest.fixture(scope="module")
def lo(books):
    """Name -> LibreOffice's recalculated rows; 'student figure2, m bar moved' with the m scroll
    bar's helper at position 137 (m = 13.7)."""
    require_programs("soffice")
    names = list(books)
    helper = MS.tables["helpers"].cell("position", 0)  # the m bar's (controls.toml's first)
    entries = [str(books[n]) for n in names]
    entries.append({"path": str(books["student figure2"]), "inputs": {f"{MS.name}!{helper}": 137}})
    got = libreoffice_batch(entries)
    return {**dict(zip(names, got)), "student figure2, m bar moved": got[-1]}


@pytest.fixture(scope="module")
def gnumeric(books):
    require_programs("ssconvert")
    names = ["empty", "empty over", *(f"student {n}" for n in STUDENTS)]
    return dict(zip(names, gnumeric_batch([books[n] for n in names])))


def test_every_task_has_a_named_check_cell(books):
    """CHECK_<TASK> for each of the eleven tasks, on the Tasks sheet's check column."""
    wb = openpyxl.load_workbook(books["empty"])
    names = {n: d.attr_text for n, d in wb.defined_names.items()}
    assert NAMES == ["OMEGA_ALPHA", "TIME", "U", "V", "SPRING", "ANIMATION", "ROTATION", "PROJECTION",
                     "EULER", "EULER_CROMER", "RK4"]
    for i, name in enumerate(NAMES):
        assert names[f"CHECK_{name}"] == f"{TK.name}!{absolute(TASKS.cell('check', i))}"


@pytest.mark.parametrize("program", ["LibreOffice", "Gnumeric"])
def test_empty_exercise_has_no_error_cell_and_every_check_empty(lo, gnumeric, program):
    got = (lo if program == "LibreOffice" else gnumeric)
    if program == "LibreOffice":  # the Numerics columns empty: what reads them computes with 0
        assert not error_cells(got["tasks numerics"]), error_cells(got["tasks numerics"])[:5]
    for name in ("empty", "empty over"):
        assert not error_cells(got[name]), (name, error_cells(got[name])[:5])
        assert all(_blank(v) for v in checks_of(got[name][TK.name]).values()), checks_of(got[name][TK.name])


def test_empty_exercise_caches_what_libreoffice_computes(books, lo):
    """Every cached value of the exercise (the empty cells read as 0 by what refers to them)
    equals LibreOffice's recalculation, the --tasks subset's too."""
    cases = (("empty", {}), ("empty over", dict(c=107.1)), ("tasks U", {}), ("empty coarse", dict(dt=0.1)),
             ("tasks numerics", {}))
    for name, p in cases:
        bad = differences_from_cache(lo[name], stored_values(books[name]), {**vars(Params()), **p})
        assert not bad, (name, bad[:5])


@pytest.mark.parametrize("student", [*STUDENTS, "figure2, m bar moved"])
def test_model_student_passes_every_check_in_libreoffice(lo, student):
    got = lo[f"student {student}"]
    assert not error_cells(got), error_cells(got)[:5]
    assert checks_of(got[TK.name]) == dict.fromkeys(NAMES, 1.0)
    assert cell(got[TK.name], TK.cells["done"]) == len(NAMES)


@pytest.mark.parametrize("student", ["uncapped figure2", "capped unstable", "uncapped unstable"])
def test_the_numerics_checks_pass_with_or_without_the_cap(lo, student):
    """The cap MAX(-1E+100,MIN(1E+100,…)) is optional: a model student's Numerics columns
    without it pass, and at Δt = 0.5 s, where every method reaches ±1E+100 (the uncapped
    columns overflow to #NUM! further down), both pass: rows past the cap are not judged."""
    got = lo[student]
    assert {n: v for n, v in checks_of(got[TK.name]).items() if n in MARCHES} == dict.fromkeys(MARCHES, 1.0)
    tab = NU.tables["table"]
    columns = {m: [cell(got[NU.name], tab.cell(f"{m.lower()}_{x}", i)) for x in "uv" for i in range(tab.rows)]
               for m in MARCHES}
    errors = {m: any(isinstance(x, str) for x in col) for m, col in columns.items()}
    tops = {m: max(abs(x) for x in col if not isinstance(x, str)) for m, col in columns.items()}
    if student == "capped unstable":
        assert not error_cells(got), error_cells(got)[:5]
        assert tops == dict.fromkeys(MARCHES, 1e100), tops  # the cap reached (issue 15, item 5)
    elif student == "uncapped unstable":  # beyond the cap, and overflowed to #NUM! somewhere
        assert all(errors[m] or tops[m] > 1e200 for m in MARCHES) and any(errors.values()), (errors, tops)
    else:
        assert not error_cells(got), error_cells(got)[:5]


def test_moving_the_bar_changed_the_inputs(lo):
    """The harness: the moved bar really moved m (so the check above saw other numbers)."""
    assert cell(lo["student figure2, m bar moved"][MS.name], MS.cells["m"]) == 13.7
    assert cell(lo["student figure2"][MS.name], MS.cells["m"]) == 5.1


@pytest.mark.parametrize("student", list(STUDENTS))
def test_model_student_passes_every_check_in_gnumeric(gnumeric, student):
    assert checks_of(gnumeric[f"student {student}"][TK.name]) == dict.fromkeys(NAMES, 1.0)


@pytest.mark.parametrize("mistake", list(MISTAKES))
def test_each_mistake_fails_its_own_check_and_no_other(lo, mistake):
    """The mistake's task shows ✗; a task that does not build on it stays ✓ (one that does may
    go either way: v = u shifted ends on an empty row, which MMULT refuses)."""
    own = MISTAKES[mistake][1]
    got = checks_of(lo[f"mistake {mistake}"][TK.name])
    assert got[own] == 0.0, got
    may = BUILDS_ON.get(own, set())
    assert {n: v for n, v in got.items() if n != own and n not in may} == \
        {n: 1.0 for n in NAMES if n != own and n not in may}, got


def test_a_subset_leaves_only_its_cells(books, lo):
    """--tasks U: the u column is empty, and the projection it feeds; their checks are empty,
    every other one ✓, cached and in LibreOffice."""
    wb = openpyxl.load_workbook(books["tasks U"])
    ws = wb[MS.name]
    assert all(ws[TAB.cell("u", i)].value is None for i in range(TAB.rows))
    assert ws[MS.cells["omega"]].value and ws[TAB.cell("v", 7)].value
    want = {n: (EMPTY if n in ("U", "PROJECTION") else 1.0) for n in NAMES}
    cached = openpyxl.load_workbook(books["tasks U"], data_only=True)[TK.name]
    assert {n: cached[TASKS.cell("check", i)].value or EMPTY for i, n in enumerate(NAMES)} == want
    assert {n: EMPTY if _blank(v) else v for n, v in checks_of(lo["tasks U"][TK.name]).items()} == want


EMPTY = ""


def test_tasks_take_along_what_would_break(tmp_path):
    """ω empty would make u and v #DIV/0!, an empty T the projection's MMULT #VALUE!."""
    chosen, added = catalogue.choose("omega_alpha, spring")
    assert [t.name for t in chosen] == ["OMEGA_ALPHA", "U", "V", "SPRING", "PROJECTION"]
    assert added == ("U", "V", "PROJECTION")
    assert catalogue.choose("ROTATION")[1] == catalogue.choose("time")[1] == ("PROJECTION",)
    assert catalogue.choose("SPRING,ANIMATION")[1] == ()
    r = run(tmp_path, "--exercise", "--tasks", "OMEGA_ALPHA")
    assert r.returncode == 0 and "takes U, V, PROJECTION along" in r.stderr, r.stderr


def test_the_numerics_tasks_take_nothing_along(books, lo, tmp_path):
    """--tasks EULER,EULER_CROMER,RK4: only the ten Numerics columns empty (what reads them,
    the errors, energies and summary, computes with 0 and shows no error: the test above); their
    checks empty, every other ✓, cached and in LibreOffice; the CLI takes the names in any case."""
    chosen, added = catalogue.choose("euler,Euler_Cromer,RK4")
    assert [t.name for t in chosen] == MARCHES and added == ()
    ws = openpyxl.load_workbook(books["tasks numerics"])[NU.name]
    tab = NU.tables["table"]
    cols = [n for n in tab.columns if n.endswith(("_u", "_v")) or n.startswith("rk4_k")]
    assert len(cols) == 10
    assert all(ws[tab.cell(n, i)].value is None for n in cols for i in (0, 1, tab.rows - 1))
    assert ws[tab.cell("euler_error", 5)].value and ws[TAB.cell("u", 5)].value is None  # u: another sheet
    want = {n: (EMPTY if n in MARCHES else 1.0) for n in NAMES}
    cached = openpyxl.load_workbook(books["tasks numerics"], data_only=True)[TK.name]
    assert {n: cached[TASKS.cell("check", i)].value or EMPTY for i, n in enumerate(NAMES)} == want
    assert {n: EMPTY if _blank(v) else v for n, v in checks_of(lo["tasks numerics"][TK.name]).items()} == want
    r = run(tmp_path, "--exercise", "--tasks", "rk4,Euler")
    assert r.returncode == 0 and "along" not in r.stderr, r.stderr


def test_coarse_step_says_so(lo):
    note = TASK_TEXTS["coarse"]
    assert cell(lo["empty coarse"][TK.name], TK.cells["coarse"]) == note
    assert cell(lo["empty"][TK.name], TK.cells["coarse"]) in (None, "")


def test_no_part_of_the_exercise_holds_the_answer(books):
    """Neither eq. 13's formula (the finished u and v formulas) nor any value of u or v other
    than the start (u₀, v₀, t = 0), exact or marched by a Numerics method, appears in any part
    of the package: sheets, charts' caches, shared strings."""
    finished = workbook.build(Params())[0]
    u_text, v_text = (finished.content(TAB.cell(n, 5))[1:] for n in ("u", "v"))
    p = Params()
    t = model.times(p.dt, TAB.rows)
    u, v = model.motion(p.m, p.c, p.k, p.u0, p.v0, t)
    methods = (model.euler, model.euler_cromer, model.rk4)
    marches = [f(p.m, p.c, p.k, p.u0, p.v0, p.dt, TAB.rows) for f in methods]
    marched = [x for march in marches for col in (march.u, march.v) for x in col[1:]]
    secret = {f"{x:.9g}" for x in list(u[1:]) + list(v[1:]) + marched if abs(x) > 1e-9}
    with zipfile.ZipFile(books["empty"]) as z:
        for name in z.namelist():
            text = z.read(name).decode("utf-8", "replace")
            assert u_text not in text and v_text not in text, name
            assert "COS(" + MS.ref("omega") not in text, name
            numbers = re.findall(r"<(?:c:)?v>(-?[0-9.]+(?:[eE][-+]?\d+)?)</(?:c:)?v>", text)
            leaked = {f"{float(x):.9g}" for x in numbers} & secret
            assert not leaked, (name, sorted(leaked)[:5])


def test_the_leak_search_finds_a_leak(books):
    """The search above works: the finished workbook does hold u's values and formula."""
    with zipfile.ZipFile(books["student figure2"]) as z:
        text = z.read("xl/worksheets/sheet1.xml").decode()
    assert "COS(" + MS.ref("omega") in text


@pytest.mark.parametrize("file_format", [f.value for f in FORMATS])
def test_exercise_passes_the_validator_and_the_package_checks(books, file_format):
    check_package(books["empty"])
    is_valid, findings, _ = validate((str(books["empty"]), file_format, 0))
    assert findings == [] and is_valid, findings


def test_exercise_is_byte_identical_when_rebuilt(tmp_path):
    for folder in ("a", "b"):
        (tmp_path / folder).mkdir()
        r = run(tmp_path / folder, "--exercise", "--m", "1.9", "--c", "0.4", "--k", "51")
        assert r.returncode == 0, r.stderr
    a, b = ((tmp_path / f / "mass_spring_exercise.xlsx").read_bytes() for f in ("a", "b"))
    assert a == b


@pytest.mark.parametrize("args, names", [
    (("--exercise", "--tasks", "FOO"), "--tasks"),
    (("--exercise", "--tasks", ","), "--tasks"),
    (("--tasks", "U"), "--tasks needs --exercise"),
])
def test_cli_refuses_bad_exercise_options(tmp_path, args, names):
    refused(tmp_path, *args, names=names)


def test_exercise_macro_moves_the_time_and_holds_no_formula(tmp_path):
    """The exercise's .xlsm: LibreOffice runs its Animate, which steps the t scroll bar's cell
    to the last row (so the current time ends at the table's last time: the students' own
    formulas animate); its module holds no formula, the bars run no macro, the button runs it."""
    import json
    import subprocess

    from oletools.olevba import VBA_Parser

    from xlbuild.grading.office import uno_python

    r = run(tmp_path, "--exercise", "--tasks", "SPRING", "--macros")
    assert r.returncode == 0, r.stderr
    path = tmp_path / "mass_spring_exercise.xlsm"
    parser = VBA_Parser(str(path))
    source = "\n".join(code for _, _, name, code in parser.extract_macros() if name.startswith("Animation"))
    parser.close()
    assert "Sub Animate()" in source and '"=' not in source and "ResetAnimation" not in source
    with zipfile.ZipFile(path) as z:
        props = [z.read(n).decode() for n in z.namelist() if n.startswith("xl/ctrlProps/")]
        sheets = [z.read(f"xl/worksheets/sheet{i}.xml").decode() for i in (1, 2)]
    # 6 on MassSpring, 3 on TimeState, Δt's on Numerics
    assert sum('objectType="Scroll"' in x for x in props) == 10
    assert [x.count(' macro="') for x in sheets] == [1, 0]  # the button's only: no bar runs one
    helper = MS.tables["helpers"].cell("position", 5)  # the t bar's (controls.toml's sixth)
    refs = [f"{MS.name}!{helper}", f"{MS.name}!{MS.cells['time']}",
            f"{MS.name}!{TAB.cell('t', TAB.rows - 1)}"]
    url = "vnd.sun.star.script:VBAProject.Animation.Animate?language=Basic&location=document"
    script = Path(__file__).parent / "support" / "uno_run_macro.py"
    out = subprocess.run([uno_python(), str(script), str(path), url, str(tmp_path / "profile"),
                          json.dumps(refs)], capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr[-3000:]
    got = json.loads(out.stdout.strip().splitlines()[-1])
    assert got[refs[0]] == TAB.rows - 1
    assert got[refs[1]] == got[refs[2]] == pytest.approx(20.0)


def test_formulas_engine_agrees_on_the_checks(books):
    """`formulas` recalculates the model student of figure 2: every check 1, so the checks'
    array formulas mean the same in the Python engine (~40 s, hence one file)."""
    import formulas

    for name, want in (("student figure2", dict.fromkeys(NAMES, 1.0)),):
        path = books[name]
        sol = formulas.ExcelModel().loads(str(path)).finish().calculate()
        got = {}
        for i, task in enumerate(NAMES):
            v = sol[f"'[{path.name}]{TK.name.upper()}'!{TASKS.cell('check', i)}"].value[0, 0]
            got[task] = EMPTY if v in ("", None) or str(v) == "empty" else float(v)
        assert got == want, (name, got)


@pytest.mark.parametrize("inputs", [{}, dict(m=1.9, c=0.4, k=51, u0=-1, v0=3)])
def test_the_exercises_charts_have_the_finished_workbooks_axes(tmp_path, inputs):
    """The exercise's charts are drawn over cells that are empty (0) at first; their fixed axes
    are the finished workbook's, so each curve a student fills in appears on its chart (the
    energy axis was 0–1 J and TimeState's 1e-302 wide while they were taken from the zeros)."""
    from charts_xml import charts

    p = Params(**inputs)
    finished, task_file = tmp_path / "finished.xlsx", tmp_path / "exercise.xlsx"
    finished.write_bytes(workbook.package(workbook.build(p)))
    task_file.write_bytes(exercise.package(exercise.build(p)))
    want, got = charts(finished), charts(task_file)
    assert set(got) == set(want) and len(want) == 7
    for title in want:
        assert got[title]["axes"] == want[title]["axes"], title
        assert got[title]["plot_layout"] == want[title]["plot_layout"], title
