"""Instance, validation messenger, physical-device choice, logical device and queue.

One ``Context`` owns these for the life of a renderer. ``destroy()`` is idempotent and
tears down in reverse order of creation; nothing relies on ``__del__``.
"""

from __future__ import annotations

import os
import sys
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

from ..errors import DeviceError, is_vulkan_error
from . import driver
from .commands import CommandBuffer, CommandPool
from .lifetime import DeletionQueue
from .sync import Fence
from .vk import check, ffi, lib, result_name, vk

VALIDATION_LAYER = "VK_LAYER_KHRONOS_validation"
DEBUG_UTILS = "VK_EXT_debug_utils"
LINE_RASTERIZATION = "VK_EXT_line_rasterization"

# Preference order when the user names no device: a real GPU first, lavapipe last.
_TYPE_RANK = {
    vk.VK_PHYSICAL_DEVICE_TYPE_DISCRETE_GPU: 0,
    vk.VK_PHYSICAL_DEVICE_TYPE_INTEGRATED_GPU: 1,
    vk.VK_PHYSICAL_DEVICE_TYPE_VIRTUAL_GPU: 2,
    vk.VK_PHYSICAL_DEVICE_TYPE_CPU: 3,
}
_TYPE_NAME = {
    vk.VK_PHYSICAL_DEVICE_TYPE_DISCRETE_GPU: "discrete GPU",
    vk.VK_PHYSICAL_DEVICE_TYPE_INTEGRATED_GPU: "integrated GPU",
    vk.VK_PHYSICAL_DEVICE_TYPE_VIRTUAL_GPU: "virtual GPU",
    vk.VK_PHYSICAL_DEVICE_TYPE_CPU: "CPU",
}

NO_DRIVER = (
    "no Vulkan device found: install a Vulkan driver, e.g. the Debian package "
    "'mesa-vulkan-drivers' (lavapipe, software rendering)"
)


def no_driver(call: str | None = None) -> str:
    """The one line for "no driver could be loaded": where the loader looked, named by the
    variable that told it (and what is wrong with what it points to), or the system's
    folders with the package to install; ``call`` the failed call and its result."""
    failed = f" ({call})" if call else ""
    if driver.user_chose_drivers():
        return (f"no Vulkan driver could be loaded from {driver.driver_setting()}{failed}: "
                "point it at a driver's ICD manifest, or unset it to use the system's "
                "drivers (Debian: 'mesa-vulkan-drivers')")
    if call:
        return (f"no Vulkan driver could be loaded from {driver.driver_setting()}{failed}: "
                "install a Vulkan driver, e.g. the Debian package 'mesa-vulkan-drivers' "
                "(lavapipe, software rendering)")
    return NO_DRIVER


def _failure(exc: BaseException) -> str:
    """``VK_ERROR_INCOMPATIBLE_DRIVER`` for the binding's exception of that VkResult."""
    for code, cls in vk.exception_codes.items():
        if type(exc) is cls:
            return result_name(code)
    return type(exc).__name__


class ValidationLog:
    """Collects every message the validation layer sends; tests fail on any."""

    def __init__(self) -> None:
        self.messages: list[str] = []
        self.echo = True

    def clear(self) -> None:
        self.messages.clear()

    def __call__(self, severity: int, types: int, data: object, user: object) -> int:
        text = _text(data.pMessage)
        self.messages.append(text)
        if self.echo:
            print(f"vkengine: validation: {text}", file=sys.stderr, flush=True)
        return vk.VK_FALSE


validation_log = ValidationLog()


def _text(value: object) -> str:
    """The binding returns char arrays sometimes as ``str``, sometimes as cdata."""
    if isinstance(value, str):
        return value
    return ffi.string(value).decode("utf-8", "replace")


def validation_requested() -> bool:
    """True when ``VKENGINE_VALIDATION`` asks for the Khronos validation layer."""
    return driver.truthy(os.environ.get("VKENGINE_VALIDATION"))


def _layer_available(name: str) -> bool:
    try:
        layers = vk.vkEnumerateInstanceLayerProperties()
    except vk.VkError:
        return False
    return any(_text(p.layerName) == name for p in layers)


