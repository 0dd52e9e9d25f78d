"""Names the file system would refuse, found before anything is opened (no numpy, no
Vulkan: the commands' planning imports it): a NUL, a file name over ``NAME_MAX`` bytes, a
path over the system's limit; and a long name cut short for a message."""

from __future__ import annotations

import errno
import os
from pathlib import Path

NAME_MAX = 255   # bytes of one file name (Linux, macOS; Windows counts 255 characters)


def short_name(text: object, limit: int = 60) -> str:
    """``text`` for a message, cut to about ``limit`` characters."""
    text = str(text)
    return text if len(text) <= limit else f"{text[:limit]}... ({len(text)} characters)"


def name_refusal(path: str | Path) -> str | None:
    """Why the system would refuse ``path`` as a file name (a NUL, a name or path too
    long), or None."""
    text = os.fspath(path)
    if "\0" in text:
        return "a NUL character is in the name"
    try:
        encoded = os.fsencode(text)
    except UnicodeError:
        return "the name cannot be encoded for the file system"
    longest = max((len(part) for part in encoded.split(b"/")), default=0)
    if longest > NAME_MAX:
        return f"a file name is too long ({longest} bytes, at most {NAME_MAX})"
    try:
        os.lstat(text)
    except OSError as exc:
        if exc.errno == errno.ENAMETOOLONG:
            return f"the path is too long ({len(encoded)} bytes)"
    except ValueError:
        return "the name is not one the system takes"
    return None
