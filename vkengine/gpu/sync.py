"""Fences and semaphores.

Each wrapper carries a prebuilt one-element cffi array of its handle, which the frame loop's
raw ``lib`` calls take (no cffi conversion per frame), and checks what those calls return.
"""

from __future__ import annotations

from .handles import DeviceContext, DeviceHandle
from .vk import check, lib, vk

# A frame that takes longer than this is a hung or lost GPU, not a slow one: lavapipe draws
# the course's heaviest scenes in milliseconds. Finite, so that nothing (a test) can hang.
FENCE_TIMEOUT_NS = 10 * 10**9


class Fence(DeviceHandle):
    """A ``VkFence``; ``array`` is its ``VkFence[1]`` for raw calls."""

    DESTROY = "vkDestroyFence"
    ARRAY = "VkFence[1]"

    @classmethod
    def create(cls, ctx: DeviceContext, signalled: bool = False) -> Fence:
        flags = vk.VK_FENCE_CREATE_SIGNALED_BIT if signalled else 0
        return cls(ctx, vk.vkCreateFence(ctx.device, vk.VkFenceCreateInfo(flags=flags), None))

    def wait(self, what: str, timeout_ns: int = FENCE_TIMEOUT_NS) -> None:
        """Block until signalled; ``VulkanError`` naming ``what`` on a timeout or a lost
        device."""
        check(lib.vkWaitForFences(self.ctx.device, 1, self.array, vk.VK_TRUE, timeout_ns),
              what)

    def reset(self) -> None:
        check(lib.vkResetFences(self.ctx.device, 1, self.array), "vkResetFences")


class Semaphore(DeviceHandle):
    """A binary ``VkSemaphore``; ``array`` is its ``VkSemaphore[1]`` for submit infos."""

    DESTROY = "vkDestroySemaphore"
    ARRAY = "VkSemaphore[1]"

    @classmethod
    def create(cls, ctx: DeviceContext) -> Semaphore:
        return cls(ctx, vk.vkCreateSemaphore(ctx.device, vk.VkSemaphoreCreateInfo(), None))


__all__ = ["FENCE_TIMEOUT_NS", "Fence", "Semaphore"]
