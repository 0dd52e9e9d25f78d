"""Ctrl-C, held back while Vulkan objects are made or destroyed.

Python raises ``KeyboardInterrupt`` at whatever bytecode the main thread runs when SIGINT
arrives. Between ``vkCreateImage`` and the line that hands the image to its deletion
queue, or half-way through a tear-down that waits for the GPU before it frees what the GPU
uses, that would leak an object or free one still in use (a validation error, then a
segmentation fault when lavapipe runs a freed command buffer). So the engine's critical
sections run ``with uninterrupted():``: a SIGINT that arrives meanwhile is remembered and
handed to the handler that was there (Python's own raises ``KeyboardInterrupt``) when the
outermost section ends, where the owner's ``try``/``finally`` cleans up.

Only the main thread receives Python's signal handlers, and only it may change them: in
other threads, and where SIGINT is ignored or left to the system (``SIG_IGN``,
``SIG_DFL``), the block runs as it is. ``active()`` says whether a section is open (tests
that raise ``KeyboardInterrupt`` by hand raise it only where a real signal could land).
"""

from __future__ import annotations

import signal
import threading
from collections.abc import Callable
from types import FrameType

_depth = 0   # open sections of the main thread (only the main thread changes it)


def active() -> bool:
    """Whether the main thread is inside ``uninterrupted()``."""
    return _depth > 0


class uninterrupted:   # lower case: used as ``with uninterrupted():``
    """Hold back SIGINT for the block (nested blocks: until the outermost one ends)."""

    __slots__ = ("_old", "_own", "_pending")
    _old: Callable[[int, FrameType | None], object]
    _own: bool
    _pending: list[FrameType | None]

    def __enter__(self) -> None:
        global _depth
        self._own = False
        if threading.current_thread() is not threading.main_thread():
            return
        if _depth:   # nested: the outermost section hands the signal on
            _depth += 1
            return
        old = signal.getsignal(signal.SIGINT)
        if not callable(old):   # ignored, the system's default, or not set from Python
            return
        self._old, self._pending, self._own = old, [], True
        _depth = 1
        signal.signal(signal.SIGINT, self._hold)

    def _hold(self, _signum: int, frame: FrameType | None) -> None:
        self._pending.append(frame)

    def __exit__(self, *exc: object) -> None:
        global _depth
        if not self._own:
            if _depth and threading.current_thread() is threading.main_thread():
                _depth -= 1
            return
        signal.signal(signal.SIGINT, self._old)
        _depth = 0
        if self._pending:
            self._old(signal.SIGINT, self._pending[0])   # Python's raises KeyboardInterrupt


__all__ = ["active", "uninterrupted"]
