"""One idiom for lifetimes: a deletion queue per owner.

Every owner of GPU objects (a renderer, a frame loop, a window) keeps one ``DeletionQueue``
and pushes each object's destroy call right after creating it. ``flush`` runs the calls in
reverse order of their pushes (children before the parents they were made from) and empties
the queue, so a second flush does nothing. Building inside ``guard()`` flushes the queue when
construction fails half-way: whatever was made before the error is destroyed, and the
validation layer (which reports leaked objects at ``vkDestroyDevice``) stays silent.

    queue = DeletionQueue()
    with queue.guard():
        pool = queue.adopt(CommandPool.create(ctx, family))
        fence = queue.adopt(Fence.create(ctx))
    ...
    queue.flush()   # fence, then pool

Wrapped handles (``CommandPool``, ``Fence``...) derive from ``handles.DeviceHandle``, whose
``destroy`` frees them once.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import Protocol, TypeVar

from ..interrupts import uninterrupted


class Destroyable(Protocol):
    def destroy(self) -> None: ...


D = TypeVar("D", bound=Destroyable)


class DeletionQueue:
    """Destroy callables, run last-pushed first by ``flush`` (idempotent).

    Also a context manager: ``with DeletionQueue() as q:`` flushes on leaving the block.
    """

    def __init__(self) -> None:
        self._calls: list[Callable[[], object]] = []

    def push(self, destroy: Callable[[], object]) -> None:
        """Run ``destroy()`` at the next flush, before everything pushed earlier."""
        self._calls.append(destroy)

    def adopt(self, obj: D) -> D:
        """Push ``obj.destroy`` and return ``obj`` (for ``x = q.adopt(create(...))``)."""
        self._calls.append(obj.destroy)
        return obj

    def flush(self) -> None:
        """Run every pushed call in reverse order and forget them.

        A call that raises does not stop the others (a failed destroy must not leak the
        rest); the first exception is raised once all have run. A Ctrl-C meanwhile is
        raised after the last (``interrupts.uninterrupted``).
        """
        first: BaseException | None = None
        with uninterrupted():
            while self._calls:
                call = self._calls.pop()
                try:
                    call()
                except BaseException as exc:  # re-raised below, after the rest are destroyed
                    first = first or exc
        if first is not None:
            raise first

    @contextmanager
    def guard(self) -> Iterator[DeletionQueue]:
        """Flush if the block raises (construction failed half-way), then re-raise."""
        try:
            yield self
        except BaseException as exc:
            try:
                self.flush()
            except BaseException as cleanup:   # the first error is the one to report
                exc.add_note(f"while destroying what was built: {cleanup!r}")
            raise

    def __len__(self) -> int:
        return len(self._calls)

    def __enter__(self) -> DeletionQueue:
        return self

    def __exit__(self, *exc: object) -> None:
        self.flush()


__all__ = ["DeletionQueue", "Destroyable"]
