"""The command line: defaults, messages, exit codes, atomic and reproducible output."""
from __future__ import annotations

import argparse
import errno
import json
import os
import re
import subprocess
import sys

import pytest
from command import refused, run
from workbooks import cached

from xlbuild.build.request import axis
from xlbuild.cli import main, parser
from xlbuild.core.errors import ParameterError
from xlbuild.core.layout import MASS_SPRING as L
from xlbuild.core.params import Params, check


def test_default_build_is_figure2(tmp_path):
    r = run(tmp_path)
    assert r.returncode == 0, r.stderr
    out = tmp_path / "mass_spring.xlsx"
    assert r.stdout.strip().startswith("mass_spring.xlsx: under-damped, ω = 6.998")
    values = cached(out)[L.name]
    assert [values[L.cells[n]] for n in ("m", "c", "k", "u0", "v0", "dt")] == [
        5.1, 2.3, 250, 1.9, 1.6, 0.04]
    assert [f.name for f in tmp_path.iterdir()] == ["mass_spring.xlsx"], "no temporary file left"


def test_help_documents_units_and_ranges(tmp_path):
    r = run(tmp_path, "--help")
    assert r.returncode == 0
    for text in ("--m M", "kg", "0.001 to 1000", "N·s/m", "N/m", "--dt DT", "m/s", "-o PATH"):
        assert text in r.stdout, text


BAD = [
    (["--m", "abc"], "--m (mass)"),
    (["--m", "0"], "--m (mass)"),
    (["--m", "-1"], "--m (mass)"),
    (["--m", "nan"], "--m (mass)"),
    (["--k", "inf"], "--k (stiffness)"),
    (["--c", "-inf"], "--c (damping coefficient)"),
    (["--u0", "-inf"], "--u0 (initial displacement)"),
    (["--c", "-0.1"], "--c (damping coefficient)"),
    (["--c", "1001"], "--c (damping coefficient)"),
    (["--k", "0"], "--k (stiffness)"),
    (["--u0", "1e9"], "--u0 (initial displacement)"),
    (["--v0", "NaN"], "--v0 (initial velocity)"),
    (["--dt", "0"], "--dt (time step"),
    (["--dt", "2"], "--dt (time step"),
    (["--dt", ""], "--dt (time step"),
    (["--m"], "--m"),
    (["--bogus", "1"], "--bogus"),
    (["-o", "out.csv"], "-o/--output"),
    (["-o", "no/such/folder/x.xlsx"], "-o/--output"),
]


@pytest.mark.parametrize("args,names", BAD, ids=[" ".join(a) for a, _ in BAD])
def test_bad_input_one_line_exit_2_no_file(tmp_path, args, names):
    line = refused(tmp_path, *args, names=names)
    if "(" in names:  # a range error names the allowed range
        assert " to " in line and "got" in line


def _folder(tmp_path):
    (tmp_path / "d.xlsx").mkdir()
    return "d.xlsx"


def _loop(tmp_path):
    (tmp_path / "loop.xlsx").symlink_to("loop.xlsx")
    return "loop.xlsx"


UNWRITABLE = {  # id: make the case in tmp_path, return the -o value
    "a folder": _folder,
    "name over 255 bytes": lambda tmp_path: "a" * 300 + ".xlsx",
    "in /proc": lambda tmp_path: "/proc/x.xlsx",
    "empty": lambda tmp_path: "",
    "symlink loop": _loop,
}


@pytest.mark.parametrize("case", UNWRITABLE)
def test_unwritable_output_is_refused(tmp_path, case):
    """Refused in one line, not a traceback, and not written elsewhere ('' used to write
    mass_spring.xlsx)."""
    out = UNWRITABLE[case](tmp_path)
    line = refused(tmp_path, "-o", out, names="-o/--output")
    assert repr(out[:37] + "..." if len(out) > 40 else out) in line
    if case == "a folder":
        assert list((tmp_path / "d.xlsx").iterdir()) == []
    if case == "symlink loop":
        assert (tmp_path / "loop.xlsx").is_symlink()


