"""Buffers and their memory.

Host-visible buffers stay mapped for their whole life; ``view(dtype)`` gives a numpy
array over the mapping, so per-frame data is written with one numpy copy. Every buffer is
counted in a ``tally.Tally`` (the one passed, else its context's) while it lives.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .context import Context
from .tally import Tally
from .vk import CData, ffi, vk

HOST = vk.VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT | vk.VK_MEMORY_PROPERTY_HOST_COHERENT_BIT
DEVICE = vk.VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT


@dataclass
class Buffer:
    """A ``VkBuffer`` with its own memory; ``mapped`` is set for host-visible ones."""

    ctx: Context
    handle: CData
    memory: CData
    size: int
    mapped: CData = None
    tally: Tally | None = None   # where it is counted while alive (create_buffer sets it)

    def view(self, dtype: np.dtype | type = np.uint8, count: int | None = None) -> np.ndarray:
        """A numpy array over the mapped memory (host-visible buffers only)."""
        dtype = np.dtype(dtype)
        n = self.size // dtype.itemsize if count is None else count
        return np.frombuffer(self.mapped, dtype=dtype, count=n)

    def write(self, data: np.ndarray, offset: int = 0) -> None:
        raw = np.ascontiguousarray(data).view(np.uint8).reshape(-1)
        self.view()[offset:offset + raw.size] = raw

    def destroy(self) -> None:
        if self.handle is None:
            return
        dev = self.ctx.device
        if self.mapped is not None:
            vk.vkUnmapMemory(dev, self.memory)
            self.mapped = None
        vk.vkDestroyBuffer(dev, self.handle, None)
        if self.memory is not None:
            vk.vkFreeMemory(dev, self.memory, None)
        self.handle = None
        if self.tally is not None:
            self.tally.add(buffers=-1, buffer_bytes=-self.size)

    def __enter__(self) -> Buffer:
        return self

    def __exit__(self, *exc: object) -> None:
        self.destroy()


def allocate(ctx: Context, requirements: CData, want: int, fallback: int = 0) -> CData:
    index = ctx.memory_type(requirements.memoryTypeBits, want, fallback)
    info = vk.VkMemoryAllocateInfo(allocationSize=requirements.size, memoryTypeIndex=index)
    return vk.vkAllocateMemory(ctx.device, info, None)


def create_buffer(ctx: Context, size: int, usage: int, host: bool = True,
                  tally: Tally | None = None) -> Buffer:
    """A buffer of ``size`` bytes; mapped when ``host`` (else device-local). It is counted
    in ``tally`` (default: ``ctx.tally``) until destroyed."""
    size = max(int(size), 4)
    handle = vk.vkCreateBuffer(
        ctx.device,
        vk.VkBufferCreateInfo(size=size, usage=usage, sharingMode=vk.VK_SHARING_MODE_EXCLUSIVE),
        None,
    )
    req = vk.vkGetBufferMemoryRequirements(ctx.device, handle)
    # Host buffers prefer memory that is also device-local (UMA, lavapipe, ReBAR).
    want, fallback = (HOST | DEVICE, HOST) if host else (DEVICE, 0)
    buf = Buffer(ctx, handle, None, size)
    try:
        buf.memory = allocate(ctx, req, want, fallback)
        vk.vkBindBufferMemory(ctx.device, handle, buf.memory, 0)
        if host:
            buf.mapped = vk.vkMapMemory(ctx.device, buf.memory, 0, size, 0)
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
    if all(flags & HOST == HOST for flags, _ in ctx.memory_types if flags & DEVICE):
        buf = create_buffer(ctx, raw.size, usage, host=True, tally=tally)
        buf.write(raw)
        return buf
    dst = create_buffer(ctx, raw.size, usage | vk.VK_BUFFER_USAGE_TRANSFER_DST_BIT, host=False,
                        tally=tally)
    try:
        with create_buffer(ctx, raw.size, vk.VK_BUFFER_USAGE_TRANSFER_SRC_BIT) as staging:
            staging.write(raw)
            region = vk.VkBufferCopy(srcOffset=0, dstOffset=0, size=raw.size)
            ctx.submit_once(lambda cmd: vk.vkCmdCopyBuffer(cmd, staging.handle, dst.handle, 1,
                                                           [region]))
    except BaseException:
        dst.destroy()
        raise
    return dst


__all__ = ["DEVICE", "HOST", "Buffer", "allocate", "create_buffer", "ffi", "upload_buffer"]
