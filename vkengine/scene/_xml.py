"""A small, safe XML reader built directly on expat.

Why not ``xml.etree``: the loader needs the line and column of every element for its
messages, and it must refuse DTDs and entities (entity-expansion bombs, external entities)
outright. expat reports the current position in each start handler, and a DOCTYPE / entity
declaration handler that raises stops the parse before anything is expanded. Building the
tree with handlers is also iterative, so nesting depth is limited only by memory.

expat is given the file's bytes, so it decodes them by the XML declaration's ``encoding``
(UTF-8 when there is none; UTF-16 by its byte-order mark; ISO-8859-1, US-ASCII and the
single-byte codecs Python knows, such as windows-1252). UTF-16 without a
byte-order mark is read too; UTF-32, which expat does not read, is named in the error.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from xml.parsers import expat

from generator.errors import quote
from vkengine.errors import SceneError


@dataclass(slots=True, eq=False)
class XmlElement:
    """One element: its tag, attributes, position and child elements (text is not kept)."""

    tag: str
    """The tag as written (used in messages)."""
    name: str
    """The lower-case tag (used for matching: element names are case-insensitive)."""
    attrs: dict[str, tuple[str, str]]
    """Lower-case attribute name -> (name as written, value)."""
    line: int
    offset: int
    """Byte offset of the ``<`` in the file: its column and its attributes' positions are
    found from it when a message needs them (``XmlDocument.position``)."""
    children: list[XmlElement] = field(default_factory=list)
    text_line: int = 0
    """Line of the first non-blank character data inside the element, 0 if none."""
    text_col: int = 0


class XmlDocument:
    """The parsed file: its root element and the bytes (for attribute positions)."""

    def __init__(self, root: XmlElement, data: bytes, encoding: str,
                 guessed: tuple[str, int] | None = None) -> None:
        self.root = root
        self.data = data
        self.encoding = encoding
        self.guessed = guessed
        self.unquoted = 0
        """The line of the first attribute value written without quotes (read as TinyXML
        reads it; 0: none)."""
        """(encoding, byte offset of its first non-ASCII byte) when the file declared none
        and was not UTF-8: read as Windows-1252 (or Latin-1), as Windows editors save it."""

    def column(self, offset: int) -> int:
        """1-based column (in bytes) of byte ``offset``."""
        return _column(self.data, offset)

    def position(self, el: XmlElement, written: str | None = None) -> tuple[int, int]:
        """(line, column) of ``el``, or of its attribute ``written`` (its name as written).

        The attribute is found by scanning the start tag's bytes, only when a message needs
        it; the element's own position serves where it is not found (UTF-16 files)."""
        start = (el.line, self.column(el.offset))
        if written is None:
            return start
        try:
            name = written.encode(self.encoding)
        except (LookupError, UnicodeError):
            return start
        end = self.data.find(b">", el.offset)
        end = len(self.data) if end < 0 else end
        found = re.compile(rb"\s(" + re.escape(name) + rb")\s*=").search(
            self.data, el.offset, end
        )
        if found is None:
            return start
        pos = found.start(1)
        return el.line + self.data.count(b"\n", el.offset, pos), self.column(pos)


class _Refused(Exception):
    """Raised inside an expat handler; carries the message, the position is read afterwards."""


_DECLARED = re.compile(rb"""^(?:\xef\xbb\xbf)?<\?xml[^>]*?encoding\s*=\s*["']([A-Za-z0-9._-]+)""")


_TAG = re.compile(rb"<[A-Za-z][^<>]*>")
_UNQUOTED = re.compile(rb"""(\s[A-Za-z_][\w.:-]*\s*=\s*)([^\s"'<>=]+?)(?=\s|/?>)""")