def _messenger_info() -> object:
    sev = (
        vk.VK_DEBUG_UTILS_MESSAGE_SEVERITY_WARNING_BIT_EXT
        | vk.VK_DEBUG_UTILS_MESSAGE_SEVERITY_ERROR_BIT_EXT
    )
    kinds = (
        vk.VK_DEBUG_UTILS_MESSAGE_TYPE_GENERAL_BIT_EXT
        | vk.VK_DEBUG_UTILS_MESSAGE_TYPE_VALIDATION_BIT_EXT
        | vk.VK_DEBUG_UTILS_MESSAGE_TYPE_PERFORMANCE_BIT_EXT
    )
    return vk.VkDebugUtilsMessengerCreateInfoEXT(
        messageSeverity=sev, messageType=kinds, pfnUserCallback=validation_log
    )


@dataclass
class DeviceInfo:
    """What the user sees of a physical device."""

    handle: object
    name: str
    kind: int
    index: int

    @property
    def kind_name(self) -> str:
        return _TYPE_NAME.get(self.kind, "other")


@dataclass
class Context:
    """The Vulkan objects every other part of the engine hangs off."""

    instance: object
    physical_device: object
    device: object
    queue: object
    queue_family: int
    info: DeviceInfo
    validation: bool
    max_samples: int
    memory_types: list[tuple[int, int]]  # (propertyFlags, heapIndex) per memory type
    non_solid_fill: bool
    bresenham_lines: bool = False  # VK_EXT_line_rasterization: lines drawn like OpenGL's
    # MSAA counts usable for colour and depth together, ascending, e.g. (1, 4) on lavapipe.
    sample_counts: tuple[int, ...] = (1,)
    # Largest 2D image (maxImageDimension2D) and framebuffer (maxFramebufferWidth/Height).
    max_image_dimension: int = 4096
    max_framebuffer: tuple[int, int] = (4096, 4096)
    command_pool: CommandPool | None = None
    # One VkPipelineCache for every pipeline built on this device: a Renderer drawing many
    # scenes (batch, compare) builds the same shader combinations again and again.
    pipeline_cache: object = None
    messenger: object = None
    extensions: frozenset[str] = frozenset()   # the device extensions enabled
    # The queue family's timestampValidBits: 0 where vkCmdWriteTimestamp is not allowed.
    timestamp_bits: int = 0
    _keep: list = field(default_factory=list)
    # Instance, messenger, surface, device and pool, destroyed in reverse by destroy().
    deletions: DeletionQueue = field(default_factory=DeletionQueue)

    @property
    def device_name(self) -> str:
        return self.info.name

    @property
    def max_target_size(self) -> tuple[int, int]:
        """(width, height): the largest image this device renders into."""
        return (min(self.max_image_dimension, self.max_framebuffer[0]),
                min(self.max_image_dimension, self.max_framebuffer[1]))

    def check_target_size(self, width: int, height: int, what: str) -> None:
        """Raise ``DeviceError`` naming ``what`` (``scene.xml:3: <window>``, ``image size``)
        unless a ``width`` x ``height`` render target fits this device's limits."""
        _check_size(width, height, what, self.device_name, self.max_target_size)

    def nearest_samples(self, wanted: int) -> int:
        """The supported MSAA count nearest ``wanted`` (the lower one on a tie)."""
        return min(self.sample_counts, key=lambda n: (abs(n - wanted), n))

    def memory_type(self, type_bits: int, want: int, fallback: int = 0) -> int:
        """Index of a memory type allowed by ``type_bits`` with flags ``want``.

        ``fallback`` flags are tried when no type has all of ``want``.
        """
        for flags_needed in (want, fallback):
            for i, (flags, _heap) in enumerate(self.memory_types):
                if type_bits & (1 << i) and (flags & flags_needed) == flags_needed:
                    return i
        raise DeviceError(f"{self.device_name}: no suitable memory type (flags {want:#x})")

    def submit_once(self, record: Callable[[object], None]) -> None:
        """Record commands with ``record(cmd)``, submit them and wait for completion."""
        with DeletionQueue() as q:
            cmd = q.adopt(CommandBuffer(self))
            record(cmd.begin())
            cmd.end()
            fence = q.adopt(Fence.create(self))
            check(lib.vkQueueSubmit(self.queue, 1, cmd.submit_info(), fence.handle),
                  "vkQueueSubmit")
            fence.wait("vkWaitForFences (a one-time upload)")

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
        self.wait_idle()
        try:
            self.deletions.flush()
        finally:
            self.device = self.instance = self.command_pool = self.messenger = None

    def __enter__(self) -> Context:
        return self

    def __exit__(self, *exc: object) -> None:
        self.destroy()


