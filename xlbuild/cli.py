"""The face: the subcommands, their options, the messages and the exit codes.

    xlbuild [--m M …] [--exercise]   one workbook: finished, or with tasks left to the students
    xlbuild class ROSTER -o DIR      one workbook per student of a roster
    xlbuild check PATH…              grade what comes back, write the gradebook file

Each command turns its options into a request (build.request, classroom.classset.Order, …),
which refuses bad input with one line (a UsageError); EXIT_CODES is the one place that maps
errors to exit statuses. A command's options are added only when it runs, so a plain build
imports nothing of the classroom or the grading.
"""
from __future__ import annotations

import argparse
import os
import re
import sys
import time
from pathlib import Path

from . import __version__
from .core import texts
from .core.errors import OfficeError, OutputError, ParameterError, UsageError, XlbuildError
from .core.params import SPECS, number
from .core.strangers import cut, printable, shown

EXIT_UNCHECKED = 1  # xlbuild check: some file could not be checked
EXIT_USAGE = 2
EXIT_INTERRUPTED = 130  # 128 + SIGINT, as a shell reports Ctrl-C
EXIT_CODES = ((OfficeError, EXIT_UNCHECKED), (UsageError, EXIT_USAGE))  # the first that matches
SEED_MAX = 2**63 - 1
AXIS_HELP = {"t": "0 to", "u": "−MAX to", "v": "−MAX to"}


class _Parser(argparse.ArgumentParser):
    """argparse with one-line errors, '--u0 -1e-3' read as a value, and no abbreviations."""

    def __init__(self, *args, **kwargs):
        self.options: set[str] = set()  # every option string ('-o', '--output', '--help', …)
        self.valued: set[str] = set()  # those that take a value
        self.commands: set[str] = set()  # the subcommands' names
        self.given: list[str] = []  # the arguments as parsed
        super().__init__(*args, allow_abbrev=False, **kwargs)  # '--tim 1' is a typo, not --time-scale

    def add_argument(self, *args, **kwargs):
        action = super().add_argument(*args, **kwargs)
        self.options.update(action.option_strings)
        if action.nargs is None:
            self.valued.update(action.option_strings)
        return action

    def parse_known_args(self, args=None, namespace=None):
        self.given = self._joined(sys.argv[1:] if args is None else list(args))
        return super().parse_known_args(self.given, namespace)

    def _joined(self, argv: list[str]) -> list[str]:
        """'--u0 -1e-3' -> '--u0=-1e-3': argparse would take '-1e-3' or '-inf' for an option. A
        real option stays apart ('--m -o x.xlsx'), so argparse says that --m lacks its value.
        A subcommand's own arguments are its parser's to join."""
        out, i = [], 0
        while i < len(argv):
            if argv[i] in self.commands:
                return out + argv[i:]
            after = argv[i + 1] if i + 1 < len(argv) else ""
            if argv[i] in self.valued and after.startswith("-") and after.split("=")[0] not in self.options:
                out.append(f"{argv[i]}={after}")
                i += 2
            else:
                out.append(argv[i])
                i += 1
        return out

    def _unknown(self) -> list[str]:
        """What was given from the first word that is neither an option nor an option's value."""
        i = 0
        while i < len(self.given):
            word = self.given[i]
            if not word.startswith("-") or word.split("=")[0] not in self.options:
                return self.given[i:]
            i += 2 if word in self.valued else 1
        return []

    def error(self, message: str) -> None:
        """One line, not argparse's usage and message: control characters escaped, and every
        word it echoes (an unrecognized argument, say) cut to 40 characters."""
        if self.commands and message.startswith("argument {") and "invalid choice" in message:
            message = f"unrecognized arguments: {' '.join(self._unknown())}"  # not a subcommand
        message = "".join(c if c.isprintable() else repr(c)[1:-1] for c in message)
        message = " ".join(cut(word) for word in message.split(" "))
        self.exit(EXIT_USAGE, f"xlbuild: error: {message}\n")


