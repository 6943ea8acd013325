"""Class-set speed and memory figures (issue 13, item 8; a benchmark, not a test).

Prints, measured in one run on this machine:
  - one `xlbuild` run (`python -m xlbuild -o x.xlsx` in a fresh process), the median of --runs;
  - `xlbuild class` on a 30-student roster and on a 300-student one, for the finished workbook
    and for the exercise: wall time, its ratio to one `xlbuild` run (targets: 30 students at
    most 8 times, 300 at most 60 times) and the workbooks per second;
  - the peak resident memory of the largest process of each class set (the command or one of
    its workers), which should not grow with the class size.
Run: python bench/bench_class.py [--runs N] [--sizes 30,300]
"""
from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

TARGETS = {30: 8, 300: 60}


def measured(cmd: list[str], cwd: Path) -> tuple[float, float]:
    """(wall seconds, peak RSS in MB of the largest process) of `cmd`, run by a fresh child
    Python so that getrusage(RUSAGE_CHILDREN) sees this command's processes only."""
    probe = ("import resource, subprocess, sys, time; t = time.perf_counter(); "
             "subprocess.run(sys.argv[1:], check=True, capture_output=True); "
             "print(time.perf_counter() - t, resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss)")
    out = subprocess.run([sys.executable, "-c", probe, *cmd], cwd=cwd, check=True,
                         capture_output=True, text=True).stdout.split()
    return float(out[0]), float(out[1]) / 1024  # ru_maxrss is in kB on Linux


def roster(folder: Path, size: int) -> Path:
    path = folder / f"roster{size}.csv"
    path.write_text("id,name,email\n" + "".join(
        f"s{i:04d},Student {i:04d},s{i:04d}@school.example\n" for i in range(size)), encoding="utf-8")
    return path


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--runs", type=int, default=5)
    ap.add_argument("--sizes", default="30,300")
    args = ap.parse_args()
    sizes = [int(s) for s in args.sizes.split(",")]
    xlbuild = [sys.executable, "-m", "xlbuild"]
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        single = [measured([*xlbuild, "-o", f"one{i}.xlsx"], folder) for i in range(args.runs)]
        one = statistics.median(w for w, _ in single)
        print(f"one xlbuild run: {one:.3f} s (median of {args.runs}), "
              f"peak {max(m for _, m in single):.0f} MB")
        for kind in ("finished", "exercise"):
            for size in sizes:
                path = roster(folder, size)
                flags = ["--exercise"] if kind == "exercise" else []
                wall, mb = measured([*xlbuild, "class", str(path), "-o", f"set-{kind}-{size}", *flags],
                                    folder)
                target = TARGETS.get(size)
                verdict = "" if target is None else \
                    f" (target <= {target}: {'met' if wall / one <= target else 'NOT met'})"
                print(f"class set, {kind}, {size} students: {wall:.2f} s = {wall / one:.1f} x one run"
                      f"{verdict}, {size / wall:.1f} workbooks/s, peak {mb:.0f} MB")
    print(f"(Python {sys.version.split()[0]}, {os.cpu_count()} cores)")


if __name__ == "__main__":
    main()
