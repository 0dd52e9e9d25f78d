"""Loads the Vulkan binding once, turning a missing loader into a one-line error.

``check(result, what)`` is the one place where a raw ``lib.*`` call's ``VkResult`` becomes
an error (the ``vk.*`` wrappers raise their own exceptions; the raw calls of the frame loop
return the code and would otherwise be ignored).
"""

from __future__ import annotations

from typing import Any, NewType

from ..errors import DeviceError, EngineError

try:
    import vulkan as vk
    from vulkan import ffi
except Exception as exc:  # the binding raises a bare OSError-like error when dlopen fails
    raise DeviceError(
        "cannot load the Vulkan loader (libvulkan.so.1): install the Debian packages "
        f"'libvulkan1' and 'mesa-vulkan-drivers' ({exc})"
    ) from None

lib = vk.lib

#: An object of the cffi Vulkan binding, which has no type stubs: a handle (``VkDevice``,
#: ``VkCommandBuffer``, ``VkImage``), a one-element array of one, a struct (``vk.Vk*``) or
#: a pointer to one. Its fields and items are the C type's, so it is ``Any`` to the type
#: checker; the name says which kind of object a signature takes.
CData = Any

# The handles a signature or a wrapper's field names by their own type, so that the type
# checker tells them apart from each other and from the wrappers (``memory.Buffer``,
# ``image.Image``): a raw ``VkBuffer`` where a ``Buffer`` is wanted is an error. Over
# ``object`` (``NewType`` refuses ``Any``): what the binding returns is ``Any`` and takes any
# of them, so no call changes; at run time each is its argument (``VkBuffer(None)`` is
# ``None``, VK_NULL_HANDLE, what a destroyed wrapper holds). The handles of the
# ``handles.DeviceHandle`` wrappers (fences, framebuffers, pipeline layouts...) are still
# ``CData``.
VkBuffer = NewType("VkBuffer", object)
VkImage = NewType("VkImage", object)
VkImageView = NewType("VkImageView", object)
VkSampler = NewType("VkSampler", object)
VkDeviceMemory = NewType("VkDeviceMemory", object)
VkDescriptorSet = NewType("VkDescriptorSet", object)
VkDescriptorSetLayout = NewType("VkDescriptorSetLayout", object)

# VkResult value -> its name, from the binding's own enum (cffi knows every member).
RESULT_NAMES: dict[int, str] = dict(ffi.typeof("VkResult").elements)
_HINTS = {
    vk.VK_TIMEOUT: "the GPU did not finish in time",
    vk.VK_ERROR_DEVICE_LOST: "the GPU device was lost (a driver crash or reset)",
    vk.VK_ERROR_OUT_OF_DEVICE_MEMORY: "out of GPU memory",
    vk.VK_ERROR_OUT_OF_HOST_MEMORY: "out of memory",
}


class VulkanError(EngineError):
    """A Vulkan call that failed; ``result`` is its VkResult, the message one line."""

    def __init__(self, result: int, what: str) -> None:
        self.result = result
        name = result_name(result)
        hint = _HINTS.get(result)
        super().__init__(f"{what} failed: {name}" + (f" ({hint})" if hint else ""))


def result_name(result: int) -> str:
    """``VK_ERROR_DEVICE_LOST`` for -4; ``VkResult 12345`` for a code the binding lacks."""
    return RESULT_NAMES.get(result, f"VkResult {result}")


def check(result: int, what: str, ok: tuple[int, ...] = (vk.VK_SUCCESS,)) -> int:
    """``result`` if it is one of ``ok``, else raise ``VulkanError`` naming ``what``
    (the call, and where useful its object: ``vkWaitForFences (frame 1)``)."""
    if result not in ok:
        raise VulkanError(result, what)
    return result


__all__ = ["RESULT_NAMES", "CData", "VkBuffer", "VkDescriptorSet", "VkDescriptorSetLayout",
           "VkDeviceMemory", "VkImage", "VkImageView", "VkSampler", "VulkanError", "check",
           "ffi", "lib", "result_name", "vk"]
