"""Excel's own rules without Excel: a package checked by `openxml-audit` (PyPI), which carries the
Open XML SDK's schema and semantic rules as data and runs them in pure Python.

:data:`FORMATS` are the two formats every variant is checked against: Microsoft 365 (the newest
rules) and Office 2010 (the first Excel to read the x14 controls and a14 DrawingML copies).
:func:`validate` checks one file in one format; it takes one picklable job, so that a pool of
worker processes can run many (tests/test_openxml_audit.py's docstring has the measurements).
"""
from __future__ import annotations

from openxml_audit import FileFormat, OpenXmlValidator

FORMATS = (FileFormat.MICROSOFT_365, FileFormat.OFFICE_2010)
NO_FINDINGS = "expected to open cleanly (no findings)"
"""The end of the line openxml-audit's command prints for a file it finds nothing in."""


def validate(job: tuple[str, str, int]) -> tuple[bool, list[str], list[str]]:
    """(is_valid, every finding as printed, the part each names) of one file in one format:
    job is (path, the format's value, max_errors; 0 reports every finding)."""
    path, file_format, max_errors = job
    result = OpenXmlValidator(file_format=FileFormat(file_format),
                              max_errors=max_errors).validate(path)
    return result.is_valid, [str(e) for e in result.errors], [e.part_uri for e in result.errors]
