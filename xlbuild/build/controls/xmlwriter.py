"""The small XML writer the controls' elements are written with, in XlsxWriter's manner: start,
end, empty and data elements, every attribute value and text escaped here and nowhere else,
empty elements as ``<a/>``, no whitespace between elements.

Imports nothing beyond the standard library.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable

Attributes = Iterable[tuple[str, object]]  # (name, value) pairs, in the order written

DECLARATION = '<?xml version="1.0" encoding="UTF-8" standalone="yes"?>\n'


def escape(text: object) -> str:
    """``text`` for an attribute value or element content: &, <, > and " as entities."""
    return (str(text).replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;")
            .replace('"', "&quot;"))


def attributes(attrs: Attributes) -> str:
    """`` name="value"`` for each pair, values escaped."""
    return "".join(f' {name}="{escape(value)}"' for name, value in attrs)


class Writer:
    """Collects elements as text; :meth:`getvalue` returns what was written."""

    def __init__(self) -> None:
        self._out: list[str] = []

    def declaration(self) -> None:
        """The XML declaration Excel and XlsxWriter start a part with, then a line end."""
        self._out.append(DECLARATION)

    def start_tag(self, tag: str, attrs: Attributes = ()) -> None:
        self._out.append(f"<{tag}{attributes(attrs)}>")

    def end_tag(self, tag: str) -> None:
        self._out.append(f"</{tag}>")

    def empty_tag(self, tag: str, attrs: Attributes = ()) -> None:
        self._out.append(f"<{tag}{attributes(attrs)}/>")

    def data_element(self, tag: str, data: object, attrs: Attributes = ()) -> None:
        self._out.append(f"<{tag}{attributes(attrs)}>{escape(data)}</{tag}>")

    def getvalue(self) -> str:
        return "".join(self._out)


def written(write: Callable[..., None], *args) -> str:
    """What ``write(writer, *args)`` writes, as text."""
    w = Writer()
    write(w, *args)
    return w.getvalue()
