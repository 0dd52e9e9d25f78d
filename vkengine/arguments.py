"""The Python API's checks of what a caller passes that are not about rendering: paths
taken as ``open()`` takes them, and values shown short in a one-line message."""

from __future__ import annotations

import os
from pathlib import Path

from .errors import EngineError

#: Longest value a message quotes (a 10**400 time, a 5,000-character name): cut after it.
SHOWN = 60


def shown(value: object) -> str:
    """``repr(value)``, control characters escaped (repr does), cut to about ``SHOWN``
    characters; an int of many digits as its digit count."""
    if isinstance(value, int) and not isinstance(value, bool) and abs(value) >= 10**SHOWN:
        return f"an integer of {len(str(abs(value)))} digits"
    text = repr(value)
    return text if len(text) <= SHOWN else text[:SHOWN - 3] + "..."


def shown_size(width: object, height: object) -> str:
    """``640x480``; ``(an integer of 401 digits, 2)`` where a side is not short."""
    w, h = shown(width), shown(height)
    return f"{w}x{h}" if w.lstrip("-").isdigit() and h.lstrip("-").isdigit() else f"({w}, {h})"


def fs_path(value: object, what: str = "path", *, nul_ok: bool = False) -> Path:
    """``value`` as ``open()`` takes it (str, bytes, or an ``os.PathLike`` giving either)
    as a ``Path``; anything else, or a NUL byte in it (unless ``nul_ok``: the caller
    reports it), is a one-line ``EngineError`` naming ``what``."""
    if isinstance(value, os.PathLike):
        try:
            value = os.fspath(value)
        except Exception as exc:   # a broken __fspath__: the caller's object, said short
            raise EngineError(f"{what}: its __fspath__() failed ({type(exc).__name__})"
                              ) from None
    if isinstance(value, bytes):
        value = os.fsdecode(value)
    if not isinstance(value, str):
        raise EngineError(f"{what} must be a path (str, bytes or os.PathLike), got "
                          f"{type(value).__name__}")
    if "\0" in value and not nul_ok:
        raise EngineError(f"{what} {shown(value)}: a file name cannot contain a NUL byte")
    return Path(value)


__all__ = ["SHOWN", "fs_path", "shown", "shown_size"]