class _Command(_Parser):
    """A subcommand's parser whose options are added when it is used (parsed, or asked for its
    help), by `options(parser)`: so `xlbuild --m 5` imports nothing a subcommand needs."""

    def __init__(self, *args, options, **kwargs):
        super().__init__(*args, **kwargs)
        self._options = options

    def _ready(self) -> None:
        options, self._options = self._options, None
        if options:
            options(self)

    def parse_known_args(self, args=None, namespace=None):
        self._ready()
        return super().parse_known_args(args, namespace)

    def format_help(self) -> str:
        self._ready()
        return super().format_help()


class _Once(argparse.Action):
    """Store an option's value (a flag's const), refusing the option a second time: argparse
    would keep the last of '--m 2 --m 3', silently dropping what may be the intended one."""

    def __call__(self, parser, namespace, values, option_string=None) -> None:
        if getattr(namespace, self.dest) is not self.default:
            raise argparse.ArgumentError(self, "given twice")
        setattr(namespace, self.dest, self.const if self.nargs == 0 else values)


def _option(p: argparse.ArgumentParser, *names: str, metavar: str, help: str, default=None,
            **kwargs) -> None:
    """An option with a value, refused when given twice."""
    p.add_argument(*names, action=_Once, metavar=metavar, default=default, help=help, **kwargs)


def _flag(p: argparse.ArgumentParser, name: str, help: str) -> None:
    """An on/off option, refused when given twice."""
    p.add_argument(name, action=_Once, nargs=0, const=True, default=False, help=help)


def _lang(p: argparse.ArgumentParser, per_student: str = "") -> None:
    _option(p, "--lang", metavar="CODE", default="en",
            help=f"the language of every text the workbook shows: {', '.join(texts.LANGS)} "
            f"(default en){per_student}; the formulas, symbols and sheet names are the same in "
            "every language")


def _tasks(p: argparse.ArgumentParser, what: str) -> None:
    from .core.tasks import BY_NAME

    _option(p, "--tasks", metavar="LIST", help=f"with --exercise, the tasks left to the students, "
            f"separated by commas (default: all): {', '.join(BY_NAME)}{what}")


def parser() -> argparse.ArgumentParser:
    """The whole command line: the workbook's options, and the subcommands."""
    from .build.request import AXES

    p = _Parser(
        prog="xlbuild",
        description="Write the mass-spring teaching workbook of the paper "
        "'Using a Spreadsheet to Study the Oscillatory Movement of a Mass-Spring System'.",
        epilog="Defaults are the paper's figure 2. Example: xlbuild --m 1.9 --c 0.4 --k 51 --u0 5. "
        "For one workbook per student of a roster: xlbuild class --help; to grade the "
        "workbooks students hand back: xlbuild check --help",
    )
    for name, spec in SPECS.items():
        _option(p, f"--{name.replace('_', '-')}", metavar=name.upper(),
                help=f"{spec.label} in {spec.unit}, {spec.describe_range()} (default {spec.default:g})")
    for name, what, unit in AXES:
        _option(p, f"--{name}-axis", metavar="MAX", help=f"fix the charts' {what} axis at "
                f"{AXIS_HELP[name]} MAX {unit} (default: from the parameters, see README)")
    _option(p, "-o", "--output", metavar="PATH", help="where to write the workbook: .xlsx (no "
            "macros), or .xlsm for the Animation button and its macro (default mass_spring.xlsx)")
    _flag(p, "--macros", "write the .xlsm variant with the Animation button "
          "(default output mass_spring.xlsm)")
    _flag(p, "--exercise", "write the exercise: the chosen tasks' cells empty for the students to "
          "fill in, and a Tasks sheet of self-checks (default output mass_spring_exercise.xlsx)")
    _tasks(p, "")
    _lang(p)
    p.add_argument("--version", action="version", version=f"xlbuild {__version__}")
    p.set_defaults(run=build_main)
    commands = p.add_subparsers(title="subcommands", metavar="{class,check}", parser_class=_Command)
    for name, summary, options, run in COMMANDS:
        sub = commands.add_parser(name, help=summary, options=options, prog=f"xlbuild {name}",
                                  description=summary)
        sub.set_defaults(run=run)
        p.commands.add(name)
    return p


