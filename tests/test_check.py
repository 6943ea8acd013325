"""`xlbuild check` (issue 14): returned workbooks graded by xlbuild's own computation in one
LibreOffice session, never by the file's check cells or cached values.

Returned files are made the way students make them (tests/support/students.py: the model student, the
mistake catalogue; here also typed values, a formula that ignores a parameter, an edited check
cell, files saved by LibreOffice as .xlsx and .ods, a renamed file, two files with one
identity). The expected grades are the catalogue's: each mistake fails its own task only.
"""
from __future__ import annotations

import csv
import json
import re
import shutil
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import hostile
import openpyxl
import pytest
import spreadsheets as ss
from students import FIG3, MISTAKES, model_student, write

from xlbuild.build import exercise, workbook
from xlbuild.classroom import manifest
from xlbuild.cli import main
from xlbuild.core import tasks as catalogue
from xlbuild.core.address import rc
from xlbuild.core.layout import MASS_SPRING as MS
from xlbuild.core.layout import SHEETS
from xlbuild.core.params import Params
from xlbuild.grading import check, judge, office, results
from xlbuild.grading import expected as reading


def _lo_copy(src: Path, out: Path, fmt: str, work: Path) -> Path:
    """`src` opened and saved by LibreOffice as `fmt` (xlsx or ods), the way a student on
    LibreOffice hands it back (`work`: a folder for LibreOffice's profile and output)."""
    ss.require_programs("soffice")
    folder = work / f"lo-{fmt}"
    folder.mkdir(exist_ok=True)
    profile = work / "lo-profile"
    subprocess.run(["soffice", f"-env:UserInstallation={profile.as_uri()}", "--headless", "--norestore",
                    "--convert-to", "xlsx:Calc MS Excel 2007 XML" if fmt == "xlsx" else "ods",
                    "--outdir", str(folder), str(src)], check=True, capture_output=True, timeout=180)
    made = folder / f"{src.stem}.{fmt}"
    shutil.move(made, out)
    return out


def _edit(path: Path, out: Path, edit) -> Path:
    wb = openpyxl.load_workbook(path)
    edit(wb)
    wb.save(out)
    return out


@pytest.fixture(scope="module")
def corpus(tmp_path_factory):
    """Name -> a returned file, all in one folder (graded together, as a teacher would)."""
    work = tmp_path_factory.mktemp("made")
    back = tmp_path_factory.mktemp("returned")
    fin = write(work / "finished.xlsx", workbook.build(Params()))
    ex = write(work / "exercise.xlsx", exercise.build(Params()))
    fin3 = write(work / "finished3.xlsx", workbook.build(Params(**FIG3)))
    ex3 = write(work / "exercise3.xlsx", exercise.build(Params(**FIG3)))
    out = {"finished": shutil.copy(fin, back / "finished.xlsx"),
           "empty": shutil.copy(ex, back / "empty.xlsx"),
           "model": model_student(fin, ex, back / "model.xlsx"),
           "model figure 3": model_student(fin3, ex3, back / "model3.xlsx")}
    for i, (name, (edit, _)) in enumerate(MISTAKES.items()):
        out[name] = model_student(fin, ex, back / f"mistake{i}.xlsx", edit)
    def put(name, value):
        return lambda wb: wb[MS.name].__setitem__(MS.cells[name], value)

    # right for c = 2.3 only, and ω as figure 2's number
    model = out["model"]
    out["α with c typed in"] = _edit(model, back / "alpha-c.xlsx", put("alpha", f"=2.3/(2*{MS.ref('m')})"))
    out["ω typed as a number"] = _edit(model, back / "omega-number.xlsx", put("omega", 6.997768359599349))
    sign = out["u: e^(+αt), a sign error in the exponent"]
    out["check cell edited"] = _edit(sign, back / "edited-check.xlsx", _set_check_u)
    out["model uncapped"] = model_student(fin, ex, back / "model-uncapped.xlsx", cap=False)
    unstable = Params(dt=UNSTABLE_DT)
    fin5, ex5 = write(work / "finished5.xlsx", workbook.build(unstable)), \
        write(work / "exercise5.xlsx", exercise.build(unstable))
    out["capped, Δt where every method reaches the cap"] = model_student(fin5, ex5, back / "capped5.xlsx")
    out["uncapped, Δt where every method reaches the cap"] = model_student(fin5, ex5, back / "uncapped5.xlsx",
                                                                          cap=False)
    out["an extra sheet"] = _edit(model, back / "extra-sheet.xlsx", lambda wb: wb.create_sheet("My notes"))
    out["no Numerics sheet"] = _edit(model, back / "no-numerics.xlsx", _without_numerics)
    out["saved by LibreOffice as xlsx"] = _lo_copy(model, back / "lo-saved.xlsx", "xlsx", work)
    out["saved by LibreOffice as ods"] = _lo_copy(model, back / "lo-saved.ods", "ods", work)
    return back, out


