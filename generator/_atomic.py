"""Safe file output: write to a temporary file beside the target, then rename over it.

What a user can rely on (docs/generator.md says the same):

* a failed or interrupted write leaves the old file as it was and no temporary
  file: on any exception, and on SIGTERM, SIGHUP and SIGINT, which are turned
  into an exception for the length of the write, then re-delivered after the
  clean-up so the process ends as the signal intended;
* SIGKILL cannot be caught: its temporary file stays, and the next write to the
  same output removes it (only files of this module's exact name pattern, owned
  by this user, of a process on this host that no longer exists);
* a target that exists and is not a regular file (``/dev/null``, a FIFO, a
  terminal) is written to directly, never replaced by a regular file; a symbolic
  link is followed, so the file it points to is replaced and the link kept;
* a replaced file keeps its permission bits (and owner, where allowed);
* errors (``OSError``) name the path the caller gave, never the temporary file;
  ``ulimit -f`` gives EFBIG (SIGXFSZ is ignored during the write, as Python does
  at start-up) rather than killing the process.
"""

from __future__ import annotations

import contextlib
import contextvars
import errno
import os
import re
import secrets
import signal
import socket
import stat
import threading
import zlib
from collections.abc import Callable, Iterator
from types import FrameType
from typing import Any, BinaryIO

#: What ``signal.signal`` takes and returns (None: a handler not set from Python).
_Handler = Callable[[int, FrameType | None], Any] | int | signal.Handlers | None

#: Signals whose default action (end the process at once) would leave the temporary
#: file behind; during a write they raise instead, and are re-sent after the clean-up.
_CAUGHT = tuple(
    getattr(signal, name) for name in ("SIGTERM", "SIGHUP", "SIGINT") if hasattr(signal, name)
)

#: Room left in a file name (NAME_MAX is 255 bytes) for the temporary name's additions.
_BASE_BYTES = 200

#: Tags this host in temporary names, so a stale-file sweep on a shared (network) file
#: system never takes another machine's live process for a dead one.
_HOST = f"{zlib.crc32(socket.gethostname().encode()) & 0xFFFF:04x}"


class _Signalled(BaseException):
    """A caught signal, unwinding the write; the signal is re-sent afterwards."""

    def __init__(self, signum: int) -> None:
        super().__init__(signum)
        self.signum = signum


def _stem(base: str) -> str:
    """``base`` cut to _BASE_BYTES bytes (file-system encoding) for the temporary name."""
    while len(os.fsencode(base)) > _BASE_BYTES:
        base = base[:-1]
    return base


#: The end of every temporary name this module makes (see _temp_name); group 1 is the
#: writer's pid.
_SUFFIX = rf"\.~{_HOST}\.(\d+)\.[0-9a-f]{{8}}\.tmp"
_TEMP = re.compile(_SUFFIX + "$")


def _temp_pattern(base: str) -> re.Pattern[str]:
    """Names of this module's temporary files for ``base``; group 1 is the writer's pid."""
    return re.compile(rf"\.{re.escape(_stem(base))}{_SUFFIX}")


def _temp_name(directory: str, base: str) -> str:
    return os.path.join(
        directory, f".{_stem(base)}.~{_HOST}.{os.getpid()}.{secrets.token_hex(4)}.tmp"
    )


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except OSError:  # EPERM: it exists, owned by someone else
        return True
    return True


def _remove_stale(directory: str, base: str) -> None:
    """Delete temporary files of earlier writes to ``base`` whose process has died
    (SIGKILL, power loss): regular files of our name pattern, owned by this user."""
    pattern = _temp_pattern(base)
    with contextlib.suppress(OSError), os.scandir(directory) as entries:
        for entry in entries:
            match = pattern.fullmatch(entry.name)
            if not match or _alive(int(match.group(1))):
                continue
            with contextlib.suppress(OSError):
                st = entry.stat(follow_symlinks=False)
                if stat.S_ISREG(st.st_mode) and st.st_uid == os.geteuid():
                    os.unlink(entry.path)


def _named(exc: OSError, target: str, final: str) -> OSError:
    """``exc`` re-made to name ``target``, the caller's path, where it names none, the
    resolved path ``final`` or a temporary file (a failed rename names two). The
    subclass is kept (errno EPIPE stays BrokenPipeError); an error without errno (a
    library's own OSError) or about another file is returned unchanged."""
    ours = {None, final} | {
        n for n in (exc.filename, exc.filename2) if isinstance(n, str) and _TEMP.search(n)
    }
    if exc.errno is None or exc.filename not in ours:
        return exc
    return OSError(exc.errno, exc.strerror, target)


