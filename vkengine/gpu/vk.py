"""Loads the Vulkan binding once, turning a missing loader into a one-line error."""

from __future__ import annotations

from ..errors import DeviceError

try:
    import vulkan as vk
    from vulkan import ffi
except Exception as exc:  # the binding raises a bare OSError-like error when dlopen fails
    raise DeviceError(
        "cannot load the Vulkan loader (libvulkan.so.1): install the Debian packages "
        f"'libvulkan1' and 'mesa-vulkan-drivers' ({exc})"
    ) from None

lib = vk.lib

__all__ = ["ffi", "lib", "vk"]