def _without_numerics(wb) -> None:
    """The file as an exercise made before Numerics was: no Numerics sheet, Δt a number of its
    own (now MassSpring's J7 is the Numerics Δt bar's)."""
    wb.remove(wb[SHEETS["numerics"].name])
    wb[MS.name][MS.cells["dt"]] = Params().dt


UNSTABLE_DT = 0.5  # ω₀·Δt = 3.5 at figure 2's m, k: Euler, Euler–Cromer and RK4 all reach ±1E+100
N = len(catalogue.TASKS)


def _set_check_u(wb) -> None:
    """CHECK_U's cell overwritten with 1 (✓), as a student who wants a ✓ would."""
    sheet, ref = wb.defined_names["CHECK_U"].attr_text.split("!")
    wb[sheet.strip("'")][ref.replace("$", "")] = 1


@pytest.fixture(scope="module")
def graded(corpus):
    """(name -> Graded, the unchecked files, seconds, the soffice workers started), one batch."""
    folder, files = corpus
    started = []
    spawn = office.Calculator.start

    def counted(self):
        if self.proc is None:
            started.append(self)
        spawn(self)

    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(office.Calculator, "start", counted)
        t = time.monotonic()
        done, unchecked = check.grade_files([folder])
        seconds = time.monotonic() - t
    by_path = {g.file.resolve(): g for g in done}
    marks = {name: by_path.get(Path(path).resolve()) for name, path in files.items()}
    return marks, unchecked, seconds, len(started)


def _failed(g) -> dict[str, results.TaskResult]:
    return {t.task: t for t in g.tasks if not t.passed}


@pytest.mark.parametrize("name", ["finished", "model", "model figure 3", "saved by LibreOffice as xlsx",
                                  "saved by LibreOffice as ods", "model uncapped", "an extra sheet",
                                  "capped, Δt where every method reaches the cap",
                                  "uncapped, Δt where every method reaches the cap"])
def test_right_workbooks_pass_every_task(graded, name):
    """Every task right, the Numerics ones included, their steps capped at ±1E+100 or not; at
    Δt = 0.5 s the methods reach the cap (the uncapped columns overflow to #NUM! further
    down): the rows from there on are not judged."""
    g = graded[0][name]
    assert g is not None, f"{name} was not graded: {graded[1]}"
    assert (g.score, g.max_score) == (N, N), _failed(g)


def test_the_unstable_files_really_reach_the_cap(corpus):
    """The harness: at Δt = 0.5 s each method's u or v reaches ±1E+100 in the capped model
    student's columns and goes far beyond it in the uncapped one's, which overflow to an error
    somewhere, in LibreOffice (so the test above saw both)."""
    from batch import libreoffice_batch

    folder, files = corpus
    nu = SHEETS["numerics"]
    tab = nu.tables["table"]
    capped, uncapped = libreoffice_batch([str(files[f"{kind}, Δt where every method reaches the cap"])
                                          for kind in ("capped", "uncapped")])
    overflowed = []
    for method in reading.MARCHES.values():
        spots = [tab.cell(f"{method}_{x}", i) for x in "uv" for i in range(tab.rows)]
        assert max(abs(ss.cell(capped[nu.name], x)) for x in spots) == 1e100, method
        mine = [ss.cell(uncapped[nu.name], x) for x in spots]
        overflowed.append(any(isinstance(x, ss.CellError) for x in mine))
        assert overflowed[-1] or max(mine) > 1e200, method
    assert any(overflowed)


def test_a_file_without_the_numerics_sheet_is_graded(graded):
    """A workbook without Numerics (an exercise made before it) is graded: its MassSpring and
    TimeState tasks right, the Numerics ones empty."""
    g = graded[0]["no Numerics sheet"]
    assert g is not None, graded[1]
    failed = _failed(g)
    assert set(failed) == set(reading.MARCHES) and {t.why for t in failed.values()} == {"is empty"}


