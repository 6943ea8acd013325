"""The command line: options, messages and exit codes (0 success, 2 bad input)."""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

from . import __version__
from .params import SPECS, ParameterError, Params, check

EXIT_USAGE = 2

# chart axis overrides: option --NAME-axis, what it bounds, unit
AXES = (("t", "time", "s"), ("u", "displacement", "m"), ("v", "velocity", "m/s"))
AXIS_HELP = {"t": "0 to", "u": "−MAX to", "v": "−MAX to"}
AXIS_LIMIT = 1e6


def _axis(name: str, value: str | None) -> float | None:
    """A chart bound from the CLI: a positive finite number up to AXIS_LIMIT, or None (auto)."""
    if value is None:
        return None
    unit = dict((n, u) for n, _, u in AXES)[name]
    want = f"--{name}-axis must be a number greater than 0 and at most {AXIS_LIMIT:.0f} {unit}"
    try:
        x = float(value)
    except ValueError:
        raise ParameterError(f"{want}; got {value!r}") from None
    if not 0 < x <= AXIS_LIMIT:  # also refuses NaN
        raise ParameterError(f"{want}; got {value}")
    return x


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
            f"--{name.replace('_', '-')}",
            metavar=name.upper(),
            default=None,
            help=f"{spec.label} in {spec.unit}, {spec.describe_range()} (default {spec.default:g})",
        )
    for name, what, unit in AXES:
        p.add_argument(f"--{name}-axis", metavar="MAX", default=None,
                       help=f"fix the charts' {what} axis at {AXIS_HELP[name]} MAX {unit} "
                       "(default: from the parameters, see README)")
    p.add_argument("-o", "--output", metavar="PATH", default=None,
                   help="where to write the workbook: .xlsx (no macros), or .xlsm for the "
                   "Animation button and its macro (default mass_spring.xlsx)")
    p.add_argument("--macros", action="store_true",
                   help="write the .xlsm variant with the Animation button "
                   "(default output mass_spring.xlsm)")
    p.add_argument("--version", action="version", version=f"xlbuild {__version__}")
    return p


def _join_values(argv: list[str]) -> list[str]:
    """'--u0 -1e-3' -> '--u0=-1e-3': argparse would take '-1e-3' or '-inf' for an option."""
    valued = {f"--{n.replace('_', '-')}" for n in SPECS} | {f"--{n}-axis" for n, _, _ in AXES} | {"-o", "--output"}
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
        bounds = {f"{n}_max": _axis(n, getattr(args, f"{n}_axis")) for n, _, _ in AXES}
    except ParameterError as e:
        print(f"xlbuild: error: {e}", file=sys.stderr)
        return EXIT_USAGE
    out = Path(args.output or ("mass_spring.xlsm" if args.macros else "mass_spring.xlsx"))
    suffix = out.suffix.lower()
    if suffix not in (".xlsx", ".xlsm") or (args.macros and suffix != ".xlsm"):
        want = ".xlsm (--macros)" if args.macros else ".xlsx or .xlsm"
        print(f"xlbuild: error: -o/--output must end in {want}; got {str(out)!r}", file=sys.stderr)
        return EXIT_USAGE
    if not out.parent.is_dir():
        print(f"xlbuild: error: -o/--output: folder {str(out.parent)!r} does not exist",
              file=sys.stderr)
        return EXIT_USAGE

    from . import charts, model, workbook  # after validation: bad input costs no NumPy import

    workbook.save(params, out, charts.Axes(**bounds), macros=suffix == ".xlsm")
    m, c, k = params.m, params.c, params.k
    print(f"{out}: {model.regime(m, c, k)}, ω = {model.omega(m, c, k):.4g} rad/s, "
          f"α = {model.alpha(m, c):.4g} 1/s")
    return 0