def parse_xml(data: bytes, source: str) -> XmlDocument:
    """Parse the file's bytes ``data`` and return the document (``_parse``). A file that
    is not XML only because attribute values lack their quotes (``<point X=-10 Y=10/>``, as
    the 2020/21 statement's examples wrote them and TinyXML, which the students used,
    reads them) is read with the quotes added; ``XmlDocument.unquoted`` is then the line of
    the first such value."""
    try:
        return _parse(data, source)
    except SceneError as err:
        if "XML syntax error" not in str(err):
            raise
        fixed, first = _quote_values(data)
        if first is None:
            raise
        try:
            doc = _parse(fixed, source)
        except SceneError:
            raise err from None
        doc.unquoted = first
        return doc


def _quote_values(data: bytes) -> tuple[bytes, int | None]:
    """``data`` with quotes around the attribute values inside tags that have none (also
    instead of the typographic quotes of a value copied from a statement's PDF), and the
    line of the first; (data, None) when there is none."""
    first: list[int] = []

    def tag(m: re.Match[bytes]) -> bytes:
        text = m.group(0)
        quoted = _UNQUOTED.sub(lambda v: v.group(1) + b'"' + _uncurl(v.group(2)) + b'"', text)
        if quoted != text and not first:
            first.append(data.count(b"\n", 0, m.start()) + 1)
        return quoted

    fixed = _TAG.sub(tag, data)
    return fixed, (first[0] if first else None)


_CURLY = (b"\xe2\x80\x9c", b"\xe2\x80\x9d")   # the statements' PDFs: file=”sphere.3d”


def _uncurl(value: bytes) -> bytes:
    """A value copied from a statement's PDF with its typographic quotes, without them."""
    for q in _CURLY:
        if value.startswith(q):
            value = value[len(q):]
    for q in _CURLY:
        if value.endswith(q):
            value = value[:-len(q)]
    return value


def _parse(data: bytes, source: str) -> XmlDocument:
    """Parse the file's bytes ``data`` and return the document.

    ``source`` is the name used in messages. Raises SceneError ``source:LINE: ...`` for
    syntax errors (mismatched tags name the element left open and where it was opened),
    text that is not in the declared encoding, DOCTYPE declarations (hence any entity
    declaration or external DTD) and duplicate attributes that differ only by case.
    The error's ``column`` attribute is the 1-based column, 0 when unknown.
    """
    declared = _DECLARED.match(data)
    encoding = declared.group(1).decode("ascii").lower() if declared else "utf-8"
    guessed = None if declared else _guess_single_byte(data)
    if guessed is not None:
        encoding = guessed[0]
    parser = expat.ParserCreate(encoding=guessed[0] if guessed else None)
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
                    f'<{quote(tag, quoted=False)}> has attribute '
                    f'"{quote(low, quoted=False)}" twice '
                    "(names are case-insensitive)"
                )
            attrs[low] = (key, value)
        element = XmlElement(tag, tag.lower(), attrs, parser.CurrentLineNumber,
                             parser.CurrentByteIndex)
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
            top = stack[-1]
            top.text_line = parser.CurrentLineNumber + lead.count("\n")
            top.text_col = (
                len(lead) - lead.rfind("\n") if "\n" in lead
                else parser.CurrentColumnNumber + len(lead) + 1
            )  # fmt: skip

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
        parser.Parse(data, True)
    except expat.ExpatError as err:
        raise _syntax_error(err, data, source, stack, encoding, declared is not None) from None
    except _Refused as err:
        raise _located(
            f"{source}:{parser.CurrentLineNumber}: {err}", parser.CurrentColumnNumber + 1
        ) from None
    except (LookupError, ValueError) as err:  # an encoding Python has no codec for
        raise _located(f"{source}:1: cannot read the declared encoding: {err}", 1) from None
    if not root:  # pragma: no cover - expat reports "no element found" first
        raise _located(f"{source}:1: XML syntax error: no element found", 1)
    return XmlDocument(root[0], data, encoding, guessed)


