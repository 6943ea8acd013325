"""How the gate refuses a file: one exception whose text is the reason, and the two ways a
reason shows what it is about (text from the file, printable and short; a size)."""
from __future__ import annotations

from ...core import strangers

MAX_SHOWN = 60  # characters of anything from the file a message may echo


class Refusal(Exception):
    """Raised anywhere in the gate to refuse the file; its text is the one-line reason."""


def shown(text: str) -> str:
    """Text from the file as a message may show it (cut first: an entry name may be 64 kB)."""
    return strangers.printable(text[:MAX_SHOWN + 1], MAX_SHOWN)


def size(n: int) -> str:
    """'2.1 GB', '100 MB', '230 kB', '12 B'."""
    for unit, k in (("GB", 10 ** 9), ("MB", 10 ** 6), ("kB", 10 ** 3)):
        if n >= k:
            v = n / k
            return f"{v:.1f} {unit}" if v < 9.95 else f"{v:.0f} {unit}"
    return f"{n} B"
