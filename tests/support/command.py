"""Running xlbuild as a teacher does, in a subprocess: :func:`run` gives what it printed and its
exit status; :func:`refused` runs it on bad input and checks the refusal (exit 2, one line on
stderr naming the option, nothing written or left behind)."""
from __future__ import annotations

import subprocess
import sys
from pathlib import Path


def run(folder: Path, *args: str, timeout: float = 120) -> subprocess.CompletedProcess:
    """`python -m xlbuild ARGS` in `folder`: its exit status, stdout and stderr as text."""
    return subprocess.run([sys.executable, "-m", "xlbuild", *args], cwd=folder,
                          capture_output=True, text=True, timeout=timeout)


def refused(folder: Path, *args: str, names: str) -> str:
    """Run xlbuild and check the refusal: exit 2, no stdout, one stderr line starting
    'xlbuild: error: ' and naming `names`, an existing workbook and the folder untouched; the
    line."""
    existing = folder / "mass_spring.xlsx"
    existing.write_bytes(b"the teacher's earlier file")
    before = sorted(f.name for f in folder.iterdir())
    r = run(folder, *args)
    assert r.returncode == 2, r.stderr
    assert r.stdout == ""
    lines = r.stderr.splitlines()
    assert len(lines) == 1 and lines[0].startswith("xlbuild: error: ") and names in lines[0], r.stderr
    assert existing.read_bytes() == b"the teacher's earlier file"
    assert sorted(f.name for f in folder.iterdir()) == before, "no temporary file left"
    return lines[0]