def test_read_only_folder_is_refused(tmp_path):
    ro = tmp_path / "ro"
    ro.mkdir()
    (ro / "x.xlsx").write_bytes(b"old")
    ro.chmod(0o555)
    try:
        if os.access(ro, os.W_OK):  # root ignores the mode bits; sysfs refuses even root
            assert os.path.isdir("/sys"), "running as root: /sys is the folder root cannot write"
            refused(tmp_path, "-o", "/sys/x.xlsx", names="-o/--output")
            assert not os.path.exists("/sys/x.xlsx")
        else:
            refused(tmp_path, "-o", "ro/x.xlsx", names="-o/--output")
        assert (ro / "x.xlsx").read_bytes() == b"old" and os.listdir(ro) == ["x.xlsx"]
    finally:
        ro.chmod(0o755)


@pytest.mark.parametrize("existing", [True, False], ids=["target exists", "dangling link"])
def test_symlink_stays_a_link_and_its_target_gets_the_workbook(tmp_path, existing):
    (tmp_path / "lessons").mkdir()
    if existing:
        (tmp_path / "lessons" / "week1.xlsx").write_bytes(b"old")
    (tmp_path / "current.xlsx").symlink_to("lessons/week1.xlsx")
    r = run(tmp_path, "-o", "current.xlsx")
    assert r.returncode == 0, r.stderr
    assert os.readlink(tmp_path / "current.xlsx") == "lessons/week1.xlsx"
    assert (tmp_path / "lessons" / "week1.xlsx").read_bytes()[:2] == b"PK"
    assert os.listdir(tmp_path / "lessons") == ["week1.xlsx"], "no temporary file left"
    assert sorted(os.listdir(tmp_path)) == ["current.xlsx", "lessons"]


def test_write_error_is_one_line_and_leaves_no_temp(tmp_path, monkeypatch, capsys):
    """An OSError while writing (here the rename, as on a full disk) is one line and exit 2;
    the old file survives and the temporary file is removed."""
    from xlbuild.build import output

    target = tmp_path / "lesson.xlsx"
    target.write_bytes(b"old")

    def full(src, dst):
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    monkeypatch.setattr(output.os, "replace", full)
    assert main(["-o", str(target)]) == 2
    out, err = capsys.readouterr()
    assert out == "" and len(err.splitlines()) == 1, err
    assert err.startswith("xlbuild: error: -o/--output: cannot write '")
    assert err.endswith(f": {os.strerror(errno.ENOSPC)}\n")
    assert target.read_bytes() == b"old"
    assert [f.name for f in tmp_path.iterdir()] == ["lesson.xlsx"]


NOT_PLAIN = ["５", "٣", "1_0", "0x10", " 5", "5 ", "1e", "", "infinity", "5\n"]


@pytest.mark.parametrize("option,names", [("--m", "--m (mass)"), ("--t-axis", "--t-axis")],
                         ids=["--m", "--t-axis"])
@pytest.mark.parametrize("value", NOT_PLAIN, ids=[repr(v) for v in NOT_PLAIN])
def test_numbers_only_in_plain_ascii_form(tmp_path, option, names, value):
    """float() takes '５', '٣', '1_0' and ' 5 '; the CLI takes plain ASCII decimals only."""
    line = refused(tmp_path, option, value, names=names)
    assert line.endswith(f"; got {value!r}")


def test_plain_numbers_accepted_and_the_library_refuses_the_same():
    for text in ["5", "-.5", "+2", "1e-3", "1E3", "2.", ".5"]:
        assert check("v0", text) == float(text)
        assert axis("t", text.lstrip("+-")) == float(text.lstrip("+-"))
    assert Params(m=5).m == 5.0 and Params(m="2.5").m == 2.5
    for bad in ["５", "1_0", " 5", True]:
        with pytest.raises(ParameterError, match=r"^--m \(mass\) must be a number from"):
            Params(m=bad)


@pytest.mark.parametrize("args", [["--tim", "1"], ["--ou", "x.xlsx"]], ids=["--tim", "--ou"])
def test_no_abbreviations(tmp_path, args):
    refused(tmp_path, *args, names=args[0])