def create_instance(validation: bool, extensions: Sequence[str]) -> tuple[object, list]:
    # The driver is chosen before the loader's first scan (which loads a driver library);
    # a window chooses it earlier still, before GLFW's own scan (window.WindowApp).
    driver.select()
    layers: list[str] = []
    exts = list(extensions)
    keep: list = []
    next_info = None
    if validation:
        if not _layer_available(VALIDATION_LAYER):
            raise DeviceError(
                f"validation was requested but {VALIDATION_LAYER} is not installed: "
                "install the Debian package 'vulkan-validationlayers'"
            )
        layers.append(VALIDATION_LAYER)
        exts.append(DEBUG_UTILS)
        # Chained so that instance creation and destruction are checked too.
        next_info = _messenger_info()
        keep.append(next_info)
    app = vk.VkApplicationInfo(
        pApplicationName="vkengine",
        applicationVersion=1,
        pEngineName="vkengine",
        engineVersion=1,
        apiVersion=vk.VK_MAKE_VERSION(1, 2, 0),
    )
    info = vk.VkInstanceCreateInfo(
        pNext=next_info,
        pApplicationInfo=app,
        enabledLayerCount=len(layers),
        ppEnabledLayerNames=layers or None,
        enabledExtensionCount=len(exts),
        ppEnabledExtensionNames=exts or None,
    )
    keep += [app, info, layers, exts]
    # What the loader says while it fails (a manifest it cannot parse...) is in the one
    # line below, not echoed: held back until the instance exists.
    seen, echo = len(validation_log.messages), validation_log.echo
    validation_log.echo = False
    try:
        instance = vk.vkCreateInstance(info, None)
    except vk.VkErrorExtensionNotPresent:
        del validation_log.messages[seen:]
        raise DeviceError(
            f"the Vulkan loader lacks an instance extension among {exts}: "
            "install 'mesa-vulkan-drivers' (and a display for windowed mode)"
        ) from None
    except Exception as exc:
        if not is_vulkan_error(exc):
            raise
        del validation_log.messages[seen:]
        raise DeviceError(no_driver(f"vkCreateInstance: {_failure(exc)}")) from None
    finally:
        validation_log.echo = echo
    if echo:
        for text in validation_log.messages[seen:]:
            print(f"vkengine: validation: {text}", file=sys.stderr, flush=True)
    return instance, keep


def _check_size(width: int, height: int, what: str, device_name: str,
                limit: tuple[int, int]) -> None:
    if width < 1 or height < 1:
        raise DeviceError(f"{what} {width}x{height}: each side must be at least 1")
    if width > limit[0] or height > limit[1]:
        raise DeviceError(f"{what} {width}x{height} is larger than {device_name} "
                          f"renders into (at most {limit[0]}x{limit[1]})")


def check_size_before_opening(width: int, height: int, what: str,
                              device: str | None = None) -> None:
    """``Context.check_target_size`` for the device ``create_context(device)`` would pick,
    read from a bare instance (for a window, whose context comes after its size)."""
    instance, _keep = create_instance(False, [])
    try:
        chosen = choose_device(list_devices(instance),
                               device or os.environ.get("VKENGINE_DEVICE") or None)
        lim = vk.vkGetPhysicalDeviceProperties(chosen.handle).limits
        limit = (min(lim.maxImageDimension2D, lim.maxFramebufferWidth),
                 min(lim.maxImageDimension2D, lim.maxFramebufferHeight))
    finally:
        vk.vkDestroyInstance(instance, None)
    _check_size(width, height, what, chosen.name, limit)


