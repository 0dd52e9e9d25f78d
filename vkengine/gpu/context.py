"""The context: the Vulkan objects every other part of the engine hangs off.

One ``Context`` owns the instance, the validation messenger, the logical device, its queue,
command pool, pipeline cache and memory allocator (allocator.py) for the life of a
renderer, and the ``Tally`` every gpu creation function counts in (tally.py).
``create_context`` makes them with instance.py (instance, validation layer, messenger) and
device.py (the choice of physical device, its
limits, the logical device). ``destroy()`` is idempotent and tears down in reverse order
of creation; nothing relies on ``__del__``.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

from ..errors import DeviceError
from ..interrupts import uninterrupted
from . import choices, driver
from .allocator import Allocator
from .commands import CommandBuffer, CommandPool
from .device import (
    LINE_RASTERIZATION,
    DeviceInfo,
    DeviceLimits,
    bresenham_features,
    check_size,
    choose_device,
    create_device,
    device_extensions,
    graphics_family,
    list_devices,
    read_limits,
    required_extensions,
)
from .instance import create_instance, create_messenger, validation_requested
from .lifetime import DeletionQueue
from .sync import Fence
from .tally import Tally
from .vk import CData, VulkanError, check, ffi, lib, vk


@dataclass
class Context:
    """The Vulkan objects every other part of the engine hangs off."""

    instance: CData
    physical_device: CData
    device: CData
    queue: CData
    queue_family: int
    info: DeviceInfo
    validation: bool
    # Everything read_limits read of the device (memory types, MSAA counts, largest image
    # and framebuffer, fillModeNonSolid, timestampValidBits...), for the choices of
    # choices.py and whoever needs one of them: ``ctx.limits.sample_counts``.
    limits: DeviceLimits
    bresenham_lines: bool = False  # VK_EXT_line_rasterization: lines drawn like OpenGL's
    command_pool: CommandPool | None = None
    # One VkPipelineCache for every pipeline built on this device: a Renderer drawing many
    # scenes (batch, compare) builds the same shader combinations again and again.
    pipeline_cache: CData = None
    messenger: CData = None
    extensions: frozenset[str] = frozenset()   # the device extensions enabled
    # The depth format chosen from the limits (choices.depth_format) that every depth
    # target uses.
    depth_format: int = vk.VK_FORMAT_D32_SFLOAT
    # The device's memory (allocator.py): every buffer's and image's; made with the device
    # and destroyed in ``deletions`` after every resource, before the device.
    _allocator: Allocator | None = None
    _keep: list[CData] = field(default_factory=list)
    # Instance, messenger, surface, device and pool, destroyed in reverse by destroy().
    deletions: DeletionQueue = field(default_factory=DeletionQueue)
    # The buffers and images the gpu layer made on this device and that are alive, and the
    # descriptor sets it allocated (tally.py); owners' own tallies report to it too.
    tally: Tally = field(default_factory=Tally)

    @property
    def device_name(self) -> str:
        return self.info.name

    @property
    def allocator(self) -> Allocator:
        """The device's memory allocator (allocator.Allocator)."""
        if self._allocator is None:
            raise DeviceError(f"{self.info.name}: the Vulkan device is closed")
        return self._allocator

    @property
    def max_target_size(self) -> tuple[int, int]:
        """(width, height): the largest image this device renders into."""
        return choices.target_size(self.limits)

    def check_target_size(self, width: int, height: int, what: str) -> None:
        """Raise ``DeviceError`` naming ``what`` (``scene.xml:3: <window>``, ``image size``)
        unless a ``width`` x ``height`` render target fits this device's limits."""
        check_size(width, height, what, self.device_name, self.max_target_size)

    def nearest_samples(self, wanted: int) -> int:
        """The supported MSAA count nearest ``wanted`` (the lower one on a tie)."""
        return choices.nearest_count(self.limits.sample_counts, wanted)

    def memory_type(self, type_bits: int, want: int, fallback: int = 0) -> int:
        """Index of a memory type allowed by ``type_bits`` with flags ``want``.

        ``fallback`` flags are tried when no type has all of ``want``.
        """
        for flags_needed in (want, fallback):
            for i, (flags, _heap) in enumerate(self.limits.memory_types):
                if type_bits & (1 << i) and (flags & flags_needed) == flags_needed:
                    return i
        raise DeviceError(f"{self.device_name}: no suitable memory type (flags {want:#x})")

    def submit_once(self, record: Callable[[CData], None]) -> None:
        """Record commands with ``record(cmd)``, submit them and wait for completion."""
        with DeletionQueue() as q:
            cmd = q.adopt(CommandBuffer(self))
            record(cmd.begin())
            cmd.end()
            fence = q.adopt(Fence.create(self))
            with uninterrupted():   # the command buffer is freed only once it has run
                check(lib.vkQueueSubmit(self.queue, 1, cmd.submit_info(), fence.handle),
                      "vkQueueSubmit")
                try:
                    fence.wait("vkWaitForFences (a one-time upload)")
                except VulkanError:
                    raise
                except BaseException:   # not waited for: the buffer is still pending
                    check(lib.vkQueueWaitIdle(self.queue), "vkQueueWaitIdle",
                          (vk.VK_SUCCESS, vk.VK_ERROR_DEVICE_LOST))
                    raise

    def wait_idle(self) -> None:
        """Wait until the device has nothing left to do.

        A lost device counts as idle: its work ends without finishing, and objects may
        then be destroyed; the loss itself is reported where a frame found it.
        """
        if self.device is not None:
            check(lib.vkDeviceWaitIdle(self.device), "vkDeviceWaitIdle",
                  (vk.VK_SUCCESS, vk.VK_ERROR_DEVICE_LOST))

    def destroy(self) -> None:
        """Destroy pool, device, surface, messenger and instance, in that order
        (idempotent)."""
        with uninterrupted():   # the wait and every destroy, whatever Ctrl-C does
            self.wait_idle()
            try:
                self.deletions.flush()
            finally:
                self.device = self.instance = self.command_pool = self.messenger = None
                self._allocator = None

    def __enter__(self) -> Context:
        return self

    def __exit__(self, *exc: object) -> None:
        self.destroy()


