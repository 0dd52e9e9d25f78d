"""A small, safe XML reader built directly on expat.

Why not ``xml.etree``: the loader needs the line of every element for its messages, and it must
refuse DTDs and entities (entity-expansion bombs, external entities) outright. expat reports
the current line in each start handler, and a DOCTYPE / entity declaration handler that raises
stops the parse before anything is expanded. Building the tree with handlers is also iterative,
so nesting depth is limited only by memory.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from xml.parsers import expat

from vkengine.errors import SceneError


@dataclass(slots=True, eq=False)
class XmlElement:
    """One element: its tag, attributes, line and child elements (text is not kept)."""

    tag: str
    """The tag as written (used in messages)."""
    name: str
    """The lower-case tag (used for matching: element names are case-insensitive)."""
    attrs: dict[str, tuple[str, str]]
    """Lower-case attribute name -> (name as written, value)."""
    line: int
    children: list[XmlElement] = field(default_factory=list)
    text_line: int = 0
    """Line of the first non-blank character data inside the element, 0 if none."""


class _Refused(Exception):
    """Raised inside an expat handler; carries the message, the line is read afterwards."""


def parse_xml(text: str, source: str) -> XmlElement:
    """Parse ``text`` and return its root element.

    ``source`` is the name used in messages. Raises SceneError ``source:LINE: ...`` for syntax
    errors, DOCTYPE declarations (hence any entity declaration or external DTD) and duplicate
    attributes that differ only by case.
    """
    parser = expat.ParserCreate()
    # Never read an external DTD or parameter entity, even if a DOCTYPE slipped through.
    parser.SetParamEntityParsing(expat.XML_PARAM_ENTITY_PARSING_NEVER)
    # Unbuffered: with buffering, the handler runs at the *next* event and its line is off.
    parser.buffer_text = False
    root: list[XmlElement] = []
    stack: list[XmlElement] = []

    def start(tag: str, attributes: dict[str, str]) -> None:
        attrs: dict[str, tuple[str, str]] = {}
        for key, value in attributes.items():
            low = key.lower()
            if low in attrs:
                raise _Refused(
                    f'<{tag}> has attribute "{low}" twice (names are case-insensitive)'
                )
            attrs[low] = (key, value)
        element = XmlElement(tag, tag.lower(), attrs, parser.CurrentLineNumber)
        if stack:
            stack[-1].children.append(element)
        else:
            root.append(element)
        stack.append(element)

    def end(tag: str) -> None:
        stack.pop()

    def chars(data: str) -> None:
        stripped = data.lstrip()
        if stack and not stack[-1].text_line and stripped:
            lead = data[: len(data) - len(stripped)]
            stack[-1].text_line = parser.CurrentLineNumber + lead.count("\n")

    def doctype(*_args: object) -> None:
        raise _Refused("DOCTYPE declarations are not allowed (DTDs and entities are refused)")

    def entity(*_args: object) -> None:
        raise _Refused("entity declarations are not allowed")

    def external(*_args: object) -> int:
        raise _Refused("external entities are not allowed")

    parser.StartElementHandler = start
    parser.EndElementHandler = end
    parser.CharacterDataHandler = chars
    parser.StartDoctypeDeclHandler = doctype
    parser.EntityDeclHandler = entity
    parser.UnparsedEntityDeclHandler = entity
    parser.ExternalEntityRefHandler = external
    try:
        # A str is parsed as UTF-8 whatever the XML declaration says; the caller decoded it.
        parser.Parse(text, True)
    except expat.ExpatError as err:
        message = expat.ErrorString(err.code) if err.code is not None else str(err)
        raise SceneError(f"{source}:{err.lineno}: XML syntax error: {message}") from None
    except _Refused as err:
        raise SceneError(f"{source}:{parser.CurrentLineNumber}: {err}") from None
    if not root:  # pragma: no cover - expat reports "no element found" first
        raise SceneError(f"{source}:1: XML syntax error: no element found")
    return root[0]
