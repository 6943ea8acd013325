"""The command line: options, messages and exit codes (0 success, 2 bad input)."""
from __future__ import annotations

import argparse
import os
import re
import sys
from pathlib import Path

from . import __version__, output, texts
from .params import SPECS, ParameterError, Params, check, cut, number, shown

EXIT_USAGE = 2
EXIT_INTERRUPTED = 130  # 128 + SIGINT, as a shell reports Ctrl-C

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
    x = number(value)
    if x is None or not 0 < x <= AXIS_LIMIT:  # also refuses NaN
        raise ParameterError(f"{want}; got {shown(value)}")
    return x


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:
        """One line, not argparse's usage and message: control characters escaped, and every
        word it echoes (an unrecognized argument, say) cut to 40 characters."""
        message = "".join(c if c.isprintable() else repr(c)[1:-1] for c in message)
        message = " ".join(cut(word) for word in message.split(" "))
        self.exit(EXIT_USAGE, f"xlbuild: error: {message}\n")


class _Once(argparse.Action):
    """Store an option's value (a flag's const), refusing the option a second time: argparse
    would keep the last of '--m 2 --m 3', silently dropping what may be the intended one."""

    def __call__(self, parser, namespace, values, option_string=None) -> None:
        if getattr(namespace, self.dest) is not self.default:
            raise argparse.ArgumentError(self, "given twice")
        setattr(namespace, self.dest, self.const if self.nargs == 0 else values)


def parser() -> argparse.ArgumentParser:
    p = _Parser(
        prog="xlbuild",
        allow_abbrev=False,  # '--tim 1' is a typo, not --time-scale
        description="Write the mass-spring teaching workbook of the paper "
        "'Using a Spreadsheet to Study the Oscillatory Movement of a Mass-Spring System'.",
        epilog="Defaults are the paper's figure 2. Example: xlbuild --m 1.9 --c 0.4 --k 51 --u0 5. "
        "For one workbook per student of a roster: xlbuild class --help; to grade the "
        "workbooks students hand back: xlbuild check --help",
    )
    for name, spec in SPECS.items():
        p.add_argument(
            f"--{name.replace('_', '-')}",
            action=_Once,
            metavar=name.upper(),
            default=None,
            help=f"{spec.label} in {spec.unit}, {spec.describe_range()} (default {spec.default:g})",
        )
    for name, what, unit in AXES:
        p.add_argument(f"--{name}-axis", action=_Once, metavar="MAX", default=None,
                       help=f"fix the charts' {what} axis at {AXIS_HELP[name]} MAX {unit} "
                       "(default: from the parameters, see README)")
    p.add_argument("-o", "--output", action=_Once, metavar="PATH", default=None,
                   help="where to write the workbook: .xlsx (no macros), or .xlsm for the "
                   "Animation button and its macro (default mass_spring.xlsx)")
    _flag(p, "--macros", "write the .xlsm variant with the Animation button "
         "(default output mass_spring.xlsm)")
    _flag(p, "--exercise", "write the exercise: the chosen tasks' cells empty for the students to fill "
         "in, and a Tasks sheet of self-checks (default output mass_spring_exercise.xlsx)")
    p.add_argument("--tasks", action=_Once, metavar="LIST", default=None,
                   help="with --exercise, the tasks left to the students, separated by commas "
                   "(default: all): " + ", ".join(_task_names()))
    _lang(p)
    p.add_argument("--version", action="version", version=f"xlbuild {__version__}")
    return p


def _lang(p: argparse.ArgumentParser, per_student: str = "") -> None:
    p.add_argument("--lang", action=_Once, metavar="CODE", default="en",
                   help=f"the language of every text the workbook shows: {', '.join(texts.LANGS)} "
                   f"(default en){per_student}; the formulas, symbols and sheet names are the "
                   "same in every language")


def _flag(p: argparse.ArgumentParser, name: str, help: str) -> None:
    """An on/off option, refused when given twice."""
    p.add_argument(name, action=_Once, nargs=0, const=True, default=False, help=help)


def _task_names() -> list[str]:
    from .exercise import BY_NAME

    return list(BY_NAME)


def _join_values(p: argparse.ArgumentParser, argv: list[str]) -> list[str]:
    """'--u0 -1e-3' -> '--u0=-1e-3': argparse would take '-1e-3' or '-inf' for an option. A
    real option stays apart ('--m -o x.xlsx'), so argparse says that --m lacks its value."""
    options = p._option_string_actions  # every option string: '-o', '--output', '--help', ...
    valued = {s for s, action in options.items() if action.nargs is None}
    out, i = [], 0
    while i < len(argv):
        after = argv[i + 1] if i + 1 < len(argv) else ""
        if argv[i] in valued and after.startswith("-") and after.split("=")[0] not in options:
            out.append(f"{argv[i]}={argv[i + 1]}")
            i += 2
        else:
            out.append(argv[i])
            i += 1
    return out