def main(argv: list[str] | None = None) -> int:
    """Run the command line `argv` (default sys.argv[1:]); the exit status."""
    args = parser().parse_args(sys.argv[1:] if argv is None else argv)
    try:
        _alone(args)
        return args.run(args)
    except XlbuildError as e:
        print(f"xlbuild: error: {e}", file=sys.stderr)
        return next((code for cls, code in EXIT_CODES if isinstance(e, cls)), EXIT_USAGE)


def _alone(args) -> None:
    """Refuse a workbook's option given before a subcommand ('xlbuild --m 5 check x'): it
    would do nothing."""
    from .build.request import AXES

    if args.run is not build_main:
        names = (*SPECS, *(f"{a}_axis" for a, _, _ in AXES))
        given = [n for n in names if getattr(args, n, None) is not None]
        if given:
            raise ParameterError(f"--{given[0].replace('_', '-')} is an option of the workbook, not "
                                 "of a subcommand: give it without one")


def _warn(kind: str, text: str) -> None:
    print(f"xlbuild: {kind}: {text}", file=sys.stderr)


# -- xlbuild: one workbook ------------------------------------------------------------------------

def build_main(args) -> int:
    """xlbuild [options]: check everything, build, write atomically, say what the sheet holds."""
    from .build import output
    from .build.request import AXES, request

    order = request({n: getattr(args, n) for n in SPECS},
                    {n: getattr(args, f"{n}_axis") for n, _, _ in AXES},
                    exercise=args.exercise, tasks=args.tasks, lang=args.lang)
    default = "mass_spring_exercise.xlsx" if args.exercise else "mass_spring.xlsx"
    if args.macros:
        default = default.replace(".xlsx", ".xlsm")
    out = output.check(default if args.output is None else args.output, args.macros)
    sheets = order.sheets()
    data = order.package(sheets, xlsm=out.suffix.lower() == ".xlsm")
    try:  # only writing is guarded: an OSError while building is a bug, and keeps its traceback
        output.write_atomic(out, data)
    except OSError as e:
        raise OutputError(output.cannot_write(out, e.strerror or str(e))) from None
    _report_build(out, order, sheets)
    return 0


def _report_build(out: Path, order, sheets: list) -> None:
    """What the sheet holds and shows (not what was typed), and every warning and note."""
    from .core import model

    built = sheets[0]
    p = built.params
    print(f"{out}: {texts.EN.regime(model.regime(p.m, p.c, p.k))}, ω = {model.omega(p.m, p.c, p.k):.4g} "
          f"rad/s, α = {model.alpha(p.m, p.c):.4g} 1/s")
    for key in (k for sheet in sheets for k in sheet.unbarred):
        _warn("warning", f"--{key.replace('_', '-')} {getattr(order.params, key):g} is finer than its "
              "scroll bar's steps: the cell holds it as typed, with no scroll bar")
    _note_added(order.added)
    t_end = float(built.t[-1])  # the whole table's
    problem = model.sampling_problem(p.m, p.c, p.k, p.dt, t_end)
    if problem:
        T = model.period(p.m, p.c, p.k)
        what, span = ("period", T) if T is not None else ("decay time", model.decay_time(p.m, p.c, p.k))
        _warn("warning", f"{texts.EN.warning(problem)} ({what} {span:.3g} s, Δt {p.dt:g} s, "
              f"table 0 to {t_end:g} s)")
    unstable = _unstable(sheets)
    if unstable:
        _warn("note", f"on the Numerics sheet {unstable} unstable at Δt = {p.dt:g} s (ω₀·Δt = "
              f"{model.omega0(p.m, p.k) * p.dt:.3g}): u, v grow to the ±1E+100 cap")


def _note_added(added: tuple[str, ...]) -> None:
    if added:
        _warn("note", f"--tasks takes {', '.join(added)} along (their formulas need the chosen "
              "tasks' cells)")


