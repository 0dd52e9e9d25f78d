"""Counting GPU objects where they are made: a ``Tally`` per owner.

The gpu layer's creation functions (``memory.create_buffer`` and ``upload_buffer``,
``image.create_image`` and ``create_texture``, ``descriptors.allocate_sets``) report what
they made to the ``Tally`` they are given, or to their context's (``Context.tally``); a
buffer or image reports its own destruction to the tally it was counted in. So a count is
never a formula beside the code that creates: it is what that code did. An owner's tally
can have a parent (a renderer's: its context's), which sees every report too, so the
context's tally counts everything alive on its device.

Buffers, their bytes and images are counted while alive; descriptor sets as allocated
(they go with their pool, which the owner destroys).
"""

from __future__ import annotations

import threading


class Tally:
    """Live buffers (and their bytes), live images, allocated descriptor sets."""

    def __init__(self, parent: Tally | None = None) -> None:
        self.parent = parent
        self.buffers = 0
        self.buffer_bytes = 0
        self.images = 0
        self.descriptor_sets = 0
        # Meshes are uploaded, and levels of detail built, off the main thread too.
        self._lock = threading.Lock()

    def add(self, buffers: int = 0, buffer_bytes: int = 0, images: int = 0,
            descriptor_sets: int = 0) -> None:
        """Count objects made (positive) or destroyed (negative), here and in the parents."""
        tally: Tally | None = self
        while tally is not None:
            with tally._lock:
                tally.buffers += buffers
                tally.buffer_bytes += buffer_bytes
                tally.images += images
                tally.descriptor_sets += descriptor_sets
            tally = tally.parent

    def __repr__(self) -> str:
        return (f"Tally(buffers={self.buffers}, buffer_bytes={self.buffer_bytes}, "
                f"images={self.images}, descriptor_sets={self.descriptor_sets})")


__all__ = ["Tally"]