def _fail(message: str) -> int:
    print(f"xlbuild: error: {message}", file=sys.stderr)
    return EXIT_USAGE


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if argv[:1] == ["class"]:
        return class_main(argv[1:])
    if argv[:1] == ["check"]:
        return check_main(argv[1:])
    p = parser()
    args = p.parse_args(_join_values(p, argv))
    default = "mass_spring.xlsm" if args.macros else "mass_spring.xlsx"
    if args.exercise:
        default = default.replace("mass_spring", "mass_spring_exercise")
    try:
        values = {n: check(n, getattr(args, n)) for n in SPECS if getattr(args, n) is not None}
        params = Params(**values)
        bounds = {f"{n}_max": _axis(n, getattr(args, f"{n}_axis")) for n, _, _ in AXES}
        out = output.check(default if args.output is None else args.output, args.macros)
        tasks, added = _tasks(args)
        words = texts.load(texts.check_lang(args.lang))
    except ParameterError as e:
        return _fail(str(e))

    from . import charts, model, workbook  # after validation: bad input costs no NumPy import

    xlsm = out.suffix.lower() == ".xlsm"
    if args.exercise:
        from . import exercise

        sheets = exercise.build(params, tasks, charts.Axes(**bounds), texts=words)
        data = exercise.package(sheets, macros=xlsm)
    else:
        sheets = workbook.build(params, charts.Axes(**bounds), texts=words)
        data = workbook.package(sheets, macros=xlsm)
    try:  # only writing is guarded: an OSError while building is a bug, and keeps its traceback
        output.write_atomic(out, data)
    except OSError as e:
        return _fail(output.cannot_write(out, e.strerror or str(e)))
    built = sheets[0]  # what the sheet holds and shows, not what was typed
    p = built.params
    print(f"{out}: {model.regime(p.m, p.c, p.k)}, ω = {model.omega(p.m, p.c, p.k):.4g} rad/s, "
          f"α = {model.alpha(p.m, p.c):.4g} 1/s")
    for key in (k for sheet in sheets for k in sheet.unbarred):
        print(f"xlbuild: warning: --{key.replace('_', '-')} {getattr(params, key):g} is finer "
              "than its scroll bar's steps: the cell holds it as typed, with no scroll bar",
              file=sys.stderr)
    if added:
        print(f"xlbuild: note: --tasks takes {', '.join(added)} along (their formulas need the "
              "chosen tasks' cells)", file=sys.stderr)
    warning = model.sampling_warning(p.m, p.c, p.k, p.dt, float(built.t[-1]))  # the whole table's
    if warning:
        print(f"xlbuild: warning: {warning} ({_sampling(p, float(built.t[-1]))})", file=sys.stderr)
    unstable = _unstable(sheets)
    if unstable:
        print(f"xlbuild: note: on the Numerics sheet {unstable} unstable at Δt = {p.dt:g} s "
              f"(ω₀·Δt = {model.omega0(p.m, p.k) * p.dt:.3g}): u, v grow to the ±1E+100 cap",
              file=sys.stderr)
    return 0


def _unstable(sheets) -> str:
    """'Euler is', 'Euler and RK4 are', …: the methods of the Numerics sheet that reached the cap."""
    from .sheets.numerics import NumericsSheet

    nu = next((s for s in sheets if isinstance(s, NumericsSheet)), None)
    names = [texts.EN["charts"][name] for name, march in (nu.marches.items() if nu else ()) if march.capped]
    if not names:
        return ""
    listed = names[0] if len(names) == 1 else ", ".join(names[:-1]) + " and " + names[-1]
    return f"{listed} {'is' if len(names) == 1 else 'are'}"


def _tasks(args):
    """The exercise's tasks and the ones a chosen task takes along; refuses --tasks without
    --exercise."""
    if not args.exercise:
        if args.tasks is not None:
            raise ParameterError("--tasks needs --exercise")
        return (), ()
    from .exercise import TaskError, choose

    try:
        return choose(args.tasks)
    except TaskError as e:
        raise ParameterError(str(e)) from None


def _sampling(p, t_end: float) -> str:
    """The numbers behind a Δt warning: the period (or decay time) against Δt and the table."""
    from . import model

    T = model.period(p.m, p.c, p.k)
    what, span = ("period", T) if T is not None else ("decay time", model.decay_time(p.m, p.c, p.k))
    return f"{what} {span:.3g} s, Δt {p.dt:g} s, table 0 to {t_end:g} s"


