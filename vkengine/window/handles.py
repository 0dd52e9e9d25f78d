"""Names for what the window package handles without a Python type of its own.

pyGLFW and the cffi Vulkan binding have no type stubs: their objects are typed here once,
so that every signature in the package says which kind of object it takes.
"""

from __future__ import annotations

from types import ModuleType
from typing import TYPE_CHECKING, Any

#: The ``glfw`` module (pyGLFW), which the window imports when it opens.
Glfw = ModuleType
#: A GLFW window: pyGLFW's ctypes pointer to a ``GLFWwindow``.
GlfwWindow = object
#: An object of the cffi Vulkan binding: a handle (``VkSurfaceKHR``, ``VkCommandBuffer``,
#: ``VkImage``), a one-element array of one, or a pointer to a prebuilt struct, whose
#: fields and items are the C type's (so ``Any``: cffi has no types to check them by).
#: The type checker sees the one alias of the gpu layer (``vkengine.gpu.vk.CData``); at
#: run time the same ``Any``, so that importing this module loads no Vulkan binding.
if TYPE_CHECKING:
    from ..gpu.vk import CData
else:
    CData = Any

__all__ = ["CData", "Glfw", "GlfwWindow"]
