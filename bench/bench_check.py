"""Speed of `xlbuild check` (issue 14, item 5; a benchmark, not a test).

Builds a class set of 30 exercises (`xlbuild class --exercise`), fills each in the way the
test suite's model student does (the finished formulas copied into the empty cells, every third
one with a mistake of the catalogue), then measures in one run:
  - `xlbuild check DIR --manifest …` on the 30 returned files: one LibreOffice for the batch;
  - 30 separate `soffice --headless --convert-to xlsx` runs on the same files, one after
    another with one warm profile (what a script without a session would pay just to open
    and save each file once);
and prints both and their ratio (target: check at most half the 30 conversions).
Needs LibreOffice and openpyxl (the test extra). Run: python bench/bench_check.py [--size N]
"""
from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from students import MISTAKES, model_student, write  # noqa: E402  (the test suite's students)

from xlbuild.build import workbook
from xlbuild.classroom import manifest  # noqa: E402
from xlbuild.core.params import Params  # noqa: E402


def returned(folder: Path, size: int) -> tuple[Path, Path]:
    """(folder of returned files, manifest) for a class of `size`."""
    roster = folder / "roster.csv"
    roster.write_text("id,name\n" + "".join(f"s{i:03d},Student {i}\n" for i in range(size)), encoding="utf-8")
    subprocess.run([sys.executable, "-m", "xlbuild", "class", str(roster), "-o", str(folder / "set"),
                    "--exercise"], check=True, capture_output=True)
    back = folder / "back"
    back.mkdir()
    mistakes = [edit for edit, _ in MISTAKES.values()]
    for i, row in enumerate(e.columns for e in manifest.read(folder / "set" / "manifest.csv")):
        p = Params(**{n: float(row[n]) for n in ("m", "c", "k", "u0", "v0", "dt")})
        fin = write(folder / f"fin{i}.xlsx", workbook.build(p))
        edit = mistakes[i // 3 % len(mistakes)] if i % 3 == 2 else None
        model_student(fin, folder / "set" / row["file"], back / row["file"], edit)
    return back, folder / "set" / "manifest.csv"


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--size", type=int, default=30)
    size = ap.parse_args().size
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        back, manifest = returned(folder, size)
        t = time.perf_counter()
        r = subprocess.run([sys.executable, "-m", "xlbuild", "check", str(back), "--manifest", str(manifest)],
                           capture_output=True, text=True)
        check = time.perf_counter() - t
        assert r.returncode == 0, r.stderr
        profile = (folder / "profile").as_uri()
        out = folder / "converted"
        t = time.perf_counter()
        for path in sorted(back.iterdir()):
            subprocess.run(["soffice", f"-env:UserInstallation={profile}", "--headless", "--norestore",
                            "--convert-to", "xlsx", "--outdir", str(out), str(path)],
                           check=True, capture_output=True)
        convert = time.perf_counter() - t
    print(f"xlbuild check, {size} returned exercises: {check:.1f} s ({check / size:.2f} s a file)")
    print(f"{size} separate soffice --convert-to runs: {convert:.1f} s ({convert / size:.2f} s a file)")
    print(f"ratio {check / convert:.2f} (target <= 0.5: {'met' if check <= convert / 2 else 'NOT met'})")


if __name__ == "__main__":
    main()
