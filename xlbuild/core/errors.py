"""The errors xlbuild raises on purpose, one hierarchy: each message is one line that names the
option, the file or the row at fault. The command line maps the classes to exit codes in one
place (cli.EXIT_CODES); anything else that escapes is a bug and keeps its traceback."""
from __future__ import annotations


class XlbuildError(Exception):
    """Something xlbuild refuses or cannot do, said in one line."""


class UsageError(XlbuildError, ValueError):
    """Bad input from the person running xlbuild: an option, a roster, a config, a manifest."""


class ParameterError(UsageError):
    """A value outside its allowed range, naming the option and the range."""


class LanguageError(ParameterError):
    """A language code xlbuild has no texts for."""


class TaskError(ParameterError):
    """A --tasks list that names no task of the exercise."""


class OutputError(ParameterError):
    """An output path that cannot work, naming -o/--output."""


class RosterError(UsageError):
    """A roster that cannot be used, naming the file and the row."""


class VariantError(UsageError):
    """A class-set config or a roster's override that cannot give a valid variant."""


class ClassSetError(ParameterError):
    """A class set that cannot be written as asked, naming the option or the row."""


class ManifestError(UsageError):
    """A class set's manifest that cannot be read back, naming the file."""


class OfficeError(XlbuildError, RuntimeError):
    """LibreOffice cannot be started or used at all (not a single file's fault)."""