def create_context(
    device: str | None = None,
    validation: bool | None = None,
    instance_extensions: Sequence[str] = (),
    surface_factory: Callable[[CData], CData] | None = None,
    optional_extensions: Sequence[str] = (),
) -> tuple[Context, CData]:
    """Create the context.

    ``device`` (or ``VKENGINE_DEVICE``) names the physical device; ``validation`` (default
    from ``VKENGINE_VALIDATION``) turns on the Khronos layer with a messenger feeding
    ``validation_log``. With ``surface_factory(instance) -> VkSurfaceKHR`` the queue must
    present to that surface and the swapchain extension is enabled; the surface is
    returned (else ``None``) and its owner destroys it before the context.
    ``optional_extensions``: device extensions enabled where the device has them
    (``Context.extensions`` lists what was enabled).
    """
    if validation is None:
        validation = validation_requested()
    wanted = device or os.environ.get("VKENGINE_DEVICE") or None
    instance, keep = create_instance(validation, instance_extensions)
    deletions = DeletionQueue()   # the context's, once it exists
    surface = None
    # The surface is the caller's on success; only a failure here destroys it.
    surface_guard = DeletionQueue()
    with deletions.guard(), surface_guard.guard():
        deletions.push(lambda: vk.vkDestroyInstance(instance, None))
        messenger = create_messenger(instance, deletions, keep) if validation else None
        chosen = choose_device(list_devices(instance), wanted)
        supports_present = None
        if surface_factory is not None:
            surface = surface_factory(instance)
            surface_guard.push(lambda: _destroy_surface(instance, surface))
            supports_present = _present_support(instance, chosen.handle, surface)
        family = graphics_family(chosen.handle, supports_present)
        ctx = _open_device(instance, chosen, family, validation, surface_factory is not None,
                           optional_extensions, keep, deletions)
        ctx.messenger = messenger
    return ctx, surface


def _open_device(instance: CData, chosen: DeviceInfo, family: int, validation: bool,
                 present: bool, optional_extensions: Sequence[str], keep: list[CData],
                 deletions: DeletionQueue) -> Context:
    """The logical device of ``chosen`` and the context around it, with its command pool
    and pipeline cache; every destroy call pushed on ``deletions``."""
    phys = chosen.handle
    limits = read_limits(phys, family)
    device_exts = ["VK_KHR_swapchain"] if present else []
    have = device_extensions(phys)
    device_exts += [e for e in optional_extensions if e in have]
    line_features = bresenham_features(phys, have)
    if line_features is not None:
        device_exts.append(LINE_RASTERIZATION)
        keep.append(line_features)
    # VK_KHR_portability_subset where offered (MoltenVK): the spec requires it enabled.
    device_exts = required_extensions(have, device_exts)
    depth = choices.depth_format(limits, chosen.name)   # before any device object exists
    dev = create_device(chosen, family, limits.non_solid_fill, device_exts, line_features,
                        wide_lines=limits.wide_lines)
    deletions.push(lambda: vk.vkDestroyDevice(dev, None))
    ctx = Context(
        instance=instance,
        physical_device=phys,
        device=dev,
        queue=vk.vkGetDeviceQueue(dev, family, 0),
        queue_family=family,
        info=chosen,
        validation=validation,
        limits=limits,
        bresenham_lines=line_features is not None,
        extensions=frozenset(device_exts),
        depth_format=depth,
        _keep=keep,
        deletions=deletions,
    )
    # Pushed after the device, so it runs after everything made later and before it.
    ctx._allocator = deletions.adopt(Allocator(
        dev, limits.memory_types, limits.memory_heaps, limits.buffer_image_granularity,
        limits.non_coherent_atom_size, limits.max_memory_allocation_count,
        dedicated=limits.api_version >= vk.VK_MAKE_VERSION(1, 1, 0),
        file_limit=driver.file_limit(vk, ffi, phys)))
    ctx.command_pool = deletions.adopt(CommandPool.create(ctx, family))
    cache = vk.vkCreatePipelineCache(dev, vk.VkPipelineCacheCreateInfo(), None)
    deletions.push(lambda: vk.vkDestroyPipelineCache(dev, cache, None))
    ctx.pipeline_cache = cache
    return ctx


def _present_support(instance: CData, phys: CData,
                     surface: CData) -> Callable[[int], bool]:
    """Whether queue family ``i`` of ``phys`` can present to ``surface``."""
    get_support = vk.vkGetInstanceProcAddr(instance, "vkGetPhysicalDeviceSurfaceSupportKHR")
    return lambda i: bool(get_support(phys, i, surface))


def _destroy_surface(instance: CData, surface: CData) -> None:
    vk.vkGetInstanceProcAddr(instance, "vkDestroySurfaceKHR")(instance, surface, None)


__all__ = ["Context", "create_context"]