def test_the_empty_exercise_fails_every_task_as_empty(graded):
    g = graded[0]["empty"]
    assert g.score == 0 and {t.why for t in g.tasks} == {"is empty"}


@pytest.mark.parametrize("mistake", list(MISTAKES))
def test_each_mistake_fails_its_own_task_and_no_other(graded, mistake):
    g = graded[0][mistake]
    own = MISTAKES[mistake][1]
    failed = _failed(g)
    assert set(failed) == {own}, failed
    assert failed[own].cell and failed[own].why


def test_the_feedback_names_the_likely_mistake(graded):
    g = graded[0]
    drift = _failed(g["u: u0 without $, drifting on fill-down"])["U"]
    tab = MS.tables["table"]
    assert drift.cell == f"{MS.name}!{tab.cell('u', 1)}"
    assert "moves on fill-down" in drift.why and f"{MS.cells['u0'][0]}${MS.cells['u0'][1:]}" in drift.why
    typed = _failed(g["t: typed as numbers"])["TIME"]
    assert "typed value" in typed.why
    assert "typed value" in _failed(g["ω typed as a number"])["OMEGA_ALPHA"].why
    # each mistake the test made, named in the words of what it is
    for mistake, task, words in (("u: e^(+αt), a sign error in the exponent", "U", "e^(+αt)"),
                                 ("u: the sin term's coefficient missing", "U", "no coefficient"),
                                 ("u: the sin term's coefficient not divided by ω", "U", "not divided by ω"),
                                 ("ω taken as √(k/m)", "OMEGA_ALPHA", "√(k/m)"),
                                 ("v: u shifted by a row", "V", "u of the next row"),
                                 ("euler: the acceleration's sign lost", "EULER", "wrong sign"),
                                 ("euler: Δt without $, drifting on fill-down", "EULER", "on fill-down"),
                                 ("euler-cromer: u from the v of the row above (plain Euler)", "EULER_CROMER",
                                  "plain Euler"),
                                 ("rk4: Δt in k2 where Δt/2 belongs", "RK4", "half step")):
        why = _failed(g[mistake])[task].why
        assert words in why, (mistake, why)
    # a Numerics mistake's first wrong cell: the earliest row's (k2's own row, not u's next)
    nu = SHEETS["numerics"].tables["table"]
    for mistake, task, where in (("rk4: Δt in k2 where Δt/2 belongs", "RK4", nu.cell("rk4_k2", 0)),
                                 ("euler-cromer: u from the v of the row above (plain Euler)", "EULER_CROMER",
                                  nu.cell("euler_cromer_u", 1)),
                                 ("euler: the acceleration's sign lost", "EULER", nu.cell("euler_v", 1))):
        assert _failed(g[mistake])[task].cell == f"{SHEETS['numerics'].name}!{where}", mistake


def test_a_formula_right_only_for_the_files_own_inputs_fails_on_the_checkers(graded):
    failed = _failed(graded[0]["α with c typed in"])
    assert set(failed) == {"OMEGA_ALPHA"} and "own inputs only" in failed["OMEGA_ALPHA"].why


def test_an_edited_check_cell_does_not_change_the_grade(graded):
    failed = _failed(graded[0]["check cell edited"])
    assert set(failed) == {"U"}


def test_one_libreoffice_session_and_a_time_bound(graded):
    marks, unchecked, seconds, started = graded
    assert unchecked == [] and all(marks.values())
    assert started == 1, f"{started} soffice sessions for {len(marks)} files"
    assert seconds < 3 * len(marks) + 30, seconds  # ~0.5-1 s a file


def test_the_checker_reads_the_files_inputs_not_figure_2s(corpus):
    """Figure 3's model student graded right means its own m, c, k were read: the same file
    graded as if it held figure 2's inputs would fail U."""
    folder, files = corpus
    with office.Calculator() as calc, \
            calc.open(files["model figure 3"], reading.area(), reading.formula_area()) as book:
        inputs = reading.file_inputs(book.values)
        assert (inputs.params.m, inputs.params.c, inputs.params.k) == (FIG3["m"], FIG3["c"], FIG3["k"])
        wrong = reading.Inputs(Params(), inputs.time_row)
        result = judge.judge(catalogue.BY_NAME["U"], book.values, reading.expected(wrong))
        assert not result.passed