TWICE = [["--m", "abc", "--m", "2"], ["--m", "2", "--m", "3"], ["--macros", "--macros"],
         ["-o", "a.xlsx", "--output", "b.xlsx"], ["--t-axis", "1", "--t-axis=2"]]


@pytest.mark.parametrize("args", TWICE, ids=[" ".join(a) for a in TWICE])
def test_repeated_option_is_refused(tmp_path, args):
    assert "given twice" in refused(tmp_path, *args, names=args[0])


LACKING = [["--m", "-o", "x.xlsx"], ["--m", "--c", "1"], ["-o", "--macros"],
           ["--u0", "--output=x.xlsx"]]


@pytest.mark.parametrize("args", LACKING, ids=[" ".join(a) for a in LACKING])
def test_option_followed_by_an_option_lacks_its_value(tmp_path, args):
    """'--m -o x.xlsx': --m has no value (argparse used to be handed '--m=-o')."""
    line = refused(tmp_path, *args, names=f"argument {args[0]}")
    assert "expected one argument" in line


LONG = "1" * 100_000
TOO_LONG = {
    "--m": (["--m", LONG], "--m (mass)"),
    "--t-axis": (["--t-axis", LONG], "--t-axis"),
    "-o": (["-o", "a" * 100_000 + ".xlsx"], "-o/--output"),
    "unrecognized": (["--bogus", LONG], "--bogus"),
    "--macros=": (["--macros=" + LONG], "--macros"),
}


@pytest.mark.parametrize("case", TOO_LONG)
def test_long_values_are_cut_to_40_characters(tmp_path, case):
    args, names = TOO_LONG[case]
    line = refused(tmp_path, *args, names=names)
    assert len(line) < 200 and "..." in line


NEWLINES = {
    "--m range": (["--m", "\n5000"], "--m (mass)"),
    "--m not a number": (["--m", "1\n2"], "--m (mass)"),
    "--t-axis": (["--t-axis", "\n2e6"], "--t-axis"),
    "-o": (["-o", "no\nsuch/x.xlsx"], "-o/--output"),
    "unrecognized": (["--bo\ngus"], "--bo"),
    "line separator": (["--bo\u2028gus"], "--bo"),
}


@pytest.mark.parametrize("case", NEWLINES)
def test_newline_in_a_value_stays_on_one_line(tmp_path, case):
    args, names = NEWLINES[case]
    refused(tmp_path, *args, names=names)


def test_failed_write_leaves_existing_file_and_no_temp(tmp_path, monkeypatch):
    """Atomic write: if writing fails midway, the old file survives and no temporary remains."""
    from xlbuild.build import writer

    target = tmp_path / "lesson.xlsx"
    target.write_bytes(b"old")

    def broken(sheets, out, vba_modules=None, properties=None):
        out.write(b"PK partial")
        raise OSError("disk full")

    monkeypatch.setattr(writer, "write", broken)
    with pytest.raises(OSError):
        main(["-o", str(target)])
    assert target.read_bytes() == b"old"
    assert [f.name for f in tmp_path.iterdir()] == ["lesson.xlsx"]


def test_identical_inputs_give_identical_bytes(tmp_path):
    a, b = tmp_path / "a.xlsx", tmp_path / "b.xlsx"
    assert main(["--m", "1.9", "--c", "0.4", "--k", "51", "-o", str(a)]) == 0
    assert main(["--m", "1.9", "--c", "0.4", "--k", "51", "-o", str(b)]) == 0
    assert a.read_bytes() == b.read_bytes()
    c = tmp_path / "c.xlsx"
    assert main(["--m", "1.9", "--c", "0.5", "--k", "51", "-o", str(c)]) == 0
    assert c.read_bytes() != a.read_bytes()


def test_overwrites_existing_output(tmp_path):
    target = tmp_path / "x.xlsx"
    target.write_bytes(b"old")
    assert main(["-o", str(target)]) == 0
    assert target.read_bytes()[:2] == b"PK"
    assert oct(os.stat(target).st_mode & 0o777) != oct(0o600)


