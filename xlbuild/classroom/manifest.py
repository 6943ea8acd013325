"""A class set's two CSV files: manifest.csv (who got which file, parameters and tasks, and
every roster column a gradebook import needs) and key.csv (the answers, to check by hand);
and the manifest read back, as `xlbuild check` reads it."""
from __future__ import annotations

import os
from dataclasses import dataclass, field

import numpy as np

from ..core import model
from ..core.errors import ManifestError
from ..core.layout import MASS_SPRING
from ..core.strangers import csv_rows, shown, uncell
from ..core.texts import EN

MANIFEST, KEY = "manifest.csv", "key.csv"
INPUT_COLUMNS = ("m", "c", "k", "u0", "v0", "dt")
COLUMNS = ("id", "name", "email", "file", "sha256", *INPUT_COLUMNS, "seed", "tasks", "lang")
REQUIRED = COLUMNS[:-1]  # a manifest written before the languages has no lang column


@dataclass(frozen=True)
class Entry:
    """One student's row of a manifest: the id, name and email, the workbook's file name, its
    tasks (empty: the finished workbook) and language, and every column of the row by name."""

    id: str
    name: str
    email: str
    file: str
    tasks: str
    lang: str
    columns: dict[str, str] = field(default_factory=dict)


def manifest(order, chosen, sums) -> tuple[list[str], list[list[str]]]:
    """The manifest's header and rows for a class set's `order` and its `chosen` variants with
    their files' sha256: our columns, then every roster column whose name is not one of ours
    (an override column m, say, is the m column already)."""
    extra = [h for h in order.roster.header if h not in COLUMNS]
    rows = []
    for v, digest in zip(chosen, sums):
        s = v.student
        rows.append([s.id, s.name, s.email, v.file, digest,
                     *(number(getattr(v.params, n)) for n in INPUT_COLUMNS), str(order.seed),
                     ",".join(order.tasks or ()), v.lang, *(s.columns.get(h, "") for h in extra)])
    return [*COLUMNS, *extra], rows


def key(chosen, times) -> tuple[list[str], list[list[str]]]:
    """The key's header and rows: what a teacher checks by hand, from the model (u and v at
    the table's rows nearest `times`)."""
    header = ["id", "name", "file", *INPUT_COLUMNS, "omega", "alpha", "zeta", "regime", "period"]
    for i in range(len(times)):
        header += [f"t{i + 1}", f"u(t{i + 1})", f"v(t{i + 1})"]
    rows = []
    for v in chosen:
        p = v.params
        period = model.period(p.m, p.c, p.k)
        row = [v.student.id, v.student.name, v.file, *(number(getattr(p, n)) for n in INPUT_COLUMNS),
               _sig(model.omega(p.m, p.c, p.k)), _sig(model.alpha(p.m, p.c)),
               _sig(model.zeta(p.m, p.c, p.k)), EN.regime(model.regime(p.m, p.c, p.k)),
               "" if period is None else _sig(period)]
        t = key_times(times, p.dt)
        u, vel = model.motion(p.m, p.c, p.k, p.u0, p.v0, t)
        for ti, ui, vi in zip(t, u, vel):
            row += [_sig(ti), _sig(ui), _sig(vi)]
        rows.append(row)
    return header, rows


def key_times(times, dt: float):
    """The table's times nearest `times` (row n holds n·Δt), within the table."""
    last = MASS_SPRING.tables["table"].rows - 1
    return np.array([min(round(t / dt), last) * dt for t in times])


def number(x: float) -> str:
    """A parameter as typed: its shortest exact digits ('5.1', '250')."""
    text = repr(float(x))
    return text[:-2] if text.endswith(".0") else text


def _sig(x: float) -> str:
    return f"{float(x):.7g}"


def read(path: str | os.PathLike) -> tuple[Entry, ...]:
    """The rows of a manifest.csv that xlbuild wrote (the apostrophes it added taken away
    again); a ManifestError naming the file for anything else."""
    try:
        with open(path, "rb") as f:
            text = f.read().decode("utf-8-sig")
    except (OSError, UnicodeDecodeError) as e:
        raise ManifestError(f"--manifest: cannot read {shown(os.fspath(path))}: "
                            f"{getattr(e, 'strerror', None) or e}") from None
    rows = csv_rows(text)
    header = [uncell(h) for h in rows[0]] if rows else []
    if tuple(header[:len(REQUIRED)]) != REQUIRED:
        raise ManifestError(f"--manifest: cannot read {shown(os.fspath(path))}: not an xlbuild manifest")
    out = []
    for row in rows[1:]:
        columns = dict(zip(header, (uncell(v) for v in row)))
        get = columns.get
        out.append(Entry(get("id", ""), get("name", ""), get("email", ""), get("file", ""),
                         get("tasks", ""), get("lang", ""), columns))
    return tuple(out)