# -- xlbuild class ------------------------------------------------------------------------------

SEED_MAX = 2**63 - 1


def _subcommand(name: str, description: str, epilog: str) -> argparse.ArgumentParser:
    """The parser of `xlbuild NAME`: the same one-line errors and no abbreviated options."""
    return _Parser(prog=f"xlbuild {name}", allow_abbrev=False, description=description, epilog=epilog)


def class_parser() -> argparse.ArgumentParser:
    p = _subcommand(
        "class",
        "Write one workbook per student of a roster, each with the student's own parameters, "
        "plus manifest.csv (who got which file and parameters) and key.csv (the answers to "
        "check by hand).",
        "The roster is a CSV: id,name,email; or Moodle's or Canvas's grade export. The same "
        "roster, seed and config always give the same files.",
    )
    p.add_argument("roster", metavar="ROSTER", help="the roster CSV (UTF-8, comma or semicolon)")
    p.add_argument("-o", "--output", action=_Once, metavar="DIR", default=None, required=True,
                   help="the folder of the class set: created if missing; an earlier class set "
                   "there is replaced, a folder holding anything else is refused")
    _flag(p, "--exercise", "hand out the exercise (the students fill in the formulas) instead of "
         "the finished workbook")
    p.add_argument("--tasks", action=_Once, metavar="LIST", default=None,
                   help="with --exercise, the tasks left to the students (default: all): "
                   + ", ".join(_task_names()))
    _flag(p, "--macros", "write .xlsm files with the Animation button")
    p.add_argument("--seed", action=_Once, metavar="N", default="0",
                   help="the number the parameters are drawn from (default 0): another seed, "
                   "other parameters for every student")
    p.add_argument("--config", action=_Once, metavar="FILE", default=None,
                   help="a TOML file of ranges and regime like templates/class.toml (default: "
                   "the paper's under-damped case)")
    _lang(p, ", a roster's lang column overriding it for its student")
    return p


def class_main(argv: list[str]) -> int:
    """xlbuild class: check everything, then build the set (nothing is written on bad input)."""
    import time

    from . import classset, roster, variants

    p = class_parser()
    args = p.parse_args(_join_values(p, argv))
    start = time.perf_counter()
    try:
        seed = _seed(args.seed)
        tasks, added = _tasks(args)
        lang = texts.check_lang(args.lang)
        order = classset.Order(roster.read(args.roster), seed, variants.load_config(args.config),
                               tuple(t.name for t in tasks) if args.exercise else None, args.macros,
                               lang)
    except (ParameterError, roster.RosterError, variants.VariantError) as e:
        return _fail(str(e))
    folder, bars = args.output, _Bars()
    try:  # write() checks the folder and every variant before it writes anything
        written = classset.write(order, folder, bars.start)
    except (ParameterError, variants.VariantError) as e:
        return _fail(str(e))
    except OSError as e:
        return _fail(output.cannot_write(folder, e.strerror or str(e)))
    except KeyboardInterrupt:
        print(f"xlbuild: interrupted: {shown(folder)} is as it was", file=sys.stderr)
        return EXIT_INTERRUPTED
    finally:
        bars.close()
    if added:  # after the checks: a refusal stays one line
        print(f"xlbuild: note: --tasks takes {', '.join(added)} along (their formulas need the "
              "chosen tasks' cells)", file=sys.stderr)
    kind = "exercise" if args.exercise else "finished"
    print(f"{written.folder}: {len(written.variants)} {kind} workbooks, {classset.MANIFEST} and "
          f"{classset.KEY} ({order.roster.kind} roster, seed {seed}) in {time.perf_counter() - start:.1f} s")
    return 0


def _seed(text: str) -> int:
    if not re.fullmatch(r"[0-9]{1,19}", text.strip()) or int(text) > SEED_MAX:
        raise ParameterError(f"--seed must be a whole number from 0 to {SEED_MAX}; got {shown(text)}")
    return int(text)


class _Bars:
    """Progress bars for a long command: start(total) is what class sets and checks call once
    they know how many files there are; a tqdm bar on a terminal, none when stderr is not one
    (a log, a pipe, a test)."""

    def __init__(self):
        self.bars = []

    def start(self, total: int):
        if not sys.stderr.isatty():
            return None
        from tqdm import tqdm

        self.bars.append(tqdm(total=total, unit="workbook", file=sys.stderr, leave=False))
        return self.bars[-1].update

    def close(self) -> None:
        for bar in self.bars:
            bar.close()


