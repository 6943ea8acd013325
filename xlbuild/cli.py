"""The command line: options, messages and exit codes (0 success, 2 bad input)."""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

from . import __version__
from .params import SPECS, ParameterError, Params, check

EXIT_USAGE = 2


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # one line, not argparse's usage + message
        self.exit(EXIT_USAGE, f"xlbuild: error: {message}\n")


def parser() -> argparse.ArgumentParser:
    p = _Parser(
        prog="xlbuild",
        description="Write the mass-spring teaching workbook of the paper "
        "'Using a Spreadsheet to Study the Oscillatory Movement of a Mass-Spring System'.",
        epilog="Defaults are the paper's figure 2. Example: xlbuild --m 1.9 --c 0.4 --k 51 --u0 5",
    )
    for name, spec in SPECS.items():
        p.add_argument(
            f"--{name}",
            metavar=name.upper(),
            default=None,
            help=f"{spec.label} in {spec.unit}, {spec.describe_range()} (default {spec.default:g})",
        )
    p.add_argument("-o", "--output", metavar="PATH", default="mass_spring.xlsx",
                   help="where to write the workbook (default mass_spring.xlsx)")
    p.add_argument("--version", action="version", version=f"xlbuild {__version__}")
    return p


def _join_values(argv: list[str]) -> list[str]:
    """'--u0 -1e-3' -> '--u0=-1e-3': argparse would take '-1e-3' or '-inf' for an option."""
    valued = {f"--{n}" for n in SPECS} | {"-o", "--output"}
    out, i = [], 0
    while i < len(argv):
        if argv[i] in valued and i + 1 < len(argv) and argv[i + 1].startswith("-"):
            out.append(f"{argv[i]}={argv[i + 1]}")
            i += 2
        else:
            out.append(argv[i])
            i += 1
    return out


def main(argv: list[str] | None = None) -> int:
    args = parser().parse_args(_join_values(sys.argv[1:] if argv is None else argv))
    try:
        values = {n: check(n, getattr(args, n)) for n in SPECS if getattr(args, n) is not None}
        params = Params(**values)
    except ParameterError as e:
        print(f"xlbuild: error: {e}", file=sys.stderr)
        return EXIT_USAGE
    out = Path(args.output)
    if out.suffix.lower() != ".xlsx":
        print(f"xlbuild: error: -o/--output must end in .xlsx; got {str(out)!r}", file=sys.stderr)
        return EXIT_USAGE
    if not out.parent.is_dir():
        print(f"xlbuild: error: -o/--output: folder {str(out.parent)!r} does not exist",
              file=sys.stderr)
        return EXIT_USAGE

    from . import model, workbook  # after validation: a bad option costs no NumPy import

    workbook.save(params, out)
    m, c, k = params.m, params.c, params.k
    print(f"{out}: {model.regime(m, c, k)}, ω = {model.omega(m, c, k):.4g} rad/s, "
          f"α = {model.alpha(m, c):.4g} 1/s")
    return 0
