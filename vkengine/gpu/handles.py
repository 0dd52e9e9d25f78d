"""What the other gpu modules build on: the context as they see it, and the handle type.

``DeviceContext`` is the protocol of what a handle needs of a ``context.Context`` (its
device and command pool); ``DeviceHandle`` is the base of every wrapped Vulkan handle made
from a device. This module imports nothing of the gpu layer but the binding, so that the
modules below ``context.py`` (commands, sync, lifetime) name the context's type without
importing it: the gpu layer's imports form no cycle, not even type-only ones
(tests/project/test_architecture.py checks it).
"""

from __future__ import annotations

from typing import Any, ClassVar, Protocol, TypeVar

from .vk import CData, ffi, vk


class DeviceContext(Protocol):
    """What ``DeviceHandle``, ``CommandBuffer`` and the sync objects use of a context:
    ``context.Context`` has it all."""

    @property
    def device(self) -> Any: ...   # VkDevice; None once destroyed

    @property
    def command_pool(self) -> Any: ...   # commands.CommandPool, the context's own


H = TypeVar("H", bound="DeviceHandle")


class DeviceHandle:
    """A Vulkan handle created from ``ctx.device``; ``destroy()`` frees it once.

    Subclasses name their ``vkDestroy*`` function in ``DESTROY`` (looked up when called,
    so a test can wrap the binding's function) and, for handles that raw calls take by
    pointer, the cffi type of ``array``, a one-element array of the handle, in ``ARRAY``.
    """

    DESTROY: ClassVar[str]
    ARRAY: ClassVar[str | None] = None

    def __init__(self, ctx: DeviceContext, handle: CData) -> None:
        self.ctx = ctx
        self.handle = handle
        if self.ARRAY is not None:
            self.array = ffi.new(self.ARRAY, [handle])

    def destroy(self) -> None:
        if self.handle is not None and self.ctx.device is not None:
            getattr(vk, self.DESTROY)(self.ctx.device, self.handle, None)
        self.handle = None

    def __enter__(self: H) -> H:
        return self

    def __exit__(self, *exc: object) -> None:
        self.destroy()

    def __repr__(self) -> str:
        return f"{type(self).__name__}({'destroyed' if self.handle is None else self.handle})"


__all__ = ["DeviceContext", "DeviceHandle"]
