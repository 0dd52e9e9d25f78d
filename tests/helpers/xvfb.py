"""A private Xvfb server, for the window tests and the windowed benchmarks."""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import time
from collections.abc import Iterator


class XvfbError(RuntimeError):
    pass


def start_xvfb(screen: str = "2048x1536x24", timeout: float = 20.0,
               extra: tuple[str, ...] = ()) -> tuple[subprocess.Popen, str]:
    """Start Xvfb on a free display (the server picks it: -displayfd); ``extra``: more
    arguments (``("-extension", "MIT-SHM")`` leaves that extension out).

    Returns (process, DISPLAY string such as ":5"); stop it with ``stop_xvfb``.

    ``-noreset``: by default the server resets when its last client disconnects, and a
    client that connects during the reset is refused (``glfw.init()`` false). Under load
    this happened to 443 of 1,500 init/terminate pairs in a row here, none with
    ``-noreset``; in the suite it was a window test that opened a second window right
    after closing the first.
    """
    exe = shutil.which("Xvfb")
    if exe is None:
        raise XvfbError("Xvfb is not installed (Debian package 'xvfb'); run 'make test'")
    read_fd, write_fd = os.pipe()
    proc = subprocess.Popen([exe, "-displayfd", str(write_fd), "-screen", "0", screen,
                             "-nolisten", "tcp", "-noreset", *extra], pass_fds=(write_fd,),
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    os.close(write_fd)
    number = b""
    deadline = time.monotonic() + timeout
    with os.fdopen(read_fd, "rb") as pipe:
        while not number.endswith(b"\n") and time.monotonic() < deadline:
            chunk = pipe.read(1)
            if not chunk:
                break
            number += chunk
    if not number.strip():
        stop_xvfb(proc)
        raise XvfbError("Xvfb did not start")
    return proc, f":{int(number)}"


def stop_xvfb(proc: subprocess.Popen) -> None:
    """Stop the server by its PID (SIGTERM, then SIGKILL after 10 s)."""
    if proc.poll() is not None:
        return
    proc.send_signal(signal.SIGTERM)
    try:
        proc.wait(timeout=10)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.wait()


def xvfb_fixture(screen: str = "2048x1536x24") -> Iterator[str]:
    """The body of a fixture that yields a private Xvfb's ``DISPLAY``: the test fails (one
    line) when Xvfb cannot start, and the server is stopped afterwards."""
    import pytest

    try:
        proc, display = start_xvfb(screen=screen)
    except XvfbError as exc:
        pytest.fail(str(exc))
    try:
        yield display
    finally:
        stop_xvfb(proc)
