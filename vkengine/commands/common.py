"""What every command of ``vkengine`` shares: the one-line usage-error parser, the
argument types, the exit status that reports validation messages, and the progress bar.

A usage error is one line on stderr and exit 2 (``Parser``); a value is quoted cut short
(``generator.errors.quote``: a 1 MB argument stays one short line), imported where a
message needs it: the generator package imports numpy, which ``--help`` does without.
"""

from __future__ import annotations

import argparse
import math
import sys
from collections.abc import Callable, Iterable, Iterator
from pathlib import Path
from typing import NoReturn

from ..errors import EngineError, printable
from ..frame_rate import check_fps

#: The still-image formats of ``-o`` (``io.check_output`` decides by the extension).
IMAGE_EXTENSIONS = ".png .jpg .bmp .tif .webp .gif"

# --frames above this is a typo, not a request (a million frames is 9 hours at 30 fps).
MAX_FRAMES = 1_000_000
#: The longest a GIF frame can be shown: its delay is 16 bits of 1/100 s.
MAX_GIF_FRAME_TIME = 655.35


def progress(items: Iterable, total: int, label: str = "") -> Iterator:
    """``items`` unchanged, with a progress bar on stderr when stderr is a terminal."""
    show = sys.stderr.isatty()
    for k, item in enumerate(items):
        yield item
        if show:
            done = (k + 1) * 30 // max(total, 1)
            print(f"\r[{'#' * done}{'.' * (30 - done)}] {k + 1}/{total} {label}", end="",
                  file=sys.stderr, flush=True)
    if show:
        print(file=sys.stderr)


def check_frame_rate(fps: float, output: str | Path | None = None, what: str = "--fps"
                     ) -> float:
    """The one check of a frame rate for every command that renders frames (``vkengine``,
    ``vkengine demo``): ``check_fps``, and for an animated GIF ``output`` a frame time
    its 16-bit delay holds (at most ``MAX_GIF_FRAME_TIME`` s). One-line ``EngineError``."""
    fps = check_fps(fps, what)
    if output is not None and Path(output).suffix.lower() == ".gif" \
            and 1.0 / fps > MAX_GIF_FRAME_TIME:
        raise EngineError(f"{what} {fps:g}: a GIF shows a frame at most "
                          f"{MAX_GIF_FRAME_TIME:g} s ({what} at least "
                          f"{1 / MAX_GIF_FRAME_TIME:.6g}); {output} would need "
                          f"{1 / fps:g} s")
    return fps


class Parser(argparse.ArgumentParser):
    """Usage errors are one line on stderr and exit 2 (argparse prints its whole usage)."""

    def error(self, message: str) -> NoReturn:
        message = " ".join(message.split())   # one line, whatever the user typed
        if len(message) > 300:
            message = message[:300] + "..."
        print(f"{self.prog}: error: {message} (see '{self.prog} --help')", file=sys.stderr)
        sys.exit(2)


def window_size(text: str) -> tuple[int, int]:
    """``WxH`` as two integers >= 1; the device's limits are checked once it is open
    (``Context.check_target_size``), the same check as for the scene's <window>."""
    from generator.errors import quote

    parts = text.lower().split("x")
    try:
        w, h = (int(v) for v in parts)
    except ValueError:
        raise argparse.ArgumentTypeError(f"wants WIDTHxHEIGHT, got {quote(text, 40)}") from None
    if w < 1 or h < 1:
        raise argparse.ArgumentTypeError(f"each side must be at least 1, got {quote(text, 40)}")
    return w, h


def finite_number(text: str) -> float:
    from generator.errors import quote

    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {quote(text, 40)}") from None
    if not math.isfinite(v):
        raise argparse.ArgumentTypeError(f"not a finite number: {quote(text, 40)}")
    return v


def nonneg_float(text: str) -> float:
    from generator.errors import quote

    v = finite_number(text)
    if v < 0:
        raise argparse.ArgumentTypeError(f"must be 0 or more: {quote(text, 40)}")
    return v


def positive_float(text: str) -> float:
    from generator.errors import quote

    v = finite_number(text)
    if v <= 0:
        raise argparse.ArgumentTypeError(f"must be more than 0: {quote(text, 40)}")
    return v


def frame_rate(text: str) -> float:
    """A frame rate: more than 0, and its frame time 1/F finite and sane (``check_fps``:
    ``--fps 5e-324`` would make it infinite)."""
    v = positive_float(text)
    try:
        return check_fps(v, "--fps")
    except EngineError as exc:
        raise argparse.ArgumentTypeError(str(exc).removeprefix(f"--fps {v:g}: ")) from None


def positive_int(text: str) -> int:
    from generator.errors import quote

    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not an integer: {quote(text, 40)}") from None
    if v < 1:
        raise argparse.ArgumentTypeError(f"must be at least 1: {quote(text, 40)}")
    return v


def frame_count(text: str) -> int:
    from generator.errors import quote

    v = positive_int(text)
    if v > MAX_FRAMES:
        raise argparse.ArgumentTypeError(f"at most {MAX_FRAMES}: {quote(text, 40)}")
    return v


def guarded(prog: str, body: Callable[[], int], *, status: int = 1,
            memory: str | None = None, vulkan: str | None = None) -> int:
    """``body()``'s exit status, with every command's one-line errors: an ``EngineError`` is
    ``prog: message`` and ``status``; Ctrl-C is ``prog: interrupted`` and 130; with
    ``memory``, a ``MemoryError`` is ``prog: memory`` and ``status``; with ``vulkan``, a
    Vulkan error of the binding is ``prog: Vulkan error NAME (vulkan)`` and ``status``."""
    from ..errors import is_vulkan_error

    try:
        return body()
    except EngineError as exc:
        print(printable(f"{prog}: {exc}"), file=sys.stderr)
    except KeyboardInterrupt:
        print(f"{prog}: interrupted", file=sys.stderr)
        return 130
    except MemoryError:
        if memory is None:
            raise
        print(f"{prog}: {memory}", file=sys.stderr)
    except Exception as exc:
        if vulkan is None or not is_vulkan_error(exc):
            raise
        print(f"{prog}: Vulkan error {type(exc).__name__} ({vulkan})", file=sys.stderr)
    return status


def validation_exit(code: int) -> int:
    """Exit 3 when the validation layer reported anything (tests rely on it)."""
    mod = sys.modules.get("vkengine.gpu.instance")
    if mod is not None and mod.validation_log.messages and code == 0:
        print(f"vkengine: the validation layer reported {len(mod.validation_log.messages)} "
              "message(s)", file=sys.stderr)
        return 3
    return code
