"""Opening the files a user names: regular files only, of bounded size.

Every reader of a user's file (scenes, models and the files they refer to, textures, patch
files) goes through here, so each refuses the same things with the same words:

* a FIFO, a device (``/dev/zero``), a socket or a folder: ``not a regular file (a FIFO)``,
  found by ``stat`` before the file is opened, so nothing blocks waiting for a writer or
  reads without end (the file is then opened non-blocking and checked again, for one
  swapped in between);
* a loop of symbolic links: ``a loop of symbolic links`` (``Path.resolve`` raises
  RuntimeError for one before Python 3.13: ``resolve`` turns it into this OSError);
* a file larger than its kind's bound in ``LIMITS``: its size and the bound, unread.

Failures are ``InputError``, an OSError whose ``strerror`` is the reason without the path,
so callers that report ``exc.strerror`` need no change; a missing file stays the system's
FileNotFoundError.
"""

from __future__ import annotations

import errno
import io
import os
import stat
from pathlib import Path

#: The most bytes read from a file of each kind (the PLY reader also checks a model's size
#: against its header). A model's data and the files its format refers to (an OBJ's
#: material library, a glTF's buffers) are "model"s; other groups' text formats (foreign.py) are
#: read up to "text model".
LIMITS = {
    "scene": 256 << 20,
    "model": 8 << 30,
    "text model": 512 << 20,   # other groups' text formats (parsed into memory at once)
    "image": 2 << 30,
    "patch": 256 << 20,
}

_KINDS = (
    (stat.S_ISDIR, "a folder"),
    (stat.S_ISFIFO, "a FIFO"),
    (stat.S_ISCHR, "a character device"),
    (stat.S_ISBLK, "a block device"),
    (stat.S_ISSOCK, "a socket"),
)


class InputError(OSError):
    """A file that cannot be read as input: ``strerror`` says why, ``filename`` names it."""


def _bytes(n: int) -> str:
    return f"{n:,} bytes"


def what_it_is(mode: int) -> str:
    """``"a FIFO"``, ``"a folder"``, ... for a ``st_mode`` that is not a regular file's."""
    for test, name in _KINDS:
        if test(mode):
            return name
    return "not a file"


def _refuse(name: str, st: os.stat_result, kind: str | None) -> None:
    if not stat.S_ISREG(st.st_mode):
        code = errno.EISDIR if stat.S_ISDIR(st.st_mode) else errno.EINVAL
        raise InputError(code, f"not a regular file ({what_it_is(st.st_mode)})", name)
    limit = LIMITS.get(kind) if kind else None
    if limit is not None and st.st_size > limit:
        a = "an" if kind and kind[0] in "aeiou" else "a"
        raise InputError(errno.EFBIG, f"{_bytes(st.st_size)}, over the limit of "
                         f"{_bytes(limit)} for {a} {kind} file", name)


def _stat_error(name: str, exc: OSError) -> OSError:
    if exc.errno == errno.ELOOP:
        return InputError(errno.ELOOP, "a loop of symbolic links", name)
    return exc


def check(path: str | os.PathLike[str], kind: str | None = None) -> os.stat_result:
    """The ``stat`` of ``path`` (links followed) if it is a regular file within the bound of
    ``kind`` (a key of ``LIMITS``; None: no bound). Raises InputError otherwise, and the
    system's OSError (FileNotFoundError, PermissionError, ...) when it cannot be looked at."""
    name = os.fspath(path)
    try:
        st = os.stat(name)
    except OSError as exc:
        raise _stat_error(name, exc) from None
    _refuse(name, st, kind)
    return st


def open_input(path: str | os.PathLike[str], kind: str | None = None) -> io.BufferedReader:
    """``open(path, "rb")`` for a regular file within the bound of ``kind``.

    The file is looked at before it is opened, then opened non-blocking (a FIFO put in its
    place meanwhile does not block the open) and looked at again."""
    name = os.fspath(path)
    check(name, kind)
    flags = os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_CLOEXEC", 0)
    try:
        fd = _open_confined(name, flags | getattr(os, "O_BINARY", 0))
    except OSError as exc:
        raise _stat_error(name, exc) from None
    try:
        _refuse(name, os.fstat(fd), kind)
        if flags & getattr(os, "O_NONBLOCK", 0):
            os.set_blocking(fd, True)
    except BaseException:
        os.close(fd)
        raise
    # Outside the try: once the file object owns fd, closing fd here too (a Ctrl-C as
    # fdopen returns) would close it twice, the second time maybe another file's.
    return os.fdopen(fd, "rb")


def _open_confined(name: str, flags: int) -> int:
    """``os.open(name, flags)``; within ``generator.confined`` (``vkengine models``), the
    file is opened in its folder opened from a root one name at a time, without following
    a link (``open_folder``), the last name too: a file swapped for a link to elsewhere
    after the caller checked its path is refused, unread."""
    from ._atomic import confined_roots, open_folder

    roots = confined_roots()
    if roots is None:
        return os.open(name, flags)
    folder, base = os.path.split(os.path.realpath(name))
    dfd = open_folder(folder, roots, name=name, verb="read")
    try:
        return os.open(base, flags | getattr(os, "O_NOFOLLOW", 0), dir_fd=dfd)
    except OSError as exc:
        if exc.errno == errno.ELOOP:
            raise InputError(errno.EACCES, "a symbolic link put in its place: not read",
                             name) from None
        raise
    finally:
        os.close(dfd)


def read_input(path: str | os.PathLike[str], kind: str | None = None) -> bytes:
    """The whole of a regular file within the bound of ``kind``; a file that grows past the
    size it had when opened is read no further than one byte beyond it, and refused."""
    name = os.fspath(path)
    with open_input(name, kind) as f:
        size = os.fstat(f.fileno()).st_size
        data = f.read(size + 1)
    if len(data) > size:
        raise InputError(errno.EFBIG, "the file grew while it was being read", name)
    return data


def resolve(path: str | os.PathLike[str]) -> Path:
    """``Path(path).resolve()``, a loop of symbolic links raised as InputError (OSError).
    Python 3.11 and 3.12 raise RuntimeError on a loop; 3.13 returns the loop's path as it
    is, still a link, which ``stat`` then refuses with ELOOP."""
    p = Path(path)
    try:
        resolved = p.resolve()
    except RuntimeError:
        raise InputError(errno.ELOOP, "a loop of symbolic links", os.fspath(p)) from None
    if resolved.is_symlink():   # only a loop (or a dangling link) is left a link
        try:
            os.stat(resolved)
        except OSError as exc:
            if exc.errno == errno.ELOOP:
                raise InputError(errno.ELOOP, "a loop of symbolic links",
                                 os.fspath(p)) from None
    return resolved
