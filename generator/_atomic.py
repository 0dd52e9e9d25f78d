"""Atomic file replacement: write to a temporary file in the target directory, then rename."""

from __future__ import annotations

import contextlib
import os
import secrets
from collections.abc import Iterator
from typing import BinaryIO


@contextlib.contextmanager
def atomic_writer(path: str | os.PathLike[str]) -> Iterator[BinaryIO]:
    """Yield a binary file that replaces ``path`` only if the block completes.

    The temporary file lives in the same directory so that os.replace is a
    rename within one file system (atomic on POSIX and Windows); on any
    exception it is removed and ``path`` is left as it was. It is created with
    mode 0o666 minus the umask, like an ordinary open(). No fsync: the aim is
    that a failed or interrupted generator run never leaves a half-written
    model, and fsync of a 60 MB file would cost more than the whole run.
    """
    target = os.fspath(path)
    directory, base = os.path.split(os.path.abspath(target))
    tmp = os.path.join(directory, f".{base}.{secrets.token_hex(4)}.tmp")
    try:
        fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_BINARY", 0), 0o666)
    except OSError as exc:
        # Report the file the user named, not the temporary one.
        raise OSError(exc.errno, exc.strerror, target) from None
    try:
        with os.fdopen(fd, "wb") as f:
            yield f
        os.replace(tmp, target)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise
