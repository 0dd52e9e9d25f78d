"""Errors whose text is the one line a user sees (no traceback)."""

from __future__ import annotations

import re
from collections.abc import Callable, Iterator
from contextlib import contextmanager

#: What a terminal acts on rather than shows: C0 and C1 controls (ESC, CR, LF, BS...) and
#: DEL, the Unicode line and paragraph separators, the bidirectional overrides and
#: isolates (which reorder what follows), and lone surrogates (a file name that is not
#: UTF-8, decoded with surrogateescape: printing it raises).
_UNSHOWN = re.compile("[\x00-\x1f\x7f-\x9f\u2028\u2029\u200e\u200f\u202a-\u202e"
                      "\u2066-\u2069\ud800-\udfff]")
_NAMED = {"\n": "\\n", "\r": "\\r", "\t": "\\t"}


def _escape(match: re.Match[str]) -> str:
    c = match.group()
    if c in _NAMED:
        return _NAMED[c]
    return f"\\x{ord(c):02x}" if ord(c) < 0x100 else f"\\u{ord(c):04x}"


def printable(text: object) -> str:
    """``text`` (a name, a message built from names) as it may be printed to a terminal:
    every control character written as an escape (``\\n``, ``\\x1b``, ``\\u202e``), so a
    crafted file or folder name can neither move the cursor, recolour, forge a line nor
    break one: one name stays one line. Every command prints names through it."""
    return _UNSHOWN.sub(_escape, str(text))


class EngineError(Exception):
    """A failure the user can act on; ``str(err)`` is the whole message."""


class SceneError(EngineError):
    """A scene file that cannot be read: ``scene.xml:LINE: what is wrong``; ``column``
    the column it names (0: none)."""

    column: int = 0


class DeviceError(EngineError):
    """No usable Vulkan driver or device."""


def is_vulkan_error(exc: BaseException) -> bool:
    """Whether ``exc`` is one of the binding's exceptions (one class per VkResult: out of
    memory, device lost...), which callers turn into one line naming their request."""
    return type(exc).__module__.startswith("vulkan")


@contextmanager
def vulkan_errors(message: Callable[[BaseException], EngineError]) -> Iterator[None]:
    """Within the block, a Vulkan error of the binding is ``message(exc)``, raised alone
    (``from None``: one line, no traceback of the binding); other exceptions pass."""
    try:
        yield
    except Exception as exc:
        if not is_vulkan_error(exc):
            raise
        raise message(exc) from None
