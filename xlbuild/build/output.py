"""Where the workbook goes: check the output path before the build, then write it atomically.

Checking first turns a bad -o into one line before the slow build; writing a temporary file
beside the target and renaming it means no run ever leaves a half-written workbook.
"""
from __future__ import annotations

import errno
import os
import tempfile
from pathlib import Path

from ..core.errors import OutputError
from ..core.strangers import shown

NAME_MAX = 255  # bytes in one file name (Linux, macOS and Windows file systems)


def cannot_write(path: str | os.PathLike, reason: str) -> str:
    """The message for a path we cannot write, quoted and shortened like every echoed value."""
    return f"-o/--output: cannot write {shown(os.fspath(path))}: {reason}"


def target(path: str | os.PathLike) -> Path:
    """The file that writing `path` replaces: a symlink's target, even a missing one, so that
    a link stays a link and the file it points to gets the workbook."""
    real = Path(os.path.realpath(path))
    if os.path.islink(real):  # realpath stops at a symlink loop
        raise OSError(errno.ELOOP, os.strerror(errno.ELOOP), os.fspath(path))
    return real


def check(path: str, macros: bool = False) -> Path:
    """`path` as a Path if a workbook can be written there (suffix, folder, name length), so
    that a bad -o is refused before the build; else OutputError."""
    suffix = Path(path).suffix.lower()
    if suffix not in (".xlsx", ".xlsm") or (macros and suffix != ".xlsm"):
        want = ".xlsm (--macros)" if macros else ".xlsx or .xlsm"
        raise OutputError(f"-o/--output must end in {want}; got {shown(path)}")
    try:
        real = target(path)
    except OSError as e:
        raise OutputError(cannot_write(path, e.strerror)) from None
    if not os.path.isdir(real.parent):
        raise OutputError(cannot_write(path, "its folder does not exist"))
    if os.path.isdir(real):
        raise OutputError(cannot_write(path, "it is a folder"))
    if len(os.fsencode(real.name)) > NAME_MAX:
        raise OutputError(cannot_write(path, f"file name longer than {NAME_MAX} bytes"))
    if not os.access(real.parent, os.W_OK | os.X_OK):
        raise OutputError(cannot_write(path, "its folder is not writable"))
    return Path(path)


def write_atomic(path: str | os.PathLike, data: bytes, follow: bool = True) -> Path:
    """Write `data` to `path` (through a symlink; with `follow` False replacing the link itself,
    so a link planted in a folder cannot send the data elsewhere) via a temporary file in the
    same folder and os.replace: the file appears only complete, an old one survives any failure."""
    real = target(path) if follow else Path(path)
    fd, tmp = tempfile.mkstemp(prefix=".xlbuild-", suffix=".tmp", dir=real.parent)
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
        os.chmod(tmp, 0o666 & ~umask())  # mkstemp's 0o600, widened as a new file would be
        os.replace(tmp, real)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
    return real


def umask() -> int:
    """The process's umask (reading it means setting it: set back at once)."""
    mask = os.umask(0)
    os.umask(mask)
    return mask
