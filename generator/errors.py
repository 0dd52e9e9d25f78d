"""Exceptions raised by the generator and the model reader.

Both carry a single-line, user-facing message, so the command line can print
them as they are and library callers (the renderer) can show them unchanged.
"""

from __future__ import annotations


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
