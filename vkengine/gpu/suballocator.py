"""GPU memory bookkeeping without Vulkan: which memory type a use takes, and the blocks and
ranges of ``allocator.Allocator`` (see its module for the whole design).

* ``memory_type_for(memory_types, type_bits, use)`` picks a memory type for one of four
  uses (``USES``): ``"device"`` (meshes, textures, render targets), ``"upload"`` (staging
  sources), ``"stream"`` (written by the host every frame) and ``"readback"`` (read by the
  host); its docstring gives each use's preference order.
* ``SubAllocator``: blocks of ``DEFAULT_BLOCK_SIZE`` (64 MiB; at most an eighth of a small
  heap), a block of its own for a request over half a block, best fit within a block, each
  range aligned to its request and kept off a ``bufferImageGranularity`` page of a
  neighbour of the other kind (linear resources, buffers, beside optimally tiled images),
  free ranges merged with their free neighbours, an empty block released (one per memory
  type is kept until ``trim()``), the live memory objects kept within a limit
  (``max_allocations``). It is handed the two functions that make and free a block.

Pure Python (no Vulkan binding): tested with tables of real drivers' memory types.
"""

from __future__ import annotations

import os
import threading
from bisect import bisect_left
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

from ..errors import DeviceError
from ..modes import MEMORY_USES, MemoryUse

# VkMemoryPropertyFlagBits, as the specification numbers them (no binding needed here).
DEVICE_LOCAL = 0x1
HOST_VISIBLE = 0x2
HOST_COHERENT = 0x4
HOST_CACHED = 0x8
LAZILY_ALLOCATED = 0x10
PROTECTED = 0x20
DEVICE_COHERENT_AMD = 0x40
DEVICE_UNCACHED_AMD = 0x80
# Types chosen only when nothing else fits (slow or special-purpose memory).
_AVOID = LAZILY_ALLOCATED | DEVICE_COHERENT_AMD | DEVICE_UNCACHED_AMD

USES = MEMORY_USES
LINEAR, OPTIMAL = "linear", "optimal"   # buffers and linear images; optimally tiled images
MiB = 1 << 20
DEFAULT_BLOCK_SIZE = 64 * MiB
MAX_ALLOCATIONS_VAR = "VKENGINE_MAX_ALLOCATIONS"

# Per use: tiers of (flags required, flags refused), the first tier with an allowed type
# wins (the lowest index in it: drivers list their preferred types first).
_TIERS: dict[MemoryUse, tuple[tuple[int, int], ...]] = {
    "device": (
        (DEVICE_LOCAL, HOST_VISIBLE | _AVOID),   # VRAM a discrete GPU's host cannot see
        (DEVICE_LOCAL, _AVOID),                  # unified memory: lavapipe, Intel, Apple
        (0, _AVOID),
        (0, 0),
    ),
    "upload": (
        (HOST_VISIBLE | HOST_COHERENT, DEVICE_LOCAL | _AVOID),   # system RAM
        (HOST_VISIBLE | HOST_COHERENT, _AVOID),                  # unified memory
        (HOST_VISIBLE, _AVOID),                                  # flushed
        (HOST_VISIBLE, 0),
    ),
    "stream": (
        (HOST_VISIBLE | HOST_COHERENT | DEVICE_LOCAL, _AVOID),   # BAR / ReBAR, unified
        (HOST_VISIBLE | HOST_COHERENT, _AVOID),
        (HOST_VISIBLE | DEVICE_LOCAL, _AVOID),                   # flushed
        (HOST_VISIBLE, _AVOID),
        (HOST_VISIBLE, 0),
    ),
    "readback": (
        (HOST_VISIBLE | HOST_CACHED | HOST_COHERENT, _AVOID),
        (HOST_VISIBLE | HOST_CACHED, _AVOID),                    # invalidated
        (HOST_VISIBLE | HOST_COHERENT, _AVOID),
        (HOST_VISIBLE, _AVOID),
        (HOST_VISIBLE, 0),
    ),
}


