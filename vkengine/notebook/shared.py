"""One Vulkan context for the kernel: the ``Renderer`` every view and ``show`` use unless
given their own, and the views still open, all closed when the kernel exits."""

from __future__ import annotations

import atexit
import weakref
from typing import Protocol

from ..api import Renderer


class Closable(Protocol):
    def close(self) -> None: ...


_open: weakref.WeakSet[Closable] = weakref.WeakSet()
_shared: list[Renderer] = []


def shared_renderer() -> Renderer:
    """The kernel's Renderer (its context and model caches), made on first use and closed
    when the kernel exits."""
    if not _shared:
        _shared.append(Renderer())
        atexit.register(close_all)
    return _shared[0]


def opened(view: Closable) -> None:
    _open.add(view)


def closed(view: Closable) -> None:
    _open.discard(view)


def open_views() -> int:
    """How many views are open (not yet closed)."""
    return len(_open)


def close_all() -> None:
    """Close every open view, then the shared Renderer (at the kernel's exit)."""
    for view in list(_open):
        view.close()
    while _shared:
        _shared.pop().close()


__all__ = ["close_all", "closed", "open_views", "opened", "shared_renderer"]
