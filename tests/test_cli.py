"""The command line: defaults, messages, exit codes, atomic and reproducible output."""
from __future__ import annotations

import os
import subprocess
import sys

import pytest

from workbooks import cached
from xlbuild.cli import main
from xlbuild.layout import MASS_SPRING as L


def run(tmp_path, *args):
    return subprocess.run([sys.executable, "-m", "xlbuild", *args], cwd=tmp_path,
                          capture_output=True, text=True, timeout=60)


def test_default_build_is_figure2(tmp_path):
    r = run(tmp_path)
    assert r.returncode == 0, r.stderr
    out = tmp_path / "mass_spring.xlsx"
    assert r.stdout.strip().startswith("mass_spring.xlsx: under-damped, ω = 6.998")
    values = cached(out)[L.name]
    assert [values[c] for c in ("C4", "C5", "C6", "J4", "J5", "J7")] == [5.1, 2.3, 250, 1.9, 1.6, 0.04]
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
    existing = tmp_path / "mass_spring.xlsx"
    existing.write_bytes(b"the teacher's earlier file")
    r = run(tmp_path, *args)
    assert r.returncode == 2
    assert r.stdout == ""
    lines = r.stderr.splitlines()
    assert len(lines) == 1 and lines[0].startswith("xlbuild: error: ") and names in lines[0], r.stderr
    if "(" in names:  # a range error names the allowed range
        assert " to " in lines[0] and "got" in lines[0]
    assert existing.read_bytes() == b"the teacher's earlier file"
    assert sorted(f.name for f in tmp_path.iterdir()) == ["mass_spring.xlsx"]


def test_failed_write_leaves_existing_file_and_no_temp(tmp_path, monkeypatch):
    """Atomic write: if writing fails midway, the old file survives and no temporary remains."""
    from xlbuild import workbook

    target = tmp_path / "lesson.xlsx"
    target.write_bytes(b"old")

    def broken(sheets, out, macros=False):
        out.write(b"PK partial")
        raise OSError("disk full")

    monkeypatch.setattr(workbook, "write", broken)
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
    assert (values["J4"], values["J5"]) == (-0.1, -0.5)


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