def memory_type_for(memory_types: Sequence[tuple[int, int]], type_bits: int,
                    use: MemoryUse) -> int:
    """The index of the memory type for a resource of ``use`` among those ``type_bits``
    allows; ``memory_types`` is ``(propertyFlags, heapIndex)`` per type
    (``Context.limits.memory_types``). Protected memory is never chosen; lazily allocated and
    AMD device-coherent/uncached memory only when nothing else is allowed. Within a step
    the lowest index wins (drivers list their preferred types first).

    ``"device"``, meshes, textures and render targets filled through a staging upload:
    1. DEVICE_LOCAL and not HOST_VISIBLE (a discrete GPU's own memory, keeping the small
    host-visible BAR free); 2. DEVICE_LOCAL (unified memory: lavapipe, integrated GPUs,
    Apple, Mali); 3. any type.

    ``"upload"``, a staging source the host writes once: 1. HOST_VISIBLE + HOST_COHERENT,
    not DEVICE_LOCAL (system memory); 2. HOST_VISIBLE + HOST_COHERENT; 3. HOST_VISIBLE
    (writes are flushed).

    ``"stream"``, uniforms and storage the host writes every frame: 1. HOST_VISIBLE +
    HOST_COHERENT + DEVICE_LOCAL (BAR or resizable BAR, unified memory); 2. HOST_VISIBLE +
    HOST_COHERENT; 3. HOST_VISIBLE + DEVICE_LOCAL; 4. HOST_VISIBLE (flushed where not
    coherent).

    ``"readback"``, what the host reads after a copy: 1. HOST_VISIBLE + HOST_CACHED +
    HOST_COHERENT; 2. HOST_VISIBLE + HOST_CACHED (invalidated before reads);
    3. HOST_VISIBLE + HOST_COHERENT; 4. HOST_VISIBLE.

    Raises ``DeviceError`` (one line) when no allowed type has what the use needs.
    """
    tiers = _TIERS.get(use)
    if tiers is None:
        raise ValueError(f"memory use {use!r} is not one of {', '.join(USES)}")
    allowed = [(i, flags) for i, (flags, _heap) in enumerate(memory_types)
               if type_bits >> i & 1 and not flags & PROTECTED]
    for need, refuse in tiers:
        for i, flags in allowed:
            if flags & need == need and not flags & refuse:
                return i
    offered = ", ".join(f"{i}: {flags:#x}" for i, flags in allowed) or "none"
    raise DeviceError(f"no memory type fits {use} memory (allowed types {type_bits:#x}: "
                      f"{offered})")


def max_allocations(device_limit: int, environ: dict[str, str] | None = None) -> int:
    """The live ``VkDeviceMemory`` objects allowed: ``device_limit``
    (``maxMemoryAllocationCount``), or ``VKENGINE_MAX_ALLOCATIONS`` where it is a smaller
    positive number (anything but digits is ignored)."""
    value = (os.environ if environ is None else environ).get(MAX_ALLOCATIONS_VAR, "").strip()
    limit = max(int(device_limit), 1)
    if value.isascii() and value.isdigit() and len(value) <= 9 and int(value) > 0:
        limit = min(limit, int(value))
    return limit