def test_negative_values_in_any_notation(tmp_path):
    out = tmp_path / "neg.xlsx"
    assert main(["--u0", "-1e-1", "--v0", "-.5", "-o", str(out)]) == 0
    values = cached(out)[L.name]
    assert (values[L.cells["u0"]], values[L.cells["v0"]]) == (-0.1, -0.5)


def test_over_damped_summary(tmp_path, capsys):
    assert main(["--c", str(3 * (5.1 * 250) ** 0.5), "-o", str(tmp_path / "o.xlsx")]) == 0
    out = capsys.readouterr().out
    assert "over-damped" in out and "ω = 0 rad/s" in out


def test_macros_variant_is_reproducible_and_only_with_xlsm(tmp_path):
    """-o *.xlsm (or --macros) writes the macro-enabled variant; same inputs, same bytes; the
    .xlsx never holds a VBA project."""
    import zipfile

    a, b, plain = tmp_path / "a.xlsm", tmp_path / "b.xlsm", tmp_path / "p.xlsx"
    assert main(["-o", str(a)]) == 0 and main(["--macros", "-o", str(b)]) == 0
    assert a.read_bytes() == b.read_bytes()
    assert "xl/vbaProject.bin" in zipfile.ZipFile(a).namelist()
    assert main(["-o", str(plain)]) == 0
    assert not any("vba" in n.lower() for n in zipfile.ZipFile(plain).namelist())
    r = run(tmp_path, "--macros")
    assert r.returncode == 0 and (tmp_path / "mass_spring.xlsm").exists(), r.stderr


# --- what the sheet holds and the CLI says (issue 9) ---

@pytest.mark.parametrize("args,regime,cell,value", [
    (["--m", "1000", "--c", "1.999999998", "--k", "0.001"], "under-damped", L.cells["c"],
     1.999999998),
    (["--c", "1e-11"], "under-damped", L.cells["c"], 1e-11),
    (["--m", "5.1000000001"], "under-damped", L.cells["m"], 5.1000000001),
    (["--m", "1000", "--c", "2", "--k", "0.001"], "critically damped", L.cells["c"], 2.0),
])
def test_the_sheet_holds_the_typed_value_and_the_cli_says_its_regime(tmp_path, args, regime,
                                                                     cell, value):
    r = run(tmp_path, *args, "-o", "x.xlsx")
    assert r.returncode == 0, r.stderr
    assert f"x.xlsx: {regime}," in r.stdout
    values = cached(tmp_path / "x.xlsx")[L.name]
    # the typed value, never a neighbouring grid value: to the last bit where the bar's /10
    # can give it, else within one unit of the last place (1.9999999980000003 for 1.999999998)
    assert abs(values[cell] - value) <= 2.3e-16 * value
    assert values[L.cells["regime"]] == regime


@pytest.mark.parametrize("args,warning", [
    (["--m", "1", "--c", "0", "--k", "1000", "--dt", "0.2"], "too coarse"),  # period 0.199 s
    (["--m", "1000", "--c", "0", "--k", "0.001"], "ends before"),  # period 6283 s, table 20 s
    (["--m", "0.001", "--c", "1000", "--k", "100000", "--dt", "1"], "too coarse"),  # decays in 2 ms
    ([], None),
    (["--m", "1.9", "--c", "0.4", "--k", "51"], None),
])
def test_coarse_or_short_time_step_warns_in_the_cli_and_the_sheet(tmp_path, args, warning):
    r = run(tmp_path, *args, "-o", "x.xlsx")
    assert r.returncode == 0, r.stderr
    shown = cached(tmp_path / "x.xlsx")[L.name].get(L.cells["dt_warning"])  # "" reads as None
    if warning is None:
        assert r.stderr == "" and shown is None
    else:
        lines = r.stderr.splitlines()
        assert lines[0].startswith("xlbuild: warning: ") and warning in lines[0]
        assert shown and warning in shown and lines[0].startswith(f"xlbuild: warning: {shown}")
        # a Δt this coarse also makes the Numerics sheet's methods unstable (ω₀·Δt ≥ 6)
        assert all(x.startswith("xlbuild: note: on the Numerics sheet ") for x in lines[1:])


