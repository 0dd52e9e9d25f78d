"""Buffers and their memory.

A buffer's memory is a range of one of the device's blocks (allocator.py,
``Context.allocator``), of a memory type chosen for its ``use``: ``"stream"`` (the default
for host buffers: written by the host every frame), ``"upload"`` (staging), ``"readback"``
(read by the host) or ``"device"``. Host-visible blocks stay mapped for their whole life;
``view(dtype)`` gives a numpy array over the buffer's part of the mapping, so per-frame
data is written with one numpy copy. ``write`` flushes where the memory is not coherent,
and ``view`` of a readback buffer invalidates first. Every buffer is counted in a
``tally.Tally`` (the one passed, else its context's) while it lives.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..modes import MemoryUse
from .context import Context
from .suballocator import Allocation
from .tally import Tally
from .vk import CData, VkBuffer, VkDeviceMemory, ffi, lib, vk

HOST = vk.VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT | vk.VK_MEMORY_PROPERTY_HOST_COHERENT_BIT
DEVICE = vk.VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT


@dataclass
class Buffer:
    """A ``VkBuffer`` bound to ``allocation`` (a range of one of the device's memory
    blocks); ``mapped`` is set for host-visible ones."""

    ctx: Context
    handle: VkBuffer
    allocation: Allocation | None
    size: int
    mapped: CData = None
    tally: Tally | None = None   # where it is counted while alive (create_buffer sets it)
    use: MemoryUse = "stream"    # suballocator.memory_type_for's use

    @property
    def memory(self) -> VkDeviceMemory | None:
        """The ``VkDeviceMemory`` (shared with other resources) it is bound to."""
        return None if self.allocation is None else self.allocation.memory

    def view(self, dtype: np.dtype | type = np.uint8, count: int | None = None) -> np.ndarray:
        """A numpy array over the mapped memory (host-visible buffers only); a readback
        buffer's memory is invalidated first (where it is not coherent)."""
        if self.use == "readback":
            self.invalidate()
        dtype = np.dtype(dtype)
        n = self.size // dtype.itemsize if count is None else count
        return np.frombuffer(self.mapped, dtype=dtype, count=n)

    def write(self, data: np.ndarray, offset: int = 0) -> None:
        """Copy ``data`` in at byte ``offset`` (flushed where the memory is not coherent)."""
        raw = np.ascontiguousarray(data).view(np.uint8).reshape(-1)
        whole = np.frombuffer(self.mapped, dtype=np.uint8, count=self.size)
        whole[offset:offset + raw.size] = raw
        self.flush(offset, raw.size)

    def flush(self, offset: int = 0, size: int | None = None) -> None:
        """Make host writes to bytes ``offset`` .. ``offset + size`` visible to the device
        (nothing to do on coherent memory)."""
        if self.allocation is not None:
            self.ctx.allocator.flush(self.allocation, offset, size)

    def invalidate(self, offset: int = 0, size: int | None = None) -> None:
        """Make device writes visible to the host before it reads (nothing to do on
        coherent memory)."""
        if self.allocation is not None:
            self.ctx.allocator.invalidate(self.allocation, offset, size)

    def destroy(self) -> None:
        if self.handle is None:
            return
        self.mapped = None
        vk.vkDestroyBuffer(self.ctx.device, self.handle, None)
        self.handle = VkBuffer(None)   # VK_NULL_HANDLE: destroyed
        allocation, self.allocation = self.allocation, None
        self.ctx.allocator.free(allocation)
        if self.tally is not None:
            self.tally.add(buffers=-1, buffer_bytes=-self.size)

    def __enter__(self) -> Buffer:
        return self

    def __exit__(self, *exc: object) -> None:
        self.destroy()


def allocate(ctx: Context, buffer: VkBuffer, use: MemoryUse) -> Allocation:
    """Memory of ``use`` for ``buffer`` from the device's allocator (the caller binds it)."""
    return ctx.allocator.allocate_buffer(buffer, use)


