"""Text from strangers: a roster's names, a returned file's ids and entry names, a typed
option's value. Whatever reaches a terminal, a message, a CSV or a file name goes through here.

- printable(): one line of printable characters, cut, for any message or table;
- shown() and cut(): a value echoed back in an error message;
- CSV: decoded with or without a BOM, its delimiter told from the header, read back and
  written (UTF-8 with a BOM, CRLF rows) with the formula-injection apostrophe;
- safe_name(): a file name that keeps to ASCII letters, digits, '.', '-', '_' and '+'.
"""
from __future__ import annotations

import csv
import hashlib
import io
import numbers
import re
import unicodedata

# -- messages ---------------------------------------------------------------------------------


SHOWN = 40  # characters of a stranger's id or name that a message echoes


def printable(text: object, limit: int | None = None) -> str:
    """`text` on one line: every tab or line break a space, every other character that is not
    printable (an escape, a bell, a right-to-left override, a lone surrogate) a '?', so that
    nothing reaches a terminal raw and a hidden character still shows; at most `limit`
    characters (SHOWN for an id or a name in a message), '…' marking a cut."""
    line = "".join(c if c.isprintable() else " " if c.isspace() else "?" for c in str(text))
    return line if limit is None or len(line) <= limit else line[:limit - 1] + "…"


def plain(text: object, limit: int | None = None) -> str:
    """printable(`text`) with its runs of spaces collapsed, cut to `limit` characters."""
    return printable(" ".join(printable(text).split()), limit)


def shown(value: object, limit: int = 40) -> str:
    """`value` as an error message echoes it: a number as it prints, anything else quoted
    (repr, so a newline cannot break the line); cut to `limit`, so 100 kB are not echoed back."""
    if isinstance(value, numbers.Real) and not isinstance(value, bool):
        return cut(str(value), limit)  # inf, -0.1
    return repr(cut(value if isinstance(value, str) else repr(value), limit))


def cut(text: str, limit: int = 40) -> str:
    """`text`, or its first `limit` - 3 characters and '...' if it is longer than `limit`."""
    return text if len(text) <= limit else text[:limit - 3] + "..."


def encodable(text: str) -> str:
    """`text` that UTF-8 can encode: a file name's undecodable bytes (os.fsdecode's lone
    surrogates) decoded again as UTF-8 where they can be, else U+FFFD."""
    try:
        text.encode("utf-8")
        return text
    except UnicodeEncodeError:
        pass
    out = bytearray()
    for c in text:
        o = ord(c)
        out += bytes([o - 0xDC00]) if 0xDC80 <= o <= 0xDCFF else \
            "\ufffd".encode() if 0xD800 <= o <= 0xDFFF else c.encode()
    return out.decode("utf-8", "replace")


# -- CSV --------------------------------------------------------------------------------------

FORMULA_START = ("=", "+", "-", "@", "\t", "\r")


def csv_cell(text: str) -> str:
    """A text made safe for a spreadsheet that opens the CSV: one that would start a formula
    ('=HYPERLINK(…)', a name a student typed), also after leading white space (a tab, a line
    break, a no-break space: a spreadsheet may drop them, or printable() may have made them
    spaces), gets a leading apostrophe; numbers stay."""
    if text.startswith(FORMULA_START) or text.lstrip().startswith(FORMULA_START):
        try:
            float(text)
        except ValueError:
            return "'" + text
    return text


def uncell(text: str) -> str:
    """csv_cell's apostrophe taken away again."""
    rest = text[1:]
    return rest if text.startswith("'") and (rest.startswith(FORMULA_START) or
                                             rest.lstrip().startswith(FORMULA_START)) else text


def csv_bytes(header: list[str], rows: list[list[str]], clean: bool = False) -> bytes:
    """A CSV as Excel reads it right: UTF-8 with a BOM (the accents), comma-separated, CRLF
    rows, every cell that would start a formula escaped; with `clean`, every cell printable on
    one line first (a stranger's name with an escape sequence or a line break)."""
    def cell(value: str) -> str:
        return csv_cell(printable(value) if clean else value)

    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\r\n")
    w.writerow([cell(h) for h in header])
    w.writerows([[cell(v) for v in row] for row in rows])
    return buf.getvalue().encode("utf-8-sig")


def delimiter(first_line: str) -> str:
    """';' when the header holds more semicolons than commas (a European Excel's resave), else
    ','."""
    return ";" if first_line.count(";") > first_line.count(",") else ","


def csv_rows(text: str) -> list[list[str]]:
    """The rows of CSV `text`, its delimiter told from its first line."""
    first = text.splitlines()[0] if text else ""
    return list(csv.reader(io.StringIO(text, newline=""), delimiter=delimiter(first)))


# -- file names -------------------------------------------------------------------------------

PLAIN_ID = re.compile(r"[A-Za-z0-9][A-Za-z0-9.-]{0,39}")  # no '_': it ends the id in a file name
RESERVED = {"CON", "PRN", "AUX", "NUL", *(f"{d}{i}" for d in ("COM", "LPT") for i in range(10))}
NAME_PART = 40  # characters of the name kept in a file name


def safe_name(sid: str, name: str, suffix: str) -> str:
    """'<id>_<Name><suffix>' with only ASCII letters, digits, '.', '-', '_' and '+': an id that
    is not already such a word (a slash, a space, a Windows device name such as CON, too long)
    becomes its safe form plus '+' and a hash of the id, so two ids never share a file; the
    name part is only decoration."""
    plain_id = PLAIN_ID.fullmatch(sid) and not sid.endswith(".") and sid.split(".")[0].upper() not in RESERVED
    head = sid if plain_id else f"{ascii_words(sid)[:24]}+{hashlib.sha256(sid.encode()).hexdigest()[:10]}"
    words = ascii_words(name)[:NAME_PART].strip("-")
    return f"{head}_{words}{suffix}" if words else f"{head}{suffix}"


def ascii_words(text: str) -> str:
    """`text` in ASCII letters and digits, runs of anything else as one '-' ('Inês Côrte-Real'
    -> 'Ines-Corte-Real', '../../x' -> 'x')."""
    flat = unicodedata.normalize("NFKD", text).encode("ascii", "ignore").decode()
    return re.sub(r"[^A-Za-z0-9]+", "-", flat).strip("-")