def list_devices(instance: object) -> list[DeviceInfo]:
    """Every physical device the loader reports, in the loader's order."""
    try:
        handles = vk.vkEnumeratePhysicalDevices(instance)
    except vk.VkError:
        return []
    out = []
    for i, h in enumerate(handles):
        props = vk.vkGetPhysicalDeviceProperties(h)
        out.append(DeviceInfo(h, _text(props.deviceName), props.deviceType, i))
    return out


def choose_device(devices: list[DeviceInfo], wanted: str | None) -> DeviceInfo:
    """The device named by ``wanted``, else the best.

    ``wanted`` is an index (all digits: never matched against names, so ``5`` is not
    "LLVM 15") or a case-insensitive part of a device's name.
    """
    if not devices:
        raise DeviceError(no_driver())
    wanted = (wanted or "").strip()
    if wanted:
        names = ", ".join(f"{d.index}: {d.name}" for d in devices)
        if wanted.isascii() and wanted.isdigit():
            if int(wanted) < len(devices):
                return devices[int(wanted)]
            raise DeviceError(f"no Vulkan device with index {int(wanted)} "
                              f"({len(devices)} found); available: {names}")
        matches = [d for d in devices if wanted.lower() in d.name.lower()]
        if not matches:
            from generator.errors import quote  # only on this error path

            raise DeviceError(f"no Vulkan device matches {quote(wanted)}; "
                              f"available: {names}")
        return matches[0]
    return min(devices, key=lambda d: (_TYPE_RANK.get(d.kind, 9), d.index))


def _graphics_family(phys: object, supports_present: Callable[[int], bool] | None) -> int:
    families = vk.vkGetPhysicalDeviceQueueFamilyProperties(phys)
    for i, fam in enumerate(families):
        if fam.queueFlags & vk.VK_QUEUE_GRAPHICS_BIT and (
            supports_present is None or supports_present(i)
        ):
            return i
    raise DeviceError("the Vulkan device has no graphics queue that can present")