def _unstable(sheets) -> str:
    """'Euler is', 'Euler and RK4 are', …: the methods of the Numerics sheet that reached the cap."""
    from .build.sheets.numerics import NumericsSheet

    nu = next((s for s in sheets if isinstance(s, NumericsSheet)), None)
    names = [texts.EN["charts"][name] for name, march in (nu.marches.items() if nu else ()) if march.capped]
    if not names:
        return ""
    listed = names[0] if len(names) == 1 else ", ".join(names[:-1]) + " and " + names[-1]
    return f"{listed} {'is' if len(names) == 1 else 'are'}"


# -- xlbuild class --------------------------------------------------------------------------------

def class_options(p: argparse.ArgumentParser) -> None:
    p.epilog = ("The roster is a CSV: id,name,email; or Moodle's or Canvas's grade export. The same "
                "roster, seed and config always give the same files.")
    p.add_argument("roster", metavar="ROSTER", help="the roster CSV (UTF-8, comma or semicolon)")
    _option(p, "-o", "--output", metavar="DIR", required=True,
            help="the folder of the class set: created if missing; an earlier class set there is "
            "replaced, a folder holding anything else is refused")
    _flag(p, "--exercise", "hand out the exercise (the students fill in the formulas) instead of "
          "the finished workbook")
    _tasks(p, "")
    _flag(p, "--macros", "write .xlsm files with the Animation button")
    _option(p, "--seed", metavar="N", default="0", help="the number the parameters are drawn from "
            "(default 0): another seed, other parameters for every student")
    _option(p, "--config", metavar="FILE", help="a TOML file of ranges and regime like "
            "templates/class.toml (default: the paper's under-damped case)")
    _lang(p, ", a roster's lang column overriding it for its student")


def class_main(args) -> int:
    """xlbuild class: check everything, then build the set (nothing is written on bad input)."""
    from .build.output import cannot_write
    from .classroom import classset, manifest, roster, variants
    from .core.tasks import choose

    start = time.perf_counter()
    seed = _seed(args.seed)
    if args.tasks is not None and not args.exercise:
        raise ParameterError("--tasks needs --exercise")
    tasks, added = choose(args.tasks) if args.exercise else ((), ())
    lang = texts.check_lang(args.lang)
    order = classset.Order(roster.read(args.roster), seed, variants.load_config(args.config),
                           tuple(t.name for t in tasks) if args.exercise else None, args.macros, lang)
    bars = _Bars()
    try:  # write() checks the folder and every variant before it writes anything
        written = classset.write(order, args.output, bars.start)
    except OSError as e:
        raise OutputError(cannot_write(args.output, e.strerror or str(e))) from None
    except KeyboardInterrupt:
        _warn("interrupted", f"{shown(args.output)} is as it was")
        return EXIT_INTERRUPTED
    finally:
        bars.close()
    _note_added(added)  # after the checks: a refusal stays one line
    kind = "exercise" if args.exercise else "finished"
    print(f"{written.folder}: {len(written.variants)} {kind} workbooks, {manifest.MANIFEST} and "
          f"{manifest.KEY} ({order.roster.kind} roster, seed {seed}) in {time.perf_counter() - start:.1f} s")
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


# -- xlbuild check --------------------------------------------------------------------------------

def check_options(p: argparse.ArgumentParser) -> None:
    from .grading.gradebook import FORMATS

    p.epilog = ("Exit status: 0 when every file was checked (whatever the scores), 1 when some file "
                "could not be checked, 2 for a usage error.")
    p.add_argument("paths", metavar="PATH", nargs="+", help="a returned file, a folder of them, or the "
                   "zip of all submissions as Moodle or Canvas gives it (who handed in each file is "
                   "read from its name there)")
    _option(p, "--manifest", metavar="FILE", help="the class set's manifest.csv: names, emails, "
            "roster columns and each student's tasks")
    _option(p, "--grades", metavar="FILE", help="write the gradebook file to import")
    _option(p, "--format", metavar="FORMAT", default="plain", help="of --grades: "
            + "; ".join(f"{f.name} ({f.describe})" for f in FORMATS.values()) + " (default plain)")
    _option(p, "--assignment", metavar="NAME", default="Mass-spring workbook",
            help="the assignment's name in the gradebook file; for Canvas the exact header of its "
            "column, e.g. 'Spring workbook (4821)'")
    _option(p, "--points", metavar="N", help="the grade item's maximum points in Moodle or Canvas "
            "(e.g. 100): the score is scaled to it (default: the score itself, out of the tasks)")
    _option(p, "--feedback", metavar="DIR", help="write one feedback text per student into DIR")
    _option(p, "--json", metavar="FILE", help="write every result as JSON")
    _option(p, "--timeout", metavar="S", default="60",
            help="seconds one file may take in LibreOffice (default 60)")


