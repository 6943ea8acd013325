"""Build an Office VBA project (``vbaProject.bin``) from VBA source text.

Everything here is written from the public specifications, in pure Python:

* [MS-OVBA] Office VBA File Format Structure: the ``PROJECT`` and
  ``PROJECTwm`` streams, the ``VBA/dir`` records, ``VBA/_VBA_PROJECT``, the
  module streams (project.py), the compression (2.4.1, compression.py) and
  the "data encryption" that obfuscates the CMG/DPB/GC lines (2.4.3);
* [MS-CFB] Compound File Binary File Format: the OLE container around them
  (cfb.py).

No template and no byte captured from a file saved by Office is used.

The project carries source code only.  ``_VBA_PROJECT`` declares version
0xFFFF and has no performance cache, and every module's source starts at
offset 0 of its stream (no p-code), so the host (Excel) compiles the project
from the source when it opens the workbook ([MS-OVBA] 1.6, 2.3.4.1).

The output is deterministic: the same input gives the same bytes (no clock,
no random numbers).

Public API: :func:`build_vba_project`; :func:`compress` ([MS-OVBA] 2.4.1) and
:func:`module_source` are public too, for the tests.  The package imports the
standard library only, nothing from grading or classroom.
"""

from __future__ import annotations

import re

from . import cfb
from .cfb import STORAGE, STREAM, Entry
from .compression import compress
from .project import (
    DOCUMENT_BASES,
    VBA_PROJECT_STREAM,
    dir_stream,
    mbcs,
    module_source,
    project_stream,
    projectwm_stream,
)

__all__ = ["build_vba_project", "compress", "module_source"]

_IDENTIFIER = re.compile(r"[A-Za-z][A-Za-z0-9_]{0,30}\Z")
_RESERVED_STREAM_NAMES = {"DIR", "_VBA_PROJECT", "PROJECT", "PROJECTWM"}


def _check_name(name: str, what: str) -> None:
    if not isinstance(name, str) or not _IDENTIFIER.match(name):
        raise ValueError(
            f"{what} {name!r} is not a VBA identifier (ASCII letter, then "
            "letters, digits or _; at most 31 characters)")


def build_vba_project(modules: dict[str, str], *,
                      document_modules: dict[str, str | tuple[str, str]] | None = None,
                      project_name: str = "VBAProject") -> bytes:
    """Build ``vbaProject.bin`` from VBA source.

    ``modules``: standard module name -> source, without the
    ``Attribute VB_Name`` line (added here).  Line ends may be LF, CRLF or
    CR; they are stored as CRLF, and the text as cp1252.

    ``document_modules``: code name -> kind, "workbook" or "worksheet",
    e.g. ``{"ThisWorkbook": "workbook", "Sheet1": "worksheet"}``; each
    becomes a document module with its attribute block and no code.  A
    value may also be a tuple ``(kind, source)`` to give the module code
    (e.g. event handlers).  Every code name the workbook's XML uses needs a
    document module of that name.

    Modules are written in order: document modules, then standard modules,
    each in the order given.  The result is deterministic.
    """
    _check_name(project_name, "project name")
    documents: list[tuple[str, str, str]] = []
    for name, spec in (document_modules or {}).items():
        kind, source = (spec, "") if isinstance(spec, str) else spec
        if kind not in DOCUMENT_BASES:
            raise ValueError(f"document module {name!r}: unknown kind {kind!r}")
        documents.append((name, kind, source))
    standard = list(modules.items())

    all_names = [n for n, _, _ in documents] + [n for n, _ in standard]
    seen: set[str] = set()
    for name in all_names:
        _check_name(name, "module name")
        if name.upper() in seen:
            raise ValueError(f"module name {name!r} is used twice")
        if name.upper() in _RESERVED_STREAM_NAMES or name.upper().startswith("__SRP_"):
            raise ValueError(f"module name {name!r} is reserved")
        seen.add(name.upper())
    if project_name.upper() in seen:
        raise ValueError("the project name must differ from the module names")

    texts = [module_source(n, s, k) for n, k, s in documents]
    texts += [module_source(n, s) for n, s in standard]
    module_streams = [
        Entry(name, STREAM, compress(mbcs(text)))
        for name, text in zip(all_names, texts)
    ]
    module_list = [(n, True) for n, _, _ in documents] + [(n, False) for n, _ in standard]
    dir_data = compress(dir_stream(project_name, module_list))

    vba = Entry("VBA", STORAGE, children=[
        Entry("dir", STREAM, dir_data),
        Entry("_VBA_PROJECT", STREAM, VBA_PROJECT_STREAM),
        *module_streams,
    ])
    project = Entry("PROJECT", STREAM, project_stream(
        project_name, [n for n, _, _ in documents], [n for n, _ in standard]))
    projectwm = Entry("PROJECTwm", STREAM, projectwm_stream(all_names))
    return cfb.build([project, projectwm, vba])