@contextlib.contextmanager
def _signals_raise() -> Iterator[list[int]]:
    """For the block, make SIGTERM/SIGHUP/SIGINT raise _Signalled where they would end the
    process at once (their handler is SIG_DFL), and ignore SIGXFSZ where it would.

    Yields a list that holds the signals caught; an application's own handlers, and
    ignored signals (nohup), are left alone. Handlers can be set only from the main
    thread; elsewhere nothing changes (a stale temporary file is then swept by the
    next write).
    """
    caught: list[int] = []
    if threading.current_thread() is not threading.main_thread():
        yield caught
        return

    def handler(signum: int, _frame: FrameType | None) -> None:
        caught.append(signum)
        if len(caught) == 1:  # a second signal must not interrupt the clean-up
            raise _Signalled(signum)

    saved: dict[int, _Handler] = {}
    try:
        for sig in _CAUGHT:
            if signal.getsignal(sig) == signal.SIG_DFL:
                saved[sig] = signal.signal(sig, handler)
        xfsz = getattr(signal, "SIGXFSZ", None)
        if xfsz is not None and signal.getsignal(xfsz) == signal.SIG_DFL:
            saved[xfsz] = signal.signal(xfsz, signal.SIG_IGN)
        yield caught
    finally:
        for sig, old in saved.items():
            signal.signal(sig, old)


def _resend(signum: int) -> None:
    """End the process with ``signum`` as its default action would (its handler is SIG_DFL
    again), so the parent sees "terminated by SIGTERM"; exit 128 + signum if it returns."""
    os.kill(os.getpid(), signum)
    raise SystemExit(128 + signum)


@contextlib.contextmanager
def atomic_writer(path: str | os.PathLike[str]) -> Iterator[BinaryIO]:
    """Yield a binary file whose content replaces ``path`` only if the block completes.

    The temporary file lives in the target's directory so that os.replace is a
    rename within one file system (atomic on POSIX); a new file gets mode 0o666
    minus the umask, like open(), a replaced one keeps its mode. A target that is
    not a regular file (device, FIFO) is opened and written directly. See the
    module docstring for signals and errors. No fsync: the aim is that a failed or
    interrupted run never leaves a half-written file, and fsync of a 60 MB model
    would cost more than the whole run.
    """
    target = os.fspath(path)
    final = os.path.realpath(target)  # write through a symbolic link, keep the link
    roots = _ROOTS.get()
    if roots is not None:
        with _confined_writer(target, final, roots) as f:
            yield f
        return
    try:
        try:
            old: os.stat_result | None = os.stat(final)
        except FileNotFoundError:
            old = None
        if old is not None and not stat.S_ISREG(old.st_mode) and not stat.S_ISDIR(old.st_mode):
            with open(final, "wb") as direct:
                yield direct
            return
        directory, base = os.path.split(final)
        _remove_stale(directory, base)
        with _signals_raise() as caught:
            tmp = _temp_name(directory, base)
            try:
                fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666)
            except BaseException:
                tmp = ""  # nothing was created (O_EXCL): nothing of ours to remove
                raise
            try:
                if old is not None:
                    os.fchmod(fd, stat.S_IMODE(old.st_mode))
                    if (old.st_uid, old.st_gid) != (os.geteuid(), os.getegid()):
                        with contextlib.suppress(OSError):  # only root may give files away
                            os.fchown(fd, old.st_uid, old.st_gid)
                with os.fdopen(fd, "wb") as f:
                    yield f
                os.replace(tmp, final)
            except BaseException:
                # Also reached when the signal lands after the rename: then the
                # file is complete and the unlink finds nothing.
                with contextlib.suppress(OSError):
                    os.unlink(tmp)
                raise
    except _Signalled as sig:
        _resend(sig.signum)  # the handlers are SIG_DFL again here
    except OSError as exc:
        raise _named(exc, target, final) from None
    if caught:  # a signal that arrived after the last point where it could raise
        _resend(caught[0])


# -- writes confined to folders (``vkengine models``: a scene's models stay in its tree) ----

#: The folders writes are confined to (resolved), None: anywhere; set by ``confined``.
_ROOTS: contextvars.ContextVar[tuple[str, ...] | None] = contextvars.ContextVar(
    "generator_write_roots", default=None)

#: Folders opened one name at a time, never through a symbolic link (where the system has
#: O_NOFOLLOW; elsewhere the resolved path's check is the only one).
_DIR_FLAGS = (os.O_RDONLY | getattr(os, "O_DIRECTORY", 0) | getattr(os, "O_NOFOLLOW", 0)
              | getattr(os, "O_CLOEXEC", 0))