def create_context(
    device: str | None = None,
    validation: bool | None = None,
    instance_extensions: Sequence[str] = (),
    surface_factory: Callable[[object], object] | None = None,
    optional_extensions: Sequence[str] = (),
) -> tuple[Context, object]:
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
    messenger = None
    # The surface is the caller's on success; only a failure here destroys it.
    surface_guard = DeletionQueue()
    with deletions.guard(), surface_guard.guard():
        deletions.push(lambda: vk.vkDestroyInstance(instance, None))
        if validation:
            create = vk.vkGetInstanceProcAddr(instance, "vkCreateDebugUtilsMessengerEXT")
            destroy_messenger = vk.vkGetInstanceProcAddr(
                instance, "vkDestroyDebugUtilsMessengerEXT"
            )
            minfo = _messenger_info()
            keep.append(minfo)
            messenger = create(instance, minfo, None)
            deletions.push(lambda: destroy_messenger(instance, messenger, None))
        chosen = choose_device(list_devices(instance), wanted)
        phys = chosen.handle
        supports_present = None
        if surface_factory is not None:
            surface = surface_factory(instance)
            surface_guard.push(lambda: _destroy_surface(instance, surface))
            get_support = vk.vkGetInstanceProcAddr(
                instance, "vkGetPhysicalDeviceSurfaceSupportKHR"
            )

            def supports_present(i: int) -> bool:
                return bool(get_support(phys, i, surface))

        family = _graphics_family(phys, supports_present)
        props = vk.vkGetPhysicalDeviceProperties(phys)
        counts = (
            props.limits.framebufferColorSampleCounts & props.limits.framebufferDepthSampleCounts
        )
        # VkSampleCountFlagBits: the bit's value is the count (1, 2, 4 ... 64).
        sample_counts = tuple(1 << b for b in range(7) if counts & (1 << b)) or (1,)
        max_samples = max(s for s in sample_counts if s <= 8)
        features = vk.vkGetPhysicalDeviceFeatures(phys)
        non_solid = bool(features.fillModeNonSolid)
        mem = vk.vkGetPhysicalDeviceMemoryProperties(phys)
        memory_types = [
            (mem.memoryTypes[i].propertyFlags, mem.memoryTypes[i].heapIndex)
            for i in range(mem.memoryTypeCount)
        ]
        device_exts = ["VK_KHR_swapchain"] if surface_factory is not None else []
        have = _device_extensions(phys)
        device_exts += [e for e in optional_extensions if e in have]
        line_features = _bresenham_features(phys, have)
        if line_features is not None:
            device_exts.append(LINE_RASTERIZATION)
            keep.append(line_features)
        queue_info = vk.VkDeviceQueueCreateInfo(
            queueFamilyIndex=family, queueCount=1, pQueuePriorities=[1.0]
        )
        enabled = vk.VkPhysicalDeviceFeatures(fillModeNonSolid=vk.VK_TRUE if non_solid else 0)
        dinfo = vk.VkDeviceCreateInfo(
            pNext=line_features,
            queueCreateInfoCount=1,
            pQueueCreateInfos=[queue_info],
            enabledExtensionCount=len(device_exts),
            ppEnabledExtensionNames=device_exts or None,
            pEnabledFeatures=enabled,
        )
        try:
            dev = vk.vkCreateDevice(phys, dinfo, None)
        except Exception as exc:
            if not is_vulkan_error(exc):
                raise
            raise DeviceError(f"{chosen.name}: cannot create the Vulkan device "
                              f"(vkCreateDevice: {_failure(exc)}), driver from "
                              f"{driver.driver_setting()}") from None
        deletions.push(lambda: vk.vkDestroyDevice(dev, None))
        ctx = Context(
            instance=instance,
            physical_device=phys,
            device=dev,
            queue=vk.vkGetDeviceQueue(dev, family, 0),
            queue_family=family,
            info=chosen,
            validation=validation,
            max_samples=max_samples,
            memory_types=memory_types,
            non_solid_fill=non_solid,
            bresenham_lines=line_features is not None,
            sample_counts=sample_counts,
            max_image_dimension=int(props.limits.maxImageDimension2D),
            max_framebuffer=(int(props.limits.maxFramebufferWidth),
                             int(props.limits.maxFramebufferHeight)),
            messenger=messenger,
            extensions=frozenset(device_exts),
            timestamp_bits=int(vk.vkGetPhysicalDeviceQueueFamilyProperties(phys)[family]
                               .timestampValidBits),
            _keep=keep,
            deletions=deletions,
        )
        ctx.command_pool = deletions.adopt(CommandPool.create(ctx, family))
        cache = vk.vkCreatePipelineCache(dev, vk.VkPipelineCacheCreateInfo(), None)
        deletions.push(lambda: vk.vkDestroyPipelineCache(dev, cache, None))
        ctx.pipeline_cache = cache
    return ctx, surface


def _device_extensions(phys: object) -> set[str]:
    return {_text(e.extensionName) for e in
            vk.vkEnumerateDeviceExtensionProperties(phys, None)}


def _bresenham_features(phys: object, names: set[str]) -> object | None:
    """Feature struct enabling Bresenham lines, or None where the device lacks them.

    OpenGL draws aliased lines one pixel per major-axis step (the course's axes and
    wireframes); Vulkan's default parallelogram lines differ by a pixel here and there.
    """
    if LINE_RASTERIZATION not in names:
        return None
    query = vk.VkPhysicalDeviceLineRasterizationFeaturesEXT()
    vk.vkGetPhysicalDeviceFeatures2(phys, vk.VkPhysicalDeviceFeatures2(pNext=query))
    if not query.bresenhamLines:
        return None
    return vk.VkPhysicalDeviceLineRasterizationFeaturesEXT(bresenhamLines=vk.VK_TRUE)


def _destroy_surface(instance: object, surface: object) -> None:
    vk.vkGetInstanceProcAddr(instance, "vkDestroySurfaceKHR")(instance, surface, None)


__all__ = [
    "NO_DRIVER",
    "Context",
    "DeviceInfo",
    "choose_device",
    "create_context",
    "lib",
    "list_devices",
    "validation_log",
    "validation_requested",
]
