"""Command pools and command buffers.

``CommandBuffer`` keeps a prebuilt ``VkCommandBuffer[1]`` and begin info, so that the
frame loop records with raw ``lib`` calls whose results ``check`` looks at.
"""

from __future__ import annotations

from .handles import DeviceContext, DeviceHandle
from .vk import CData, check, ffi, lib, vk


class CommandPool(DeviceHandle):
    """A ``VkCommandPool`` whose buffers can be reset one by one."""

    DESTROY = "vkDestroyCommandPool"

    @classmethod
    def create(cls, ctx: DeviceContext, queue_family: int) -> CommandPool:
        info = vk.VkCommandPoolCreateInfo(
            flags=vk.VK_COMMAND_POOL_CREATE_RESET_COMMAND_BUFFER_BIT,
            queueFamilyIndex=queue_family)
        return cls(ctx, vk.vkCreateCommandPool(ctx.device, info, None))


class CommandBuffer:
    """One primary command buffer from ``pool`` (the context's unless given); ``destroy``
    frees it back to the pool (idempotent)."""

    def __init__(self, ctx: DeviceContext, pool: CData = None) -> None:
        """``pool``: a raw ``VkCommandPool``."""
        self.ctx = ctx
        self.pool = pool if pool is not None else ctx.command_pool.handle
        self.handle = vk.vkAllocateCommandBuffers(ctx.device, vk.VkCommandBufferAllocateInfo(
            commandPool=self.pool, level=vk.VK_COMMAND_BUFFER_LEVEL_PRIMARY,
            commandBufferCount=1))[0]
        self.array = ffi.new("VkCommandBuffer[1]", [self.handle])
        self._begin = ffi.new("VkCommandBufferBeginInfo*")
        self._begin.sType = vk.VK_STRUCTURE_TYPE_COMMAND_BUFFER_BEGIN_INFO
        self._begin.flags = vk.VK_COMMAND_BUFFER_USAGE_ONE_TIME_SUBMIT_BIT

    def begin(self) -> CData:
        """Reset and begin for one submission; returns the raw handle to record into."""
        cmd = self.handle
        check(lib.vkResetCommandBuffer(cmd, 0), "vkResetCommandBuffer")
        check(lib.vkBeginCommandBuffer(cmd, self._begin), "vkBeginCommandBuffer")
        return cmd

    def end(self) -> None:
        check(lib.vkEndCommandBuffer(self.handle), "vkEndCommandBuffer")

    def submit_info(self) -> CData:
        """A new ``VkSubmitInfo*`` submitting this buffer (no semaphores: the caller adds
        any), for raw ``vkQueueSubmit`` calls."""
        info = ffi.new("VkSubmitInfo*")
        info.sType = vk.VK_STRUCTURE_TYPE_SUBMIT_INFO
        info.commandBufferCount = 1
        info.pCommandBuffers = self.array
        return info

    def destroy(self) -> None:
        if self.handle is not None and self.ctx.device is not None:
            vk.vkFreeCommandBuffers(self.ctx.device, self.pool, 1, [self.handle])
        self.handle = None

    def __enter__(self) -> CommandBuffer:
        return self

    def __exit__(self, *exc: object) -> None:
        self.destroy()


__all__ = ["CommandBuffer", "CommandPool"]