def align_up(value: int, alignment: int) -> int:
    return -(-value // alignment) * alignment if alignment > 1 else value


def atom_range(start: int, size: int, atom: int, block_size: int) -> tuple[int, int]:
    """(offset, size) of a ``VkMappedMemoryRange`` covering bytes ``start`` ..
    ``start + size`` of a block: widened to multiples of ``atom`` (nonCoherentAtomSize)
    and clamped to the block's ``block_size`` (the spec allows a range to end there)."""
    begin = start // atom * atom
    end = min(align_up(start + size, atom), block_size)
    return begin, end - begin


# -- the bookkeeping ------------------------------------------------------------------------

@dataclass(eq=False)
class Block:
    """One ``VkDeviceMemory`` of ``size`` bytes of ``memory_type``; ``segments`` cover it
    in order, each ``[offset, size, kind]``, ``kind`` None where free (free neighbours are
    always merged)."""

    memory_type: int
    size: int
    memory: Any = None          # the VkDeviceMemory (a stand-in in unit tests)
    mapped: Any = None          # char* to byte 0 of a host-visible block (mapped once)
    coherent: bool = True       # the type has HOST_COHERENT: no flush or invalidate
    own: bool = False           # one resource's (dedicated, or over half a block)
    segments: list[list[Any]] = field(default_factory=list)
    used: int = 0               # bytes of live allocations
    count: int = 0              # live allocations

    def __post_init__(self) -> None:
        if not self.segments:
            self.segments = [[0, self.size, None]]

    def find(self, size: int, alignment: int, kind: str,
             granularity: int) -> tuple[int, int] | None:
        """(segment index, offset) of the smallest free segment that holds ``size`` bytes
        at ``alignment``, kept off a granularity page of a neighbour of another kind."""
        best: tuple[int, int, int] | None = None
        segs = self.segments
        for i, (off, free, what) in enumerate(segs):
            if what is not None or free < size:
                continue
            start = align_up(off, alignment)
            if granularity > 1 and i > 0:
                p_off, p_size, p_kind = segs[i - 1]
                if p_kind != kind and (p_off + p_size - 1) // granularity == start // granularity:
                    start = align_up(start, granularity)
            end = start + size
            if end > off + free:
                continue
            if granularity > 1 and i + 1 < len(segs):
                n_off, _n_size, n_kind = segs[i + 1]
                if n_kind != kind and (end - 1) // granularity == n_off // granularity:
                    continue
            if best is None or free < best[2]:
                best = (i, start, free)
        return None if best is None else (best[0], best[1])

    def take(self, index: int, start: int, size: int, kind: str) -> None:
        """Use ``size`` bytes at ``start`` of free segment ``index`` (from ``find``)."""
        off, free, _ = self.segments[index]
        parts = []
        if start > off:
            parts.append([off, start - off, None])
        parts.append([start, size, kind])
        if off + free > start + size:
            parts.append([start + size, off + free - start - size, None])
        self.segments[index:index + 1] = parts
        self.used += size
        self.count += 1

    def release(self, offset: int) -> None:
        """Free the allocation at ``offset``, merged with its free neighbours."""
        segs = self.segments
        i = bisect_left(segs, offset, key=lambda s: s[0])
        if i == len(segs) or segs[i][0] != offset or segs[i][2] is None:
            raise ValueError(f"no allocation at offset {offset} of this block")
        self.used -= segs[i][1]
        self.count -= 1
        segs[i][2] = None
        if i + 1 < len(segs) and segs[i + 1][2] is None:
            segs[i][1] += segs.pop(i + 1)[1]
        if i > 0 and segs[i - 1][2] is None:
            segs[i - 1][1] += segs.pop(i)[1]

    def largest_free(self) -> int:
        return max((s[1] for s in self.segments if s[2] is None), default=0)


@dataclass(eq=False)
class Allocation:
    """``size`` bytes at ``offset`` of ``block``: what a buffer or image binds to."""

    block: Block = field(repr=False)
    offset: int
    size: int
    kind: str = LINEAR

    @property
    def memory(self) -> Any:
        return self.block.memory

    @property
    def coherent(self) -> bool:
        return self.block.coherent


@dataclass
class AllocatorStats:
    """What ``--stats`` prints of an allocator (renderer.Stats has it as lines)."""

    blocks: dict[int, int]      # memory type -> blocks (each one VkDeviceMemory)
    memory_objects: int         # live VkDeviceMemory: blocks, dedicated and imported
    bytes_in_use: int
    largest_free: int           # the largest free range of any block


# Makes a block's memory: (memory type, size, dedicated resource or None) -> (memory,
# mapped pointer or None). Frees it: (block) -> None.
NewMemory = Callable[[int, int, Any], tuple[Any, Any]]
FreeMemory = Callable[[Block], None]


class SubAllocator:
    """Blocks per memory type and the ranges in them (no Vulkan call of its own).

    ``memory_types``: ``(propertyFlags, heapIndex)`` per type; ``heap_sizes``: bytes per
    heap; ``granularity``: ``bufferImageGranularity``; ``max_objects``: the live memory
    objects allowed (``max_allocations``); ``new_memory`` and ``free_memory`` make and
    free a block's memory. Thread-safe (meshes are uploaded from worker threads too).
    """

    def __init__(self, memory_types: Sequence[tuple[int, int]], heap_sizes: Sequence[int],
                 new_memory: NewMemory, free_memory: FreeMemory, granularity: int = 1,
                 max_objects: int = 4096, block_size: int = DEFAULT_BLOCK_SIZE,
                 keep_empty: bool = True) -> None:
        self.memory_types = list(memory_types)
        self.heap_sizes = list(heap_sizes)
        self.new_memory, self.free_memory = new_memory, free_memory
        self.granularity = max(int(granularity), 1)
        self.max_objects = max(int(max_objects), 1)
        self.block_size = block_size
        self.keep_empty = keep_empty
        self.blocks: dict[int, list[Block]] = {}   # shared blocks per memory type
        self.own: set[Block] = set()                # blocks of one resource
        self.objects = 0                            # live VkDeviceMemory objects
        self._lock = threading.RLock()

    # -- sizes ----------------------------------------------------------------------------

    def heap_size(self, memory_type: int) -> int:
        heap = self.memory_types[memory_type][1]
        return int(self.heap_sizes[heap]) if heap < len(self.heap_sizes) else 0

    def base_block_size(self, memory_type: int) -> int:
        """``block_size``, or an eighth of a smaller heap (at least 1 MiB)."""
        size, heap = self.block_size, self.heap_size(memory_type)
        while heap and size > heap // 8 and size > MiB:
            size //= 2
        return size

    def _new_block_size(self, memory_type: int, need: int) -> int:
        """Past half the object limit each new block doubles (capped by the heap)."""
        size = self.base_block_size(memory_type)
        over = self.objects - self.max_objects // 2
        if over >= 0:
            size <<= min(over + 1, 16)
        heap = self.heap_size(memory_type)
        if heap:
            size = min(size, heap)
        return max(size, align_up(need, self.base_block_size(memory_type)))

    # -- allocation -----------------------------------------------------------------------

    def allocate(self, size: int, alignment: int, memory_type: int, kind: str = LINEAR,
                 dedicated: Any = None, requires_dedicated: bool = False) -> Allocation:
        """``size`` bytes at ``alignment`` in ``memory_type`` for a resource of ``kind``.
        ``dedicated`` (the resource, when its driver prefers memory of its own) gets a
        block of its own while under half the object limit, always when
        ``requires_dedicated``; so does a request over half a block."""
        size, alignment = max(int(size), 1), max(int(alignment), 1)
        with self._lock:
            under_half = self.objects < self.max_objects // 2
            if requires_dedicated or (under_half and (
                    dedicated is not None or size > self.base_block_size(memory_type) // 2)):
                return self._own_block(size, memory_type, kind, dedicated)
            for block in self.blocks.get(memory_type, []):
                spot = block.find(size, alignment, kind, self.granularity)
                if spot is not None:
                    block.take(spot[0], spot[1], size, kind)
                    return Allocation(block, spot[1], size, kind)
            block = self._add_block(memory_type, self._new_block_size(memory_type, size),
                                    None, size)
            self.blocks.setdefault(memory_type, []).append(block)
            block.take(0, 0, size, kind)
            return Allocation(block, 0, size, kind)

    def _own_block(self, size: int, memory_type: int, kind: str, dedicated: Any) -> Allocation:
        block = self._add_block(memory_type, size, dedicated, size)
        block.own = True
        self.own.add(block)
        block.take(0, 0, size, kind)
        return Allocation(block, 0, size, kind)

    def _add_block(self, memory_type: int, size: int, dedicated: Any, need: int) -> Block:
        """A new block's memory, within the object limit (empty kept blocks are released
        first when at it)."""
        self._make_room(f" and none has {need} bytes free in memory type {memory_type}")
        memory, mapped = self.new_memory(memory_type, size, dedicated)
        self.objects += 1
        flags = self.memory_types[memory_type][0]
        return Block(memory_type, size, memory, mapped, bool(flags & HOST_COHERENT))

    def free(self, allocation: Allocation) -> None:
        """Give ``allocation`` back; an empty block is released, except one kept per
        memory type (the shared blocks') for the next request."""
        with self._lock:
            block = allocation.block
            block.release(allocation.offset)
            if block.count:
                return
            if block.own:
                self.own.discard(block)
                self._release(block)
                return
            blocks = self.blocks.get(block.memory_type, [])
            empty = [b for b in blocks if not b.count]
            if not self.keep_empty or len(empty) > 1:
                blocks.remove(block)
                self._release(block)

    def _release(self, block: Block) -> None:
        try:
            self.free_memory(block)
        finally:
            self.objects -= 1

    def trim(self) -> None:
        """Release every empty block."""
        with self._lock:
            for blocks in self.blocks.values():
                for block in [b for b in blocks if not b.count]:
                    blocks.remove(block)
                    self._release(block)

    # -- memory of its own, outside blocks (imported) ---------------------------------------

    def reserve_object(self, what: str) -> None:
        """Count one more live memory object (``what`` names it in the error at the
        limit)."""
        with self._lock:
            self._make_room(f": cannot allocate {what}")
            self.objects += 1

    def _make_room(self, why: str) -> None:
        """At the object limit, release the empty blocks kept; a one-line ``DeviceError``
        (ending in ``why``) where that frees none."""
        if self.objects >= self.max_objects:
            self.trim()
        if self.objects >= self.max_objects:
            raise DeviceError(f"GPU memory: all {self.max_objects} memory objects allowed "
                              f"are in use (maxMemoryAllocationCount or "
                              f"{MAX_ALLOCATIONS_VAR}){why}")

    def release_object(self) -> None:
        with self._lock:
            self.objects -= 1

    # -- the end ----------------------------------------------------------------------------

    def release_all(self) -> None:
        """Release every block, empty or not (the device is about to go)."""
        with self._lock:
            blocks = [b for bs in self.blocks.values() for b in bs] + list(self.own)
            self.blocks, self.own = {}, set()
            first: BaseException | None = None
            for block in blocks:
                try:
                    self._release(block)
                except BaseException as exc:   # re-raised once all are released
                    first = first or exc
            if first is not None:
                raise first

    def stats(self) -> AllocatorStats:
        with self._lock:
            every = [b for bs in self.blocks.values() for b in bs] + list(self.own)
            per_type: dict[int, int] = {}
            for b in every:
                per_type[b.memory_type] = per_type.get(b.memory_type, 0) + 1
            return AllocatorStats(per_type, self.objects, sum(b.used for b in every),
                                  max((b.largest_free() for b in every), default=0))


__all__ = ["DEFAULT_BLOCK_SIZE", "DEVICE_COHERENT_AMD", "DEVICE_LOCAL", "DEVICE_UNCACHED_AMD",
           "HOST_CACHED", "HOST_COHERENT", "HOST_VISIBLE", "LAZILY_ALLOCATED", "LINEAR",
           "MAX_ALLOCATIONS_VAR", "OPTIMAL", "PROTECTED", "USES", "Allocation", "AllocatorStats",
           "Block", "FreeMemory", "MiB", "NewMemory", "SubAllocator", "align_up", "atom_range",
           "max_allocations", "memory_type_for"]