@contextlib.contextmanager
def confined(roots: tuple[str | os.PathLike[str], ...]) -> Iterator[None]:
    """Within the block, ``atomic_writer`` writes only into ``roots`` (folders, resolved
    here) and their sub-folders: the file's folder is opened from its root one name at a
    time without following a symbolic link (``O_NOFOLLOW``), and the file is created and
    renamed in that open folder (``openat``), so a folder swapped for a link after the
    path was checked is refused rather than written through. A file outside, or a link on
    the way, is ``PermissionError`` naming the caller's path."""
    token = _ROOTS.set(tuple(os.path.realpath(r) for r in roots))
    try:
        yield
    finally:
        _ROOTS.reset(token)


def _root_of(path: str, roots: tuple[str, ...]) -> str | None:
    """The deepest of ``roots`` that holds ``path`` (or is it), None if none does."""
    holding = [r for r in roots if path == r or path.startswith(r.rstrip(os.sep) + os.sep)]
    return max(holding, key=len) if holding else None


def confined_roots() -> tuple[str, ...] | None:
    """The folders ``confined`` allows (resolved), None outside such a block."""
    return _ROOTS.get()


def open_folder(folder: str | os.PathLike[str], roots: tuple[str, ...],
                make: bool = False, name: str | None = None, verb: str = "written") -> int:
    """A descriptor of ``folder`` (a resolved path) opened from the root of ``roots`` that
    holds it, one name at a time, never through a symbolic link; ``make``: the missing
    folders are made on the way (``mkdirat``), so none is ever made outside the roots.
    ``PermissionError`` (naming ``name``, default ``folder``) when ``folder`` is outside
    every root or a name on the way is a symbolic link (``verb``: what the message says
    may be done in the roots)."""
    folder = os.fspath(folder)
    shown = folder if name is None else name
    root = _root_of(folder, roots)
    if root is None:
        raise PermissionError(errno.EACCES, f"outside the folders it may be {verb} in", shown)
    fd = os.open(root, _DIR_FLAGS & ~getattr(os, "O_NOFOLLOW", 0))
    try:
        for part in os.path.relpath(folder, root).split(os.sep):
            if part in ("", os.curdir):
                continue
            if part == os.pardir:
                raise PermissionError(errno.EACCES, f"outside the folders it may be {verb} "
                                      "in", shown)
            if make:
                with contextlib.suppress(FileExistsError):
                    os.mkdir(part, 0o777, dir_fd=fd)
            try:
                child = os.open(part, _DIR_FLAGS, dir_fd=fd)
            except OSError as exc:
                if exc.errno in (errno.ELOOP, errno.ENOTDIR, errno.EMLINK):
                    raise PermissionError(errno.EACCES, f"{part!r} on its way is not a folder "
                                          f"(a symbolic link put there?): not {verb} through",
                                          shown) from None
                raise
            os.close(fd)
            fd = child
    except BaseException:
        os.close(fd)
        raise
    return fd


@contextlib.contextmanager
def _confined_writer(target: str, final: str, roots: tuple[str, ...]) -> Iterator[BinaryIO]:
    """``atomic_writer`` within ``roots``: the temporary file is made, and renamed over the
    target, in the folder opened by ``open_folder``; a target that is not a regular file
    (a FIFO, a link put in its place) is refused, never written into."""
    directory, base = os.path.split(final)
    dfd = open_folder(directory, roots, name=target)
    try:
        with _signals_raise() as caught:
            try:
                old: os.stat_result | None = os.stat(base, dir_fd=dfd, follow_symlinks=False)
            except FileNotFoundError:
                old = None
            if old is not None and not stat.S_ISREG(old.st_mode):
                raise PermissionError(errno.EACCES, "not a regular file: not replaced", target)
            tmp = os.path.basename(_temp_name(directory, base))
            fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL
                         | getattr(os, "O_NOFOLLOW", 0) | getattr(os, "O_CLOEXEC", 0),
                         0o666, dir_fd=dfd)
            try:
                if old is not None:
                    os.fchmod(fd, stat.S_IMODE(old.st_mode))
                with os.fdopen(fd, "wb") as f:
                    yield f
                os.replace(tmp, base, src_dir_fd=dfd, dst_dir_fd=dfd)
            except BaseException:
                with contextlib.suppress(OSError):
                    os.unlink(tmp, dir_fd=dfd)
                raise
    except _Signalled as sig:
        _resend(sig.signum)
    except OSError as exc:
        raise _named(exc, target, final) from None
    finally:
        os.close(dfd)
    if caught:
        _resend(caught[0])