@pytest.mark.parametrize("dt,unstable", [
    # figure 2, ω₀ = 7.0 rad/s, little damping: explicit Euler grows at every Δt (|1 + λΔt| > 1
    # for λ = −α ± iω while Δt > 2α/(α² + ω²) = 0.009 s), yet visibly only when ω₀·Δt is
    # large; Euler–Cromer is stable up to ω₀·Δt = 2, RK4 up to 2√2 on the imaginary axis
    ("0.04", None),
    ("0.25", "Euler is"),  # ω₀·Δt = 1.75
    ("0.3", "Euler and Euler–Cromer are"),  # 2.10
    ("0.45", "Euler, Euler–Cromer and RK4 are"),  # 3.15
])
def test_the_cli_notes_the_methods_unstable_at_its_time_step(tmp_path, dt, unstable):
    r = run(tmp_path, "--dt", dt, "-o", "x.xlsx")
    assert r.returncode == 0, r.stderr
    notes = [x for x in r.stderr.splitlines() if x.startswith("xlbuild: note: ")]
    if unstable is None:
        assert notes == []
    else:
        assert notes == [notes[0]] and f"on the Numerics sheet {unstable} unstable at Δt = {dt} s" in notes[0]


def test_a_value_no_scroll_bar_can_hold_is_kept_without_its_bar(tmp_path):
    """u₀ = 1e-200 on the u₀ bar (−10 to 10 in steps of 0.1) would become 0: the cell keeps
    the typed value as a number, that bar is left out, and the CLI says so."""
    r = run(tmp_path, "--u0", "1e-200", "-o", "x.xlsx")
    assert r.returncode == 0, r.stderr
    assert "--u0 1e-200" in r.stderr and "no scroll bar" in r.stderr
    from workbooks import formulas_of

    assert cached(tmp_path / "x.xlsx")[L.name][L.cells["u0"]] == 1e-200
    assert L.cells["u0"] not in formulas_of(tmp_path / "x.xlsx")[L.name]
    assert L.cells["v0"] in formulas_of(tmp_path / "x.xlsx")[L.name]  # the other bars stay


# --- the subcommands: argparse subparsers, a bare `xlbuild --m 5.1` still builds ---

# every option of each parser, written here (not read from the parsers): an option added,
# renamed or dropped fails test_each_parser_defines_the_options_listed_here until it is listed
BUILD_OPTIONS = {"-h", "--help", "--m", "--c", "--k", "--u0", "--v0", "--dt", "--theta-v",
                 "--theta-u", "--theta-t", "--time-scale", "--t-axis", "--u-axis", "--v-axis",
                 "-o", "--output", "--macros", "--exercise", "--tasks", "--lang", "--version"}
SUBCOMMANDS = {"class", "check"}
COMMAND_OPTIONS = {
    "class": {"-h", "--help", "-o", "--output", "--exercise", "--tasks", "--macros", "--seed",
              "--config", "--lang"},
    "check": {"-h", "--help", "--manifest", "--grades", "--format", "--assignment", "--feedback",
              "--json", "--timeout", "--points"},
}
POSITIONALS = {"class": "ROSTER", "check": "PATH"}


def _defined(p: argparse.ArgumentParser) -> set[str]:
    """The option strings a parser defines."""
    return {s for action in p._actions for s in action.option_strings}


def _commands(p: argparse.ArgumentParser) -> dict[str, argparse.ArgumentParser]:
    """A parser's subcommands' parsers, by name."""
    (action,) = [a for a in p._actions if isinstance(a, argparse._SubParsersAction)]
    return dict(action.choices)


def _documented(help_text: str) -> tuple[set[str], set[str]]:
    """(the option strings, the subcommands) that argparse's --help lists: an option's line is
    indented two spaces ('  -o PATH, --output PATH  where …'), a subcommand's four."""
    options, commands = set(), set()
    for line in help_text.splitlines():
        if re.match(r"  -", line):
            options |= {spelling.split(" ")[0] for spelling in line[2:].split("  ")[0].split(", ")}
        elif m := re.match(r" {4}(\w+)(\s|$)", line):
            commands.add(m.group(1))
    return options, commands


