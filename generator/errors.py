"""Exceptions raised by the generator and the model reader, and how messages look.

Both carry a single-line, user-facing message, so the command line can print
them as they are and library callers (the renderer) can show them unchanged.
``flush_stdout`` ends both command lines: a reader of their output that went away
is not an error.
"""

from __future__ import annotations

import contextlib
import os
import re
import sys
from collections.abc import Iterator


class ModelError(Exception):
    """A model or patch file is missing, truncated or malformed.

    The message is one line of the form ``"path: what is wrong"`` (patch files
    add the line number: ``"path:line: what is wrong"``).
    """


class UsageError(Exception):
    """The command line (or a primitive's parameters) is wrong.

    The message names the offending argument, e.g. ``"SLICES must be an
    integer >= 3 (got '2')"``.
    """



@contextlib.contextmanager
def reading(name: str) -> Iterator[None]:
    """Reading the model file ``name``: a missing file, a system error or no memory as the
    one-line ``ModelError`` the model readers raise."""
    try:
        yield
    except FileNotFoundError:
        raise ModelError(f"{name}: cannot read: no such file") from None
    except OSError as exc:
        raise ModelError(f"{name}: cannot read: {exc.strerror or exc}") from None
    except MemoryError:
        raise ModelError(f"{name}: not enough memory to read it") from None

def quote(text: str, limit: int = 60, quoted: bool = True) -> str:
    """``text`` for a one-line message: its repr (``quoted``) or itself, cut to ``limit``
    characters with "..." and the full length added, so a 1 MB line or argument is
    quoted as a short one."""
    shown = repr(text[:limit]) if quoted else text[:limit]
    return shown if len(text) <= limit else f"{shown}... ({len(text):,} characters)"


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
    break one: one name stays one line. Every command of both tools prints names through it
    (``vkengine.errors.printable`` is this one)."""
    return _UNSHOWN.sub(_escape, str(text))


def flush_stdout() -> None:
    """Flush stdout; a reader that has gone (``generator info x.3d | head -1``) is not an
    error: the rest of the output is dropped quietly and the exit status stays. The
    engine's command line ends with it too."""
    try:
        sys.stdout.flush()
    except BrokenPipeError:
        # Point the descriptor at /dev/null, or Python's own flush at exit would
        # report the broken pipe again ("Exception ignored ...").
        with contextlib.suppress(OSError, ValueError):
            devnull = os.open(os.devnull, os.O_WRONLY)
            os.dup2(devnull, sys.stdout.fileno())
            os.close(devnull)