def create_buffer(ctx: Context, size: int, usage: int, host: bool = True,
                  tally: Tally | None = None, *, use: MemoryUse | None = None) -> Buffer:
    """A buffer of ``size`` bytes in memory of ``use`` (suballocator.memory_type_for; default
    ``"stream"`` when ``host``, else ``"device"``), mapped where that memory is
    host-visible. It is counted in ``tally`` (default: ``ctx.tally``) until destroyed."""
    size = max(int(size), 4)
    use = use if use is not None else "stream" if host else "device"
    handle = vk.vkCreateBuffer(
        ctx.device,
        vk.VkBufferCreateInfo(size=size, usage=usage, sharingMode=vk.VK_SHARING_MODE_EXCLUSIVE),
        None,
    )
    buf = Buffer(ctx, handle, None, size, use=use)
    try:
        buf.allocation = allocate(ctx, handle, use)
        vk.vkBindBufferMemory(ctx.device, handle, buf.allocation.memory, buf.allocation.offset)
        buf.mapped = ctx.allocator.mapping(buf.allocation, size)
    except BaseException:
        buf.destroy()   # out of memory, typically: no half-made buffer outlives the error
        raise
    buf.tally = ctx.tally if tally is None else tally
    buf.tally.add(buffers=1, buffer_bytes=size)
    return buf


def upload_buffer(ctx: Context, data: np.ndarray, usage: int,
                  tally: Tally | None = None) -> Buffer:
    """A device buffer holding ``data``, filled through a staging buffer; counted in
    ``tally`` as ``create_buffer``'s.

    When the device's only memory is host-visible anyway (lavapipe, integrated GPUs),
    the staging copy is skipped and the data is written directly.
    """
    raw = np.ascontiguousarray(data).view(np.uint8).reshape(-1)
    if all(flags & HOST == HOST for flags, _ in ctx.limits.memory_types if flags & DEVICE):
        buf = create_buffer(ctx, raw.size, usage, tally=tally, use="device")
        if buf.mapped is not None:
            buf.write(raw)
            return buf
        buf.destroy()
    dst = create_buffer(ctx, raw.size, usage | vk.VK_BUFFER_USAGE_TRANSFER_DST_BIT,
                        tally=tally, use="device")
    try:
        with create_buffer(ctx, raw.size, vk.VK_BUFFER_USAGE_TRANSFER_SRC_BIT,
                           use="upload") as staging:
            staging.write(raw)
            region = vk.VkBufferCopy(srcOffset=0, dstOffset=0, size=raw.size)
            ctx.submit_once(lambda cmd: vk.vkCmdCopyBuffer(cmd, staging.handle, dst.handle, 1,
                                                           [region]))
    except BaseException:
        dst.destroy()
        raise
    return dst


def host_read_barrier(buffer: Buffer) -> CData:
    """A ``VkBufferMemoryBarrier*`` making transfer writes to ``buffer`` visible to host
    reads (for ``record_host_read``; keep it while ``buffer`` lives)."""
    b = ffi.new("VkBufferMemoryBarrier*")
    b.sType = vk.VK_STRUCTURE_TYPE_BUFFER_MEMORY_BARRIER
    b.srcAccessMask = vk.VK_ACCESS_TRANSFER_WRITE_BIT
    b.dstAccessMask = vk.VK_ACCESS_HOST_READ_BIT
    b.srcQueueFamilyIndex = b.dstQueueFamilyIndex = vk.VK_QUEUE_FAMILY_IGNORED
    b.buffer = buffer.handle
    b.offset = 0
    b.size = buffer.size
    return b


def record_host_read(cmd: CData, barrier: CData) -> None:
    """Record ``barrier`` (``host_read_barrier``) after a copy the host reads: transfer
    stage to host stage, as the spec requires before the host reads the buffer."""
    lib.vkCmdPipelineBarrier(cmd, vk.VK_PIPELINE_STAGE_TRANSFER_BIT,
                             vk.VK_PIPELINE_STAGE_HOST_BIT, 0, 0, ffi.NULL, 1, barrier, 0,
                             ffi.NULL)


__all__ = ["DEVICE", "HOST", "Buffer", "allocate", "create_buffer", "ffi", "host_read_barrier",
           "record_host_read", "upload_buffer"]
