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
from collections.abc import Iterator
from contextlib import contextmanager
from types import FrameType

_depth = 0   # open sections of the main thread (only the main thread changes it)


def active() -> bool:
    """Whether the main thread is inside ``uninterrupted()``."""
    return _depth > 0


@contextmanager
def uninterrupted() -> Iterator[None]:
    """Hold back SIGINT for the block (nested blocks: until the outermost one ends)."""
    global _depth
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    if _depth:   # nested: the outermost section hands the signal on
        _depth += 1
        try:
            yield
        finally:
            _depth -= 1
        return
    old = signal.getsignal(signal.SIGINT)
    if not callable(old):
        yield
        return
    pending: list[FrameType | None] = []
    _depth = 1
    try:
        signal.signal(signal.SIGINT, lambda _signum, frame: pending.append(frame))
        yield
    finally:
        signal.signal(signal.SIGINT, old)
        _depth = 0
        if pending:
            old(signal.SIGINT, pending[0])   # Python's default raises KeyboardInterrupt


__all__ = ["active", "uninterrupted"]