def test_each_parser_defines_the_options_listed_here():
    top = parser()
    assert _defined(top) == BUILD_OPTIONS
    commands = _commands(top)
    assert set(commands) == SUBCOMMANDS
    for name, sub in commands.items():
        sub.format_help()  # a subcommand's options are added when it is used
        assert _defined(sub) == COMMAND_OPTIONS[name], name


def test_help_lists_every_build_option_and_the_subcommands(tmp_path):
    r = run(tmp_path, "--help")
    assert r.returncode == 0 and r.stderr == "", r.stderr
    options, commands = _documented(r.stdout)
    assert options == BUILD_OPTIONS, options ^ BUILD_OPTIONS
    assert commands == SUBCOMMANDS and "subcommands:" in r.stdout, commands


@pytest.mark.parametrize("command", sorted(SUBCOMMANDS))
def test_a_subcommands_help_lists_every_option_of_its_own(tmp_path, command):
    r = run(tmp_path, command, "--help")
    assert r.returncode == 0 and r.stderr == "", r.stderr
    assert r.stdout.startswith(f"usage: xlbuild {command} ")
    options, _ = _documented(r.stdout)
    assert options == COMMAND_OPTIONS[command], options ^ COMMAND_OPTIONS[command]
    assert re.search(rf"(?m)^positional arguments:\n  {POSITIONALS[command]} ", r.stdout), r.stdout
    # the workbook's own options are not the subcommand's
    assert not {"--m", "--dt", "--t-axis", "--version"} & options


@pytest.mark.parametrize("args", [["--m", "5", "check", "x.xlsx"], ["--t-axis", "3", "check", "x.xlsx"],
                                  ["--dt", "0.1", "class", "roster.csv", "-o", "set"]],
                         ids=["--m before check", "--t-axis before check", "--dt before class"])
def test_a_workbook_option_before_a_subcommand_is_refused(tmp_path, args):
    """'xlbuild --m 5 check x.xlsx' would grade and ignore --m: refused in one line, exit 2."""
    line = refused(tmp_path, *args, names=args[0])
    assert "not of a subcommand" in line, line


UNKNOWN = [(["foo"], "foo"), (["chek", "x.xlsx"], "chek"), (["--m", "5", "foo"], "foo")]


@pytest.mark.parametrize("args,word", UNKNOWN, ids=[" ".join(a) for a, _ in UNKNOWN])
def test_an_unknown_word_is_one_line_naming_it(tmp_path, args, word):
    line = refused(tmp_path, *args, names=f"unrecognized arguments: {word}")
    assert "invalid choice" not in line and "{" not in line, line  # not argparse's list of choices


@pytest.mark.parametrize("args", [[], ["--exercise", "--macros"]], ids=["xlsx", "exercise xlsm"])
def test_a_plain_build_imports_nothing_of_the_grading_or_the_classroom(tmp_path, args):
    """Building a workbook (xlbuild.cli.main in a fresh interpreter) loads neither
    xlbuild.grading nor xlbuild.classroom: their imports (LibreOffice's, the class set's) stay
    out of the teacher's plain build."""
    out = tmp_path / ("x.xlsm" if "--macros" in args else "x.xlsx")
    code = ("import json, sys\nimport xlbuild.cli\n"
            "code = xlbuild.cli.main(sys.argv[1:])\n"
            "print(json.dumps([code, sorted(sys.modules)]))\n")
    r = subprocess.run([sys.executable, "-c", code, *args, "-o", str(out)], cwd=tmp_path,
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    code, modules = json.loads(r.stdout.splitlines()[-1])
    assert code == 0 and out.is_file()
    assert "xlbuild.build.workbook" in modules  # it did build, in this interpreter
    loaded = [m for m in modules if m.split(".")[:2] in (["xlbuild", "grading"], ["xlbuild", "classroom"])]
    assert loaded == [], loaded
