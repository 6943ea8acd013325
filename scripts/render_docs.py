"""Render the README's pictures as LibreOffice draws them, into docs/: the charts of sheet 1
for the default workbook and the paper's parameter studies (figures 13–15, and an over-damped
case), the parameter block with its scroll bars, and sheet 2 (the default oblique view and the
0/0/0 view).

Run: python scripts/render_docs.py   (needs soffice, pdftoppm and ImageMagick's convert)
"""
from __future__ import annotations

import subprocess
import sys
import tempfile
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "tests" / "support"))

from spreadsheets import render_png  # noqa: E402  the test harness: one way to render

from xlbuild.build.workbook import save  # noqa: E402
from xlbuild.core.params import Params  # noqa: E402
from xlbuild.core.studies import studies  # noqa: E402

# the default workbook (figure 2), the parameter studies (templates/studies.toml), and the
# default with TimeState's angles at 0
STUDIES = {"default": {}, **studies(), "time_state_000": dict(theta_v=0, theta_u=0, theta_t=0)}
CHARTS_FROM = 0.51  # sheet 1's charts start this far across the printed page (column U)


def main() -> None:
    docs = REPO / "docs"
    docs.mkdir(exist_ok=True)
    with tempfile.TemporaryDirectory() as tmp:
        for name, params in STUDIES.items():
            path = save(Params(**params), Path(tmp) / f"{name}.xlsx")
            page = render_png(path, tmp, dpi=220)[0]
            out = docs / f"charts_{name}.png"
            subprocess.run(["convert", str(page), "-gravity", "East", "-crop",
                            f"{round((1 - CHARTS_FROM) * 100)}%x100%+0+0", "+repage", "-trim",
                            "+repage", "-bordercolor", "white", "-border", "6", str(out)],
                           check=True)
            print(out.relative_to(REPO))
            if name in ("default", "time_state_000"):  # sheet 2: the whole page
                sheet2 = docs / f"time_state_{'default' if name == 'default' else '000'}.png"
                pages = sorted(Path(tmp).glob(f"{name}-*.png"))
                subprocess.run(["convert", str(pages[1]), "-trim", "+repage", "-bordercolor",
                                "white", "-border", "6", str(sheet2)], check=True)
                print(sheet2.relative_to(REPO))
            if name == "default":  # the parameter block with its scroll bars, as a student sees it
                top = docs / "sheet1_scroll_bars.png"
                subprocess.run(["convert", str(page), "-crop", "52%x24%+0+0", "+repage", "-trim",
                                "+repage", "-bordercolor", "white", "-border", "6", str(top)],
                               check=True)
                print(top.relative_to(REPO))


if __name__ == "__main__":
    main()