def _check_request(args):
    """The check's options, checked before any file is read: the timeout, the assignment, the
    points, every output's folder and that no output is an input, then the manifest (the feedback
    folder is made when missing)."""
    from .classroom import manifest
    from .grading.gradebook import FORMATS

    if args.format not in FORMATS:
        raise ParameterError(f"--format must be one of {', '.join(FORMATS)}; got {shown(args.format)}")
    timeout = number(args.timeout)
    if timeout is None or not 1 <= timeout <= 3600:
        raise ParameterError("--timeout must be a number of seconds from 1 to 3600; "
                             f"got {shown(args.timeout)}")
    missing = [path for path in args.paths if not os.path.exists(path)]
    if missing:
        raise ParameterError(f"PATH: no such file or folder: {shown(missing[0])}")
    if not args.assignment.strip() or not args.assignment.isprintable():
        raise ParameterError("--assignment must be a name of printable characters; "
                             f"got {shown(args.assignment)}")
    points = None if args.points is None else number(args.points)
    if args.points is not None and (points is None or not 0 < points <= 100_000):
        raise ParameterError("--points must be a number greater than 0 and at most 100000; "
                             f"got {shown(args.points)}")
    inputs = [*args.paths, *([args.manifest] if args.manifest else [])]
    for option, target in (("--grades", args.grades), ("--json", args.json), ("--feedback", args.feedback)):
        if target and option != "--feedback" and not os.path.isdir(os.path.dirname(os.path.abspath(target))):
            raise ParameterError(f"{option}: cannot write {shown(target)}: its folder does not exist")
        if target and any(_same(target, given) for given in inputs):
            raise ParameterError(f"{option}: {shown(target)} is one of the inputs: writing it would "
                                 "destroy what is read; choose another name")
    entries = manifest.read(args.manifest) if args.manifest else None
    return timeout, entries, points


def _same(a: str, b: str) -> bool:
    """Whether paths `a` and `b` name one file or folder (through links and case-folding file
    systems), or would, once `a` is written."""
    try:
        return os.path.samefile(a, b)
    except OSError:
        return os.path.realpath(a) == os.path.realpath(b)


def check_main(args) -> int:
    """xlbuild check: usage errors first (exit 2), then every file, then the outputs."""
    from .core.tasks import TASKS
    from .grading import check, feedback, gradebook, report

    timeout, entries, points = _check_request(args)
    bars = _Bars()
    try:
        graded, unchecked = check.grade_files([Path(x) for x in args.paths], entries, timeout, bars.start)
    finally:
        bars.close()
    print(report.table(graded, unchecked, tuple(t.name for t in TASKS)), end="")
    try:
        if args.grades:
            _, left_out = gradebook.write_grades(Path(args.grades), args.format, graded, args.assignment,
                                                 points)
            for path in left_out:
                _warn("note", f"{printable(path.name, 60)} is not in {args.grades}: its student is not known")
        if args.feedback:
            feedback.write_feedback(Path(args.feedback), graded)
        if args.json:
            report.write_json(Path(args.json), graded, unchecked)
    except OSError as e:
        raise OutputError(f"cannot write: {e.strerror or e}") from None
    return EXIT_UNCHECKED if unchecked else 0


COMMANDS = (  # name, what it does, its options, its run
    ("class", "Write one workbook per student of a roster, each with the student's own parameters, "
     "plus manifest.csv (who got which file and parameters) and key.csv (the answers to check by "
     "hand).", class_options, class_main),
    ("check", "Grade the exercise workbooks students hand back (.xlsx, .xlsm, .ods): each task by "
     "xlbuild's own computation, recalculated in LibreOffice with macros and links disabled, never "
     "by the file's own checks or stored values.", check_options, check_main),
)