def test_a_file_that_takes_too_long_is_killed_and_the_next_one_checked(corpus):
    folder, files = corpus
    with office.Calculator(timeout=0.05) as calc:
        with pytest.raises(office.Failed, match="timed out"), \
                calc.open(files["model"], reading.area(), reading.formula_area()):
            pass
        assert calc.proc is None  # the worker and its soffice killed
        calc.timeout = 60
        with calc.open(files["model"], reading.area(), reading.formula_area()) as book:
            p = reading.file_inputs(book.values).params
            assert (p.m, p.c, p.k, p.u0, p.v0) == (5.1, 2.3, 250, 1.9, 1.6)
    assert not ss.processes_mentioning(str(calc.folder))


# -- identity, manifests and the command line ----------------------------------------------------

@pytest.fixture(scope="module")
def returned_set(tmp_path_factory):
    """A class set of exercises for three students, handed back: A1 right, A2 with a mistake
    and renamed, A3's file handed in twice (once as A1's file name)."""
    root = tmp_path_factory.mktemp("class")
    roster = root / "roster.csv"
    roster.write_text("First name;Surname;ID number;Email address\nAna;Silva;A1;ana@x.pt\n"
                      "João;Sá;A2;joao@x.pt\nInês;Côrte-Real;A3;ines@x.pt\n", encoding="utf-8")
    assert main(["class", str(roster), "-o", str(root / "set"), "--exercise", "--seed", "3"]) == 0
    rows = [e.columns for e in manifest.read(root / "set" / "manifest.csv")]
    back = root / "back"
    back.mkdir()
    for row in rows:
        p = Params(**{n: float(row[n]) for n in ("m", "c", "k", "u0", "v0", "dt")})
        fin = write(root / f"fin-{row['id']}.xlsx", workbook.build(p))
        mistake = MISTAKES["v: u shifted by a row"][0] if row["id"] == "A2" else None
        model_student(fin, root / "set" / row["file"], back / row["file"], mistake)
    by_id = {r["id"]: r for r in rows}
    (back / by_id["A2"]["file"]).rename(back / "my homework.xlsx")
    shutil.copy(back / by_id["A3"]["file"], back / "A3 again.xlsx")
    (back / by_id["A1"]["file"]).rename(back / "A1 original.xlsx")
    shutil.copy(back / by_id["A3"]["file"], back / by_id["A1"]["file"])  # A3's work under A1's name
    (back / "notes.docx").write_bytes(b"PK\x03\x04 not really")
    return root, back, by_id


def test_identity_comes_from_the_properties_even_when_renamed(returned_set):
    root, back, by_id = returned_set
    done, unchecked = check.grade_files([back], manifest.read(root / "set" / "manifest.csv"))
    got = {g.file.name: g for g in done}
    assert got["my homework.xlsx"].student.id == "A2" and got["my homework.xlsx"].student.email == "joao@x.pt"
    assert set(_failed(got["my homework.xlsx"])) == {"V"}
    assert got["A1 original.xlsx"].student.id == "A1" and got["A1 original.xlsx"].score == N
    impostor = got[by_id["A1"]["file"]]
    assert impostor.student.id == "A3"
    assert any("A1's file" in f and "prepared for A3" in f for f in impostor.flags), impostor.flags
    assert any("the same student as" in f for f in got["A3 again.xlsx"].flags)
    assert [u.file.name for u in unchecked] == ["notes.docx"]


def test_the_cli_writes_the_gradebooks_and_feedback(returned_set, tmp_path, capsys):
    root, back, by_id = returned_set
    manifest = root / "set" / "manifest.csv"
    code = main(["check", str(back), "--manifest", str(manifest), "--grades", str(tmp_path / "moodle.csv"),
                 "--format", "moodle", "--assignment", "Spring", "--feedback", str(tmp_path / "fb"),
                 "--json", str(tmp_path / "all.json")])
    out, err = capsys.readouterr()
    assert code == 1  # notes.docx could not be checked
    assert "notes.docx" in out and "✓" in out and "✗" in out
    with open(tmp_path / "moodle.csv", encoding="utf-8-sig", newline="") as f:
        rows = list(csv.reader(f))
    assert rows[0] == ["ID number", "Email address", "Assignment: Spring (Real)", "Feedback"]
    grades = {r[0]: r for r in rows[1:]}
    assert grades["A2"][1] == "joao@x.pt" and float(grades["A2"][2]) == N - 1
    texts = {p.name: p.read_text(encoding="utf-8") for p in (tmp_path / "fb").iterdir()}
    a2 = next(t for n, t in texts.items() if n.startswith("A2"))
    assert "V" in a2 and MS.name in a2
    data = json.loads((tmp_path / "all.json").read_text(encoding="utf-8"))
    assert {u["file"].rsplit("/", 1)[-1] for u in data["unchecked"]} == {"notes.docx"}
    assert main(["check", str(back / "A1 original.xlsx"), "--grades", str(tmp_path / "c.csv"),
                 "--format", "canvas", "--manifest", str(manifest), "--assignment", "Spring (4821)"]) == 0
    with open(tmp_path / "c.csv", encoding="utf-8-sig", newline="") as f:
        canvas = list(csv.reader(f))
    assert canvas[0] == ["Student", "ID", "SIS User ID", "SIS Login ID", "Section", "Spring (4821)"]


