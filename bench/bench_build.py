"""Build-speed and memory figures for the default workbook (a benchmark, not a test).

Prints, as medians of several runs:
  - the in-process build time of the default workbook (xlbuild.workbook.build + package: cells,
    charts, scroll bars);
  - the floor: the same cells and formulas written by a bare XlsxWriter loop from precomputed
    values, which no generator can beat, and the ratio of the two (target <= 1.5);
  - 20 different workbooks built and packaged one after another in one process (Params(m=1 +
    0.1 i)), per workbook, as a worker of `xlbuild class` builds them past its first one;
  - the CLI's wall time, `python -m xlbuild` in a fresh process (target <= 0.4 s);
  - the CLI's peak resident memory (target <= 80 MB), seen by a fresh small Python that runs it.
Where the time goes (default workbook, 2 cores, a quiet run; a process past its first two or
three workbooks, ~150-165 ms each): imports ~160 ms once (NumPy ~50, XlsxWriter ~30); building
the cells ~15 ms; XlsxWriter taking the cells ~20 ms (was ~90: its per-formula regex checks,
which writer.Worksheet now does once per formula text and process), writing the sheets' XML
~35 ms, the charts' XML with their cached points ~32 ms, zipping ~22 ms; the scroll bars ~30 ms
when untouched parts were copied raw (measured before controls wrote the whole zip again
through zipfile's writestr, which adds ~15 ms: every part is deflated again). A process's first
workbook is ~100 ms slower (the regex checks, ~65 ms, and warming up); the medians above leave
it out.
Run: python bench/bench_build.py [--runs N]
"""
from __future__ import annotations

import argparse
import io
import os
import statistics
import subprocess
import sys
import tempfile
import time

import xlsxwriter

from xlbuild.build import styles, workbook
from xlbuild.core.params import Params


def timed(fn, runs):
    out = []
    for _ in range(runs):
        t = time.perf_counter()
        fn()
        out.append(time.perf_counter() - t)
    return statistics.median(out)


def floor_writer(sheets):
    """The same cells, formulas, cached values, array blocks and formats, written by a bare
    loop (no charts, no scroll bars: those are what a generator adds beyond cells)."""
    cells = [(s.name, [(c.row, c.col, c.content, c.value, c.style) for c in s.cells],
              s.arrays) for s in sheets]

    def run():
        wb = xlsxwriter.Workbook(io.BytesIO(), {"in_memory": True})
        fmts = {k: wb.add_format(v) for k, v in styles.STYLES.items()}
        for name, rows, arrays in cells:
            ws = wb.add_worksheet(name)
            for block in arrays:
                workbook._write_array(ws, block, fmts[block.style])
            for r, c, content, value, style in rows:
                f = fmts.get(style)
                if isinstance(content, str) and content.startswith("="):
                    ws.write_formula(r, c, content, f, value)
                elif isinstance(content, str):
                    ws.write_string(r, c, content, f)
                else:
                    ws.write_number(r, c, content, f)
        wb.close()

    return run


def cli_run(folder):
    t = time.perf_counter()
    r = subprocess.run([sys.executable, "-m", "xlbuild", "-o", os.path.join(folder, "b.xlsx")],
                       capture_output=True, check=True)
    wall = time.perf_counter() - t
    return wall, r


def cli_peak_rss(runs):
    """The CLI's peak resident memory in MB, seen by a fresh small Python that runs it: this
    process's own RUSAGE_CHILDREN would count the benchmark's memory, which a forked child
    shares until it execs."""
    probe = ("import resource, subprocess, sys, tempfile, os\n"
             "with tempfile.TemporaryDirectory() as d:\n"
             "    subprocess.run([sys.executable, '-m', 'xlbuild', '-o', os.path.join(d, 'b.xlsx')],"
             " check=True, capture_output=True)\n"
             "print(resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss)")
    peaks = [int(subprocess.run([sys.executable, "-c", probe], check=True, capture_output=True,
                                text=True).stdout) for _ in range(runs)]
    return max(peaks) / 1024  # kB -> MB (Linux)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--runs", type=int, default=7)
    runs = ap.parse_args().runs
    p = Params()
    build = timed(lambda: workbook.package(workbook.build(p)), runs)
    series = timed(lambda: [workbook.package(workbook.build(Params(m=1 + i * 0.1))) for i in range(20)], 1)
    floor = timed(floor_writer(workbook.build(p)), runs)
    with tempfile.TemporaryDirectory() as d:
        cli_run(d)  # warm the file cache
        walls = []
        for _ in range(runs):
            walls.append(cli_run(d)[0])
    rss = cli_peak_rss(runs)
    print(f"build (in process)  {build * 1000:7.1f} ms   median of {runs}")
    print(f"floor (bare loop)   {floor * 1000:7.1f} ms")
    print(f"ratio               {build / floor:7.2f}      target <= 1.5")
    print(f"20 in a row         {series / 20 * 1000:7.1f} ms   per workbook")
    print(f"CLI wall            {statistics.median(walls):7.3f} s    target <= 0.4")
    print(f"CLI peak RSS        {rss:7.1f} MB   target <= 80")
    heavy = {"openpyxl", "formulas", "scipy"}
    r = subprocess.run([sys.executable, "-c", "import sys, xlbuild.workbook, xlbuild.cli; "
                        "print(' '.join(sorted(m for m in sys.modules if m.split('.')[0] in "
                        f"{sorted(heavy)!r})))"], capture_output=True, text=True, check=True)
    print(f"heavy imports on the build path: {r.stdout.strip() or 'none'}")


if __name__ == "__main__":
    main()
