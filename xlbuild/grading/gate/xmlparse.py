"""XML from a returned file, streamed through expat a chunk at a time: read as UTF-8 whatever
it says, names as 'namespace local', and a DTD or an entity declaration refused (again: the
byte scan refused them first), so entities are never resolved."""
from __future__ import annotations

from xml.parsers import expat

from .container import Container
from .reasons import Refusal, shown


def parser(name: str) -> expat.XMLParserType:
    """An expat parser for the entry `name`, refusing any DTD or entity declaration."""
    what = shown(name)

    def no_dtd(*_):
        raise Refusal(f"hostile XML: a DTD in {what}")

    def no_entity(*_):
        raise Refusal(f"hostile XML: an entity declaration in {what}")

    p = expat.ParserCreate("utf-8", " ")
    p.SetParamEntityParsing(expat.XML_PARAM_ENTITY_PARSING_NEVER)
    p.StartDoctypeDeclHandler = no_dtd
    p.EntityDeclHandler = no_entity
    p.ExternalEntityRefHandler = no_entity
    p.buffer_text = True
    return p


def feed(z: Container, name: str, p: expat.XMLParserType, limit: int | None = None) -> None:
    """Stream the entry through `p`; it may declare at most `limit` bytes (a small part's
    limit unless given)."""
    try:
        for block in z.read(name, z.limits.small_part if limit is None else limit):
            p.Parse(block, False)
        p.Parse(b"", True)
    except expat.ExpatError as e:
        raise Refusal(f"damaged: unreadable XML in {shown(name)} (line {e.lineno})") from None


def parse(z: Container, name: str, start=None, end=None, text=None, limit: int | None = None) -> None:
    """Stream the entry through expat, calling start(name, attrs), end(name), text(data)."""
    p = parser(name)
    if start:
        p.StartElementHandler = start
    if end:
        p.EndElementHandler = end
    if text:
        p.CharacterDataHandler = text
    feed(z, name, p, limit)


def local(name: str) -> str:
    """An element's or attribute's name without its namespace."""
    return name.rpartition(" ")[2]


def attr(attrs: dict[str, str], name: str, ns: str | None = None) -> str | None:
    """The attribute `name`, in namespace `ns` (None: no namespace, as OOXML's attributes)."""
    return attrs.get(name if ns is None else f"{ns} {name}")