BAD_USAGE = [
    (["--format", "excel"], "--format must be one of"),
    (["--timeout", "0"], "--timeout must be"),
    (["--manifest", "/no/such/manifest.csv"], "--manifest: cannot read"),
    (["--grades", "/no/such/folder/g.csv"], "--grades: cannot write"),
    (["--points", "0"], "--points must be a number greater than 0"),
    (["--points", "ten"], "--points must be a number greater than 0"),
]


def test_an_output_that_is_an_input_is_refused_and_left_as_it_was(corpus, capsys, tmp_path):
    """--grades (or --json, --feedback) naming the manifest or a returned file would overwrite
    what is read: refused before anything is read or written."""
    folder, files = corpus
    manifest = tmp_path / "manifest.csv"
    manifest.write_bytes(b"the teacher's manifest")
    before = files["model"].read_bytes()
    for option, target in (("--grades", manifest), ("--json", files["model"]), ("--feedback", folder)):
        code = main(["check", str(files["model"]), str(folder), "--manifest", str(manifest), option,
                     str(target)])
        out, err = capsys.readouterr()
        assert code == 2 and out == "" and err.count("\n") == 1 and "is one of the inputs" in err, err
    assert manifest.read_bytes() == b"the teacher's manifest" and files["model"].read_bytes() == before


def test_points_scale_the_grade(returned_set, tmp_path):
    root, back, _ = returned_set
    out = tmp_path / "g.csv"
    assert main(["check", str(back / "A1 original.xlsx"), "--manifest", str(root / "set" / "manifest.csv"),
                 "--grades", str(out), "--format", "moodle", "--points", "100"]) == 0
    with open(out, encoding="utf-8-sig", newline="") as f:
        rows = list(csv.reader(f))
    assert rows[1][:3] == ["A1", "ana@x.pt", "100"]  # 11 of 11 tasks, on a 0-100 grade item


@pytest.mark.parametrize("args,words", BAD_USAGE, ids=[w for _, w in BAD_USAGE])
def test_usage_errors_exit_2_with_one_line(corpus, capsys, args, words):
    folder, files = corpus
    assert main(["check", str(files["model"]), *args]) == 2
    out, err = capsys.readouterr()
    assert out == "" and err.count("\n") == 1 and words in err, err


def test_a_missing_path_is_a_usage_error(tmp_path, capsys):
    assert main(["check", str(tmp_path / "nothing here")]) == 2
    assert "no such file" in capsys.readouterr().err


def test_links_are_not_followed_even_past_the_gate(tmp_path):
    """Defence in depth: a workbook with an external reference to a local web server, opened
    by the checker's LibreOffice directly (the gate would refuse it first), contacts nothing."""
    server = socket.socket()
    server.bind(("127.0.0.1", 0))
    server.listen(5)
    server.settimeout(0.2)
    port = server.getsockname()[1]
    contacted = []

    def listen():
        deadline = time.monotonic() + 30
        while time.monotonic() < deadline and not contacted:
            try:
                contacted.append(server.accept())
            except (TimeoutError, OSError):
                continue

    thread = threading.Thread(target=listen, daemon=True)
    thread.start()
    path = tmp_path / "linked.xlsx"
    wb = openpyxl.Workbook()
    ws = wb.active
    ws.title = MS.name
    wb.create_sheet(SHEETS["time_state"].name)
    ws["A1"] = f"=WEBSERVICE(\"http://127.0.0.1:{port}/x\")"
    ws["A2"] = f"='http://127.0.0.1:{port}/[book.xlsx]Sheet1'!A1"
    wb.save(path)
    with office.Calculator() as calc, calc.open(path, {MS.name: ["A1:B3"]}, {}):
        pass
    thread.join(timeout=5)
    server.close()
    assert contacted == [], "LibreOffice contacted the address"