def _guess_single_byte(data: bytes) -> tuple[str, int] | None:
    """For a file without an encoding declaration that is not UTF-8 (nor UTF-16/32):
    ("windows-1252", offset of the first non-UTF-8 byte), or "iso-8859-1" where a byte is
    one Windows-1252 leaves undefined; None for UTF-8 (with or without a BOM) and wide text.
    Students on Windows saved their Portuguese comments so (``ç``, ``ã``)."""
    if data.startswith((b"\xff\xfe", b"\xfe\xff")) or b"\x00" in data[:4]:
        return None
    bad = _first_non_utf8(data)
    if bad is None:
        return None
    try:
        data.decode("cp1252")
    except UnicodeDecodeError:
        return "iso-8859-1", bad
    return "windows-1252", bad


def _located(message: str, column: int) -> SceneError:
    err = SceneError(message)
    err.column = column
    return err


def _syntax_error(
    err: expat.ExpatError, data: bytes, source: str, stack: list[XmlElement],
    encoding: str, declared: bool,
) -> SceneError:  # fmt: skip
    """The one-line message for an expat error, with the detail a student needs."""
    wide = _wide_encoding(data)
    if wide:
        return _located(f"{source}:1: the scene is {wide} text; save it as UTF-8", 1)
    message = expat.ErrorString(err.code) if err.code is not None else str(err)
    column = (err.offset or 0) + 1
    where = f"{source}:{err.lineno}"
    if err.code == expat.errors.codes[expat.errors.XML_ERROR_TAG_MISMATCH] and stack:
        opened = stack[-1]
        closing = _closing_name(data, err)
        found = f"</{quote(closing, quoted=False)}> " if closing else "the end tag "
        message = (
            f"mismatched tag: {found}does not close <{quote(opened.tag, quoted=False)}>, "
            f"opened at line {opened.line}, column {_column(data, opened.offset)}"
        )
    elif err.code == expat.errors.codes[expat.errors.XML_ERROR_NO_ELEMENTS] and stack:
        opened = stack[-1]
        message = (
            f"{message}: the file ends inside <{quote(opened.tag, quoted=False)}>, opened at line "
            f"{opened.line}, column {_column(data, opened.offset)}"
        )
    elif err.code == expat.errors.codes[expat.errors.XML_ERROR_INVALID_TOKEN] and (
        encoding.replace("-", "").replace("_", "") in ("utf8", "")
    ):
        bad = _first_non_utf8(data)
        if bad is not None:
            line = data[:bad].count(b"\n") + 1
            hint = (
                "" if declared else
                '; if it is Latin-1, declare it: <?xml version="1.0" encoding="ISO-8859-1"?>'
            )  # fmt: skip
            return _located(
                f"{source}:{line}: not UTF-8 text (byte 0x{data[bad]:02x}){hint}",
                _column(data, bad),
            )
    return _located(f"{where}: XML syntax error: {message}", column)


def _wide_encoding(data: bytes) -> str:
    """"UTF-32" when ``data`` starts as UTF-32 text, which expat does not read (with or
    without a byte-order mark: an XML file's first character is ASCII, so three NUL bytes
    beside it give the width away); "" otherwise. expat reads UTF-16 with or without one."""
    head = data[:4]
    if len(head) < 4:
        return ""
    if head in (b"\xff\xfe\x00\x00", b"\x00\x00\xfe\xff"):
        return "UTF-32"
    zero = [b == 0 for b in head]
    if zero in ([False, True, True, True], [True, True, True, False]):
        return "UTF-32"
    return ""


def _column(data: bytes, offset: int) -> int:
    """1-based column (in bytes) of byte ``offset`` of ``data``."""
    return offset - data.rfind(b"\n", 0, offset)


def _closing_name(data: bytes, err: expat.ExpatError) -> str:
    """The name in the end tag expat stopped at (``err`` points into ``</name``)."""
    lines = data.split(b"\n", err.lineno)
    if len(lines) < err.lineno:
        return ""
    text = lines[err.lineno - 1][max((err.offset or 0) - 2, 0):]
    found = re.match(rb"</?([^\s>/]+)", text)
    return found.group(1).decode("utf-8", "replace") if found else ""


def _first_non_utf8(data: bytes) -> int | None:
    try:
        data.decode("utf-8")
    except UnicodeDecodeError as err:
        return err.start
    return None