# -- xlbuild check ------------------------------------------------------------------------------

EXIT_UNCHECKED = 1  # some file could not be checked
FORMATS = ("plain", "moodle", "canvas")


def check_parser() -> argparse.ArgumentParser:
    p = _subcommand(
        "check",
        "Grade the exercise workbooks students hand back (.xlsx, .xlsm, .ods): each task by "
        "xlbuild's own computation, recalculated in LibreOffice with macros and links disabled, "
        "never by the file's own checks or stored values.",
        "Exit status: 0 when every file was checked (whatever the scores), 1 when some file "
        "could not be checked, 2 for a usage error.",
    )
    p.add_argument("paths", metavar="PATH", nargs="+", help="a returned file, or a folder of them")
    p.add_argument("--manifest", action=_Once, metavar="FILE", default=None,
                   help="the class set's manifest.csv: names, emails, roster columns and each "
                   "student's tasks")
    p.add_argument("--grades", action=_Once, metavar="FILE", default=None,
                   help="write the gradebook file to import")
    p.add_argument("--format", action=_Once, metavar="FORMAT", default="plain",
                   help="of --grades: " + ", ".join(FORMATS) + " (default plain)")
    p.add_argument("--assignment", action=_Once, metavar="NAME", default="Mass-spring workbook",
                   help="the assignment's name in the gradebook file; for Canvas the exact "
                   "header of its column, e.g. 'Spring workbook (4821)'")
    p.add_argument("--feedback", action=_Once, metavar="DIR", default=None,
                   help="write one feedback text per student into DIR")
    p.add_argument("--json", action=_Once, metavar="FILE", default=None,
                   help="write every result as JSON")
    p.add_argument("--timeout", action=_Once, metavar="S", default="60",
                   help="seconds one file may take in LibreOffice (default 60)")
    return p


def check_main(argv: list[str]) -> int:
    """xlbuild check: usage errors first (exit 2), then every file, then the outputs."""
    from . import classset, gradebook, grading, office

    p = check_parser()
    args = p.parse_args(_join_values(p, argv))
    try:
        if args.format not in FORMATS:
            raise ParameterError(f"--format must be one of {', '.join(FORMATS)}; got {shown(args.format)}")
        timeout = number(args.timeout)
        if timeout is None or not 1 <= timeout <= 3600:
            raise ParameterError("--timeout must be a number of seconds from 1 to 3600; "
                                 f"got {shown(args.timeout)}")
        missing = [path for path in args.paths if not os.path.exists(path)]
        if missing:
            raise ParameterError(f"PATH: no such file or folder: {shown(missing[0])}")
        manifest = None
        if args.manifest:
            try:
                manifest = classset.read_manifest(args.manifest)
            except (OSError, ValueError, KeyError, UnicodeDecodeError) as e:
                raise ParameterError(f"--manifest: cannot read {shown(args.manifest)}: "
                                     f"{getattr(e, 'strerror', None) or e}") from None
        if not args.assignment.strip() or not args.assignment.isprintable():
            raise ParameterError("--assignment must be a name of printable characters; "
                                 f"got {shown(args.assignment)}")
        for option, target in (("--grades", args.grades), ("--json", args.json)):
            if target and not os.path.isdir(os.path.dirname(os.path.abspath(target))):
                raise ParameterError(f"{option}: cannot write {shown(target)}: its folder does not exist")
    except ParameterError as e:
        return _fail(str(e))
    bars = _Bars()
    try:
        graded, unchecked = grading.grade_files([Path(x) for x in args.paths], manifest, timeout,
                                                bars.start)
    except office.OfficeError as e:
        print(f"xlbuild: error: {e}", file=sys.stderr)
        return EXIT_UNCHECKED
    finally:
        bars.close()
    tasks = tuple(t.name for t in _all_tasks())
    print(gradebook.table(graded, unchecked, tasks), end="")
    try:
        if args.grades:
            _, left_out = gradebook.write_grades(Path(args.grades), args.format, graded, args.assignment)
            for path in left_out:
                print(f"xlbuild: note: {path.name} is not in {args.grades}: its student is not known",
                      file=sys.stderr)
        if args.feedback:
            gradebook.write_feedback(Path(args.feedback), graded)
        if args.json:
            gradebook.write_json(Path(args.json), graded, unchecked)
    except OSError as e:
        return _fail(f"cannot write: {e.strerror or e}")
    return EXIT_UNCHECKED if unchecked else 0


def _all_tasks():
    from .exercise import TASKS

    return TASKS
