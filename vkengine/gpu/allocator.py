"""GPU memory: a few large ``VkDeviceMemory`` blocks per memory type, sub-allocated.

Drivers cap the number of live ``VkDeviceMemory`` objects (``maxMemoryAllocationCount``,
4096 on many Windows drivers) and each allocation costs time and a page-sized minimum, so
buffers and images do not get memory of their own: ``Allocator`` (one per device,
``Context.allocator``) hands out ranges of large blocks, and a resource holds an
``Allocation`` (its block and offset) that it binds to and gives back when destroyed.

The parts (the first two in suballocator.py, pure Python):

* ``memory_type_for(memory_types, type_bits, use)`` picks a memory type for one of four
  uses (``USES``): ``"device"`` (meshes, textures, render targets), ``"upload"`` (staging
  sources), ``"stream"`` (written by the host every frame) and ``"readback"`` (read by the
  host); its docstring gives each use's preference order.
* ``SubAllocator`` is the bookkeeping, pure Python with no Vulkan call (it is handed the
  two functions that make and free a block): blocks of ``DEFAULT_BLOCK_SIZE`` (64 MiB; at
  most an eighth of a small heap), a block of its own for a request over half a block,
  best fit within a block, each range aligned to its request and kept off a
  ``bufferImageGranularity`` page of a neighbour of the other kind (linear resources,
  buffers, beside optimally tiled images), free ranges merged with their free neighbours,
  and an empty block released (one per memory type is kept for the next request until
  ``trim()``, which a renderer calls when it is destroyed).
* ``Allocator`` backs it with Vulkan: it reads each resource's requirements through
  ``vkGet*MemoryRequirements2`` (Vulkan 1.1, the instance asks for 1.2) and gives a
  resource whose driver prefers or requires it a dedicated ``VkDeviceMemory``
  (``VkMemoryDedicatedAllocateInfo``); blocks of host-visible types are mapped once, for
  good; on types without ``HOST_COHERENT`` it flushes host writes and invalidates before
  host reads, ranges rounded to ``nonCoherentAtomSize`` and clamped to the block.

The live ``VkDeviceMemory`` objects (blocks, dedicated and imported memory) are counted and
kept within ``maxMemoryAllocationCount``, or within ``VKENGINE_MAX_ALLOCATIONS``
(``MAX_ALLOCATIONS_VAR``) where that is set lower (a test knob): past half the limit no
request gets memory of its own unless the driver requires it, and each new block is twice
the one before, so a scene stays under the limit; a request that cannot be placed at the
limit is a one-line ``DeviceError``. ``stats()`` (``--stats``) gives the blocks per memory
type, the live objects, the bytes in use and the largest free range.

This module imports the Vulkan binding only when an ``Allocator`` is made, so it and
suballocator.py load (and are tested) without a Vulkan loader.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

from ..errors import DeviceError
from ..modes import MemoryUse
from .suballocator import (
    HOST_VISIBLE,
    LINEAR,
    OPTIMAL,
    Allocation,
    AllocatorStats,
    Block,
    SubAllocator,
    atom_range,
    max_allocations,
    memory_type_for,
)

# -- on a device ------------------------------------------------------------------------------

@dataclass(frozen=True)
class Requirements:
    """A resource's memory requirements, with the driver's wish for memory of its own."""

    size: int
    alignment: int
    type_bits: int
    prefers_dedicated: bool = False
    requires_dedicated: bool = False


@dataclass(frozen=True)
class FileLimit:
    """A driver that keeps device memory in a file (Mesa 24 and later's lavapipe: one
    memfd grown by ``ftruncate``) under a file size limit (``ulimit -f``): past ``size``
    bytes the ftruncate fails and the first write to the memory beyond it kills the
    process with SIGBUS, printing nothing. ``check`` refuses such an allocation instead,
    in one line; ``driver`` names the driver in it."""

    size: int
    driver: str

    def check(self, total: int) -> None:
        if total > self.size:
            raise DeviceError(
                f"the file size limit (ulimit -f) of {self.size // 1024:,} KiB is below the "
                f"{-(-total // 1024):,} KiB of GPU memory this needs: {self.driver} keeps "
                "GPU memory in a file; raise the limit (ulimit -f unlimited)")


class Allocator:
    """The device's memory (``Context.allocator``): ``SubAllocator`` over Vulkan.

    ``memory_types``/``memory_heaps``: ``(propertyFlags, heapIndex)`` per type and bytes
    per heap; ``granularity``, ``atom`` and ``max_count``: ``bufferImageGranularity``,
    ``nonCoherentAtomSize`` and ``maxMemoryAllocationCount``; ``dedicated``: whether the
    ``*MemoryRequirements2`` queries are there (Vulkan 1.1).
    """

    def __init__(self, device: Any, memory_types: Sequence[tuple[int, int]],
                 memory_heaps: Sequence[int], granularity: int = 1, atom: int = 1,
                 max_count: int = 4096, dedicated: bool = True,
                 file_limit: FileLimit | None = None) -> None:
        from .vk import ffi, lib, vk  # here: the pure parts above load without a loader

        self._vk, self._ffi, self._lib = vk, ffi, lib
        self.device = device
        self.memory_types = list(memory_types)
        self.atom = max(int(atom), 1)
        self.dedicated = dedicated
        self.file_limit = file_limit
        self.file_bytes = 0   # bytes of live blocks (what a memory-file driver holds)
        if file_limit is not None:   # blocks of at most an eighth of what the file may hold
            memory_heaps = [min(int(h), file_limit.size) for h in memory_heaps]
        self.sub = SubAllocator(self.memory_types, memory_heaps, self._new_memory,
                                self._free_memory, granularity, max_allocations(max_count))
        self._keep: dict[int, Any] = {}   # block id -> the binding's mapping buffer

    @property
    def max_objects(self) -> int:
        return self.sub.max_objects

    # -- requirements ---------------------------------------------------------------------

    def buffer_requirements(self, buffer: Any) -> Requirements:
        return self._requirements(buffer, image=False)

    def image_requirements(self, image: Any) -> Requirements:
        return self._requirements(image, image=True)

    def _requirements(self, handle: Any, *, image: bool) -> Requirements:
        vk, lib = self._vk, self._lib
        if not self.dedicated:
            get = vk.vkGetImageMemoryRequirements if image else vk.vkGetBufferMemoryRequirements
            r = get(self.device, handle)
            return Requirements(int(r.size), int(r.alignment), int(r.memoryTypeBits))
        info = (vk.VkImageMemoryRequirementsInfo2(image=handle) if image
                else vk.VkBufferMemoryRequirementsInfo2(buffer=handle))
        req, ded = self._requirements2()
        query = (lib.vkGetImageMemoryRequirements2 if image
                 else lib.vkGetBufferMemoryRequirements2)
        query(self.device, self._ffi.addressof(info), req)
        return self._read(req, ded)

    def _requirements2(self) -> tuple[Any, Any]:
        # Raw structs: the binding's wrappers leave an output struct's sType unset.
        vk, ffi = self._vk, self._ffi
        ded = ffi.new("VkMemoryDedicatedRequirements*")
        ded.sType = vk.VK_STRUCTURE_TYPE_MEMORY_DEDICATED_REQUIREMENTS
        req = ffi.new("VkMemoryRequirements2*")
        req.sType = vk.VK_STRUCTURE_TYPE_MEMORY_REQUIREMENTS_2
        req.pNext = ded
        return req, ded

    @staticmethod
    def _read(req: Any, ded: Any) -> Requirements:
        r = req.memoryRequirements
        return Requirements(int(r.size), int(r.alignment), int(r.memoryTypeBits),
                            bool(ded.prefersDedicatedAllocation),
                            bool(ded.requiresDedicatedAllocation))

    # -- allocation -----------------------------------------------------------------------

    def allocate(self, req: Requirements, use: MemoryUse, kind: str = LINEAR,
                 resource: tuple[str, Any] | None = None) -> Allocation:
        """Memory for ``req`` (``buffer_requirements``/``image_requirements``) of ``use``;
        ``resource`` (``("buffer", handle)`` or ``("image", handle)``) gets dedicated
        memory where its driver prefers or requires it. The caller binds it."""
        index = memory_type_for(self.memory_types, req.type_bits, use)
        wants = req.prefers_dedicated or req.requires_dedicated
        return self.sub.allocate(req.size, req.alignment, index, kind,
                                 dedicated=resource if wants and resource else None,
                                 requires_dedicated=req.requires_dedicated)

    def allocate_buffer(self, buffer: Any, use: MemoryUse) -> Allocation:
        return self.allocate(self.buffer_requirements(buffer), use, LINEAR, ("buffer", buffer))

    def allocate_image(self, image: Any, use: MemoryUse = "device",
                       kind: str = OPTIMAL) -> Allocation:
        return self.allocate(self.image_requirements(image), use, kind, ("image", image))

    def free(self, allocation: Allocation | None) -> None:
        if allocation is not None:
            self.sub.free(allocation)

    def trim(self) -> None:
        """Release the empty blocks kept for reuse."""
        self.sub.trim()

    def _new_memory(self, memory_type: int, size: int, dedicated: Any) -> tuple[Any, Any]:
        vk, ffi = self._vk, self._ffi
        next_info = None
        if dedicated is not None:
            what, handle = dedicated
            next_info = (vk.VkMemoryDedicatedAllocateInfo(buffer=handle) if what == "buffer"
                         else vk.VkMemoryDedicatedAllocateInfo(image=handle))
        info = vk.VkMemoryAllocateInfo(pNext=next_info, allocationSize=size,
                                       memoryTypeIndex=memory_type)
        if self.file_limit is not None:
            self.file_limit.check(self.file_bytes + size)
        memory = vk.vkAllocateMemory(self.device, info, None)
        pointer = None
        if self.memory_types[memory_type][0] & HOST_VISIBLE:
            try:
                view = vk.vkMapMemory(self.device, memory, 0, size, 0)
            except BaseException:
                vk.vkFreeMemory(self.device, memory, None)
                raise
            pointer = ffi.cast("char*", ffi.from_buffer(view))
            self._keep[id(memory)] = view
        self.file_bytes += size   # only for memory that becomes a block (freed with it)
        return memory, pointer

    def _free_memory(self, block: Block) -> None:
        vk = self._vk
        if block.mapped is not None:
            vk.vkUnmapMemory(self.device, block.memory)
            block.mapped = None
            self._keep.pop(id(block.memory), None)
        vk.vkFreeMemory(self.device, block.memory, None)
        block.memory = None
        self.file_bytes -= block.size

    # -- host access ----------------------------------------------------------------------

    def mapping(self, allocation: Allocation, size: int) -> Any:
        """A cffi buffer over ``size`` bytes of a host-visible allocation (None where its
        memory is not host-visible)."""
        base = allocation.block.mapped
        if base is None:
            return None
        return self._ffi.buffer(base + allocation.offset, size)

    def mapped_range(self, allocation: Allocation, offset: int = 0,
                     size: int | None = None) -> tuple[int, int]:
        """(offset, size) in the block of bytes ``offset`` .. ``offset + size`` of
        ``allocation``, widened to ``nonCoherentAtomSize`` and clamped to the block."""
        size = allocation.size - offset if size is None else size
        return atom_range(allocation.offset + offset, size, self.atom, allocation.block.size)

    def flush(self, allocation: Allocation, offset: int = 0, size: int | None = None) -> None:
        """Make host writes visible to the device (nothing to do on coherent memory)."""
        if not allocation.coherent:
            self._ranges(self._vk.vkFlushMappedMemoryRanges, allocation, offset, size)

    def invalidate(self, allocation: Allocation, offset: int = 0,
                   size: int | None = None) -> None:
        """Make device writes visible to the host (nothing to do on coherent memory)."""
        if not allocation.coherent:
            self._ranges(self._vk.vkInvalidateMappedMemoryRanges, allocation, offset, size)

    def _ranges(self, call: Callable[..., Any], allocation: Allocation, offset: int,
                size: int | None) -> None:
        begin, length = self.mapped_range(allocation, offset, size)
        rng = self._vk.VkMappedMemoryRange(memory=allocation.memory, offset=begin, size=length)
        call(self.device, 1, [rng])

    # -- memory outside the blocks ----------------------------------------------------------

    def allocate_memory(self, info: Any, what: str) -> Any:
        """``vkAllocateMemory(info)`` for memory no block can hold (imported host
        memory: the window's shared-memory images), counted with the blocks."""
        self.sub.reserve_object(what)
        try:
            return self._vk.vkAllocateMemory(self.device, info, None)
        except BaseException:
            self.sub.release_object()
            raise

    def free_memory(self, memory: Any) -> None:
        """Free memory from ``allocate_memory``."""
        if memory is not None:
            self._vk.vkFreeMemory(self.device, memory, None)
            self.sub.release_object()

    # -- statistics and the end -------------------------------------------------------------

    def stats(self) -> AllocatorStats:
        return self.sub.stats()

    def destroy(self) -> None:
        """Free every block (after every resource, before the device; idempotent)."""
        self.sub.release_all()


__all__ = ["Allocator", "FileLimit", "Requirements"]