def test_the_worker_runs_without_xlbuild(tmp_path):
    """office_worker.py runs under the system Python with uno, which has none of xlbuild's
    dependencies: it imports only the standard library and uno."""
    text = Path(office.WORKER).read_text(encoding="utf-8")
    imports = set(re.findall(r"^(?:from|import) ([\w.]+)", text, re.M))
    assert imports <= {"json", "os", "subprocess", "sys", "time", "uno", "com.sun.star.beans",
                       "com.sun.star.connection"}, imports


def test_the_cli_on_good_files_and_the_hostile_corpus(corpus, tmp_path):
    """`xlbuild check` on a folder of two right workbooks and the hostile corpus: the right
    ones graded every task right, each hostile file refused with its one line, exit 1; the Workbook_Open
    macro never ran; the XXE file's secret is nowhere in any output; a bounded time."""
    folder, files = corpus
    mixed = tmp_path / "inbox"
    mixed.mkdir()
    outside = tmp_path / "outside"
    outside.mkdir()
    secret = outside / "secret.txt"
    secret.write_text("TOP-SECRET-7f3a9c\n")
    marker = outside / "macro-ran.txt"
    shutil.copy(files["model"], mixed / "good-model.xlsx")
    shutil.copy(files["saved by LibreOffice as ods"], mixed / "good-lo.ods")
    hostile.macro_xlsm(mixed, marker)  # valid: graded (it is no exercise of ours: no task right), never run
    want = {
        hostile.zip_bomb(mixed).name: "too large",
        hostile.zip_bomb_lying(mixed).name: "zip bomb",
        hostile.billion_laughs(mixed).name: "hostile XML",
        hostile.xxe(mixed, secret).name: "hostile XML",
        hostile.random_bytes(mixed).name: "not a spreadsheet",
        hostile.pdf_renamed(mixed).name: "not a spreadsheet",
        hostile.truncated(mixed).name: "damaged",
        hostile.encrypted_ole(mixed).name: "password-protected",
        hostile.huge_sheet(mixed).name: "too large",
        hostile.external_link(mixed).name: "external link",
        hostile.webservice(mixed).name: "WEBSERVICE",
        hostile.renamed_sheet(mixed).name: "layout not recognised",
    }
    (mixed / "notes.txt").write_text("not a workbook")
    want["notes.txt"] = "not a spreadsheet"
    start = time.monotonic()
    outputs = ["--json", str(tmp_path / "r.json"), "--feedback", str(tmp_path / "fb"),
               "--grades", str(tmp_path / "g.csv")]
    r = subprocess.run([sys.executable, "-m", "xlbuild", "check", str(mixed), *outputs],
                       capture_output=True, text=True, timeout=600, cwd=tmp_path)
    seconds = time.monotonic() - start
    assert r.returncode == 1, r.stderr
    lines = r.stdout.splitlines()
    for name, words in want.items():
        mine = [line for line in lines if name in line]
        assert len(mine) == 1 and words in mine[0], (name, mine)
    data = json.loads((tmp_path / "r.json").read_text(encoding="utf-8"))
    scores = {Path(g["file"]).name: g["score"] for g in data["graded"]}
    assert scores["good-model.xlsx"] == N and scores["good-lo.ods"] == N, scores
    assert {Path(u["file"]).name for u in data["unchecked"]} == set(want)
    assert not marker.exists(), "the Workbook_Open macro ran"
    outputs = [r.stdout, r.stderr, *(p.read_text(encoding="utf-8", errors="replace")
                                    for p in tmp_path.rglob("*") if p.is_file() and p.parent != outside)]
    assert not any("TOP-SECRET-7f3a9c" in text for text in outputs)
    assert seconds < 120, seconds


def test_an_answer_nobody_waited_for_does_not_shift_the_next(corpus):
    """A recalculation sent and never waited for (an error in between) is drained before the
    next file: the next file's values are its own, not the stale answer."""
    folder, files = corpus
    with office.Calculator() as calc:
        with calc.open(files["model figure 3"], reading.area(), reading.formula_area()) as book:
            book.send({f"{MS.name}!{MS.cells['m']}": 9.5})  # never waited for
        with calc.open(files["model"], reading.area(), reading.formula_area()) as book:
            p = reading.file_inputs(book.values).params
            assert (p.m, p.k) == (5.1, 250)
            assert book.recalculate({f"{MS.name}!{MS.cells['m']}": 2.5})[MS.name][rc(MS.cells["m"])] == 2.5
