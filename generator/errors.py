"""Exceptions raised by the generator and the model reader, and how messages look.

Both carry a single-line, user-facing message, so the command line can print
them as they are and library callers (the renderer) can show them unchanged.
``flush_stdout`` ends both command lines: a reader of their output that went away
is not an error.
"""

from __future__ import annotations

import contextlib
import os
import sys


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


def quote(text: str, limit: int = 60, quoted: bool = True) -> str:
    """``text`` for a one-line message: its repr (``quoted``) or itself, cut to ``limit``
    characters with "..." and the full length added, so a 1 MB line or argument is
    quoted as a short one."""
    shown = repr(text[:limit]) if quoted else text[:limit]
    return shown if len(text) <= limit else f"{shown}... ({len(text):,} characters)"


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
