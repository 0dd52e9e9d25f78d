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
