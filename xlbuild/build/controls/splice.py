"""Where the controls go in the parts XlsxWriter wrote (the sheet, its drawing, its rels,
[Content_Types].xml), found by parsing them with expat, which gives each element's byte offset;
and the insertion there. The parts are never serialized again, so every byte XlsxWriter wrote
stays as it was.

Imports the standard library only.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from xml.parsers import expat


@dataclass(frozen=True)
class Element:
    """An element as written: its qualified name, the byte offset of its start tag, its
    attributes (namespace declarations included, as written)."""

    name: str
    offset: int
    attrs: dict[str, str]

    @property
    def local(self) -> str:
        return self.name.rpartition(":")[2]


@dataclass
class Root:
    """A part's root element and its children: ``head_end`` is the offset of the ``>`` that
    ends the root's start tag (where declarations go), ``end`` that of its end tag."""

    name: str = ""
    attrs: dict[str, str] = field(default_factory=dict)
    children: list[Element] = field(default_factory=list)
    head_end: int = -1
    end: int = -1


@dataclass
class Worksheet(Root):
    """A worksheet part: the root, its children, and the attributes the grid is read from
    (<sheetFormatPr>, each <col> of <cols>, each <row> of <sheetData>)."""

    cols: list[dict[str, str]] = field(default_factory=list)
    rows: list[dict[str, str]] = field(default_factory=list)

    @property
    def tail(self) -> list[Element]:
        """The root's children after <sheetData>, where CT_Worksheet's later elements are."""
        data = next((i for i, e in enumerate(self.children) if e.local == "sheetData"), None)
        if data is None:
            raise ValueError("worksheet has no <sheetData>")
        return self.children[data + 1:]

    @property
    def sheet_format(self) -> dict[str, str]:
        return next((e.attrs for e in self.children if e.local == "sheetFormatPr"), {})

    def child(self, local: str) -> Element | None:
        """The first child after <sheetData> of that local name."""
        return next((e for e in self.tail if e.local == local), None)

    def before(self, successors: set[str]) -> int:
        """Where an element goes that must precede ``successors`` (local names): before the
        first of them after <sheetData>, else before the end tag."""
        return next((e.offset for e in self.tail if e.local in successors), self.end)


def read_root(data: bytes) -> Root:
    """The root of an XML part, its children and their offsets."""
    return _parse(data, Root())


def read_worksheet(data: bytes) -> Worksheet:
    """A worksheet part: its root, children, offsets, and its columns' and rows' attributes."""
    sheet = Worksheet()

    def grandchild(parent: str, name: str, attrs: dict[str, str]) -> None:
        local = name.rpartition(":")[2]
        if local == "row" and parent == "sheetData":
            sheet.rows.append(attrs)
        elif local == "col" and parent == "cols":
            sheet.cols.append(attrs)

    return _parse(data, sheet, grandchild)


def _parse(data: bytes, root: Root, grandchild: Callable[[str, str, dict], None] | None = None):
    """Fill ``root`` from ``data``; ``grandchild(parent, name, attrs)`` sees the elements one
    level below the root's children, ``parent`` the local name of the child they are in (the
    elements deeper still, most of a sheet's, cost one call and a test each)."""
    parser = expat.ParserCreate()
    depth = 0
    parent = ""

    def head_end(*_) -> None:  # the first event after the root's start tag: just past its '>'
        if root.head_end < 0:
            root.head_end = parser.CurrentByteIndex - 1
            parser.DefaultHandlerExpand = None

    def start(name: str, attrs: dict[str, str]) -> None:
        nonlocal depth, parent
        depth += 1
        if depth > 3:
            return
        if depth == 3:
            if grandchild is not None:
                grandchild(parent, name, attrs)
        elif depth == 2:
            head_end()
            root.children.append(Element(name, parser.CurrentByteIndex, attrs))
            parent = name.rpartition(":")[2]
        else:
            root.name, root.attrs = name, attrs
            parser.DefaultHandlerExpand = head_end

    def end(_name: str) -> None:
        nonlocal depth
        depth -= 1
        if depth == 0:
            head_end()
            root.end = parser.CurrentByteIndex

    parser.StartElementHandler, parser.EndElementHandler = start, end
    parser.Parse(data, True)
    if data[root.head_end - 1:root.head_end + 1] == b"/>" or not data.startswith(b"</", root.end):
        raise ValueError(f"<{root.name}/> is empty: nothing can be inserted into it")
    return root


def insert(data: bytes, insertions: list[tuple[int, str]]) -> bytes:
    """``data`` with each text inserted at its byte offset; texts at one offset in list order."""
    out, last = [], 0
    for at, text in sorted(insertions, key=lambda i: i[0]):
        out += (data[last:at], text.encode("utf-8"))
        last = at
    out.append(data[last:])
    return b"".join(out)
