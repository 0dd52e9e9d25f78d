"""The window's swapchain: images, views and raw acquire/present entry points."""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

from ..errors import EngineError
from ..modes import PresentMode
from .context import Context
from .image import COLOR, create_view
from .vk import CData, VkImage, VkImageView, check, ffi, lib, result_name, vk

if TYPE_CHECKING:  # xshm.py is imported only where the window uses it
    from .xshm import Segment, XShm

PRESENT_MODES: dict[PresentMode, int] = {
    "fifo": vk.VK_PRESENT_MODE_FIFO_KHR,
    "mailbox": vk.VK_PRESENT_MODE_MAILBOX_KHR,
    "immediate": vk.VK_PRESENT_MODE_IMMEDIATE_KHR,
}
# Swapchain images to ask for instead of minImageCount + 1 (clamped to the surface's range).
IMAGES_VAR = "VKENGINE_SWAPCHAIN_IMAGES"
# Unorm, like the offscreen target, so window and PNG show the same pixel values.
PREFERRED_FORMATS = (vk.VK_FORMAT_B8G8R8A8_UNORM, vk.VK_FORMAT_R8G8B8A8_UNORM)


def _device_fn(ctx: Context, name: str) -> CData:
    """A raw device-level function pointer (no wrapper cost in the frame loop)."""
    ptr = lib.vkGetDeviceProcAddr(ctx.device, name.encode())
    if ptr == ffi.NULL:
        raise EngineError(f"the Vulkan device lacks {name}")
    return ffi.cast(f"PFN_{name}", ptr)


@dataclass
class SwapchainFns:
    acquire: CData
    present: CData
    create: CData
    destroy: CData
    get_images: CData

    @classmethod
    def load(cls, ctx: Context) -> SwapchainFns:
        return cls(*(_device_fn(ctx, n) for n in (
            "vkAcquireNextImageKHR", "vkQueuePresentKHR", "vkCreateSwapchainKHR",
            "vkDestroySwapchainKHR", "vkGetSwapchainImagesKHR")))


@dataclass
class Swapchain:
    """One generation of swapchain images; recreate it on resize."""

    ctx: Context
    fns: SwapchainFns
    handle: CData
    format: int
    width: int
    height: int
    images: list[VkImage] = field(default_factory=list)
    views: list[VkImageView] = field(default_factory=list)
    present_mode: int = vk.VK_PRESENT_MODE_FIFO_KHR

    def destroy(self) -> None:
        if self.handle is None:
            return
        for v in self.views:
            vk.vkDestroyImageView(self.ctx.device, v, None)
        self.views = []
        self.fns.destroy(self.ctx.device, self.handle, ffi.NULL)
        self.handle = None


def surface_format(ctx: Context, surface: CData) -> int:
    get = vk.vkGetInstanceProcAddr(ctx.instance, "vkGetPhysicalDeviceSurfaceFormatsKHR")
    formats = [f.format for f in get(ctx.physical_device, surface)]
    for want in PREFERRED_FORMATS:
        if want in formats:
            return int(want)
    return int(formats[0])


def surface_extent(ctx: Context, surface: CData) -> tuple[CData, int, int]:
    """(capabilities, width, height) the surface reports now; (…, 0, 0) when minimised."""
    get = vk.vkGetInstanceProcAddr(ctx.instance, "vkGetPhysicalDeviceSurfaceCapabilitiesKHR")
    caps = get(ctx.physical_device, surface)
    return caps, caps.currentExtent.width, caps.currentExtent.height


def image_count(default: int, low: int, high: int | None) -> int:
    """``default`` images, or ``VKENGINE_SWAPCHAIN_IMAGES`` where set (a measuring knob:
    benchmarks/bench_window.py --images), kept within ``low`` .. ``high`` (None: no
    upper bound). Anything but ASCII digits is not a count; a longer one than 9 digits is
    taken as 999,999,999 (int() refuses some digits, "²", and over 4,300 of them)."""
    wanted = os.environ.get(IMAGES_VAR, "")
    if wanted.isascii() and wanted.isdigit():
        count = max(int(wanted) if len(wanted) <= 9 else 999_999_999, low)
    else:
        count = default
    return count if high is None else min(count, high)


def create_swapchain(ctx: Context, fns: SwapchainFns, surface: CData, fmt: int, width: int,
                     height: int, mode: PresentMode, old: Swapchain | None = None) -> Swapchain:
    caps, cw, ch = surface_extent(ctx, surface)
    if cw != 0xFFFFFFFF:  # the surface dictates the size
        width, height = cw, ch
    width = min(max(width, caps.minImageExtent.width), caps.maxImageExtent.width)
    height = min(max(height, caps.minImageExtent.height), caps.maxImageExtent.height)
    get_modes = vk.vkGetInstanceProcAddr(ctx.instance,
                                         "vkGetPhysicalDeviceSurfacePresentModesKHR")
    modes = list(get_modes(ctx.physical_device, surface))
    present = PRESENT_MODES[mode] if PRESENT_MODES[mode] in modes else \
        vk.VK_PRESENT_MODE_FIFO_KHR
    count = image_count(caps.minImageCount + 1, caps.minImageCount,
                        caps.maxImageCount or None)
    usage = vk.VK_IMAGE_USAGE_COLOR_ATTACHMENT_BIT
    if caps.supportedUsageFlags & vk.VK_IMAGE_USAGE_TRANSFER_SRC_BIT:
        usage |= vk.VK_IMAGE_USAGE_TRANSFER_SRC_BIT   # screenshots read the image back
    info = vk.VkSwapchainCreateInfoKHR(
        surface=surface, minImageCount=count, imageFormat=fmt,
        imageColorSpace=vk.VK_COLOR_SPACE_SRGB_NONLINEAR_KHR,
        imageExtent=vk.VkExtent2D(width=width, height=height), imageArrayLayers=1,
        imageUsage=usage, imageSharingMode=vk.VK_SHARING_MODE_EXCLUSIVE,
        preTransform=caps.currentTransform,
        compositeAlpha=vk.VK_COMPOSITE_ALPHA_OPAQUE_BIT_KHR, presentMode=present,
        clipped=vk.VK_TRUE, oldSwapchain=old.handle if old is not None else None)
    out = ffi.new("VkSwapchainKHR*")
    result = fns.create(ctx.device, ffi.addressof(info), ffi.NULL, out)
    if result != vk.VK_SUCCESS:
        raise EngineError(f"cannot create the swapchain with {count} images "
                          f"({result_name(result)})")
    handle = out[0]
    n = ffi.new("uint32_t*")
    fns.get_images(ctx.device, handle, n, ffi.NULL)
    arr = ffi.new("VkImage[]", n[0])
    fns.get_images(ctx.device, handle, n, arr)
    images = [arr[i] for i in range(n[0])]
    views = [create_view(ctx, img, fmt, COLOR) for img in images]
    return Swapchain(ctx, fns, handle, fmt, width, height, images, views, present)


HOST_MEMORY = "VK_EXT_external_memory_host"
_HOST_ALLOCATION = vk.VK_EXTERNAL_MEMORY_HANDLE_TYPE_HOST_ALLOCATION_BIT_EXT
# What the X server reads, per (depth, bits per pixel) of the window (xshm.PIXEL_LAYOUTS,
# little-endian): 0x00RRGGBB words, or 16-bit 5-6-5 words, red in the top bits.
SHM_FORMATS: dict[tuple[int, int], int] = {(24, 32): vk.VK_FORMAT_B8G8R8A8_UNORM,
                                           (16, 16): vk.VK_FORMAT_R5G6B5_UNORM_PACK16}
SHM_FORMAT = SHM_FORMATS[24, 32]


def shm_format(ctx: Context, xshm: XShm) -> int:
    """The image format for ``xshm``'s window; ``XShmUnavailable`` where the device cannot
    render it into linear images."""
    from .xshm import XShmUnavailable

    fmt = SHM_FORMATS[xshm.depth, xshm.bits_per_pixel]
    if not _renders_linear(ctx, fmt):
        raise XShmUnavailable(f"the device cannot render the window's {xshm.depth}-bit "
                              "pixels into linear images")
    return fmt


@dataclass
class ShmImage:
    """A linear image whose memory is a shared-memory segment the X server reads."""

    handle: CData
    memory: CData
    segment: Segment
    offset: int          # byte of the first pixel in the segment
    stride_px: int       # pixels from one row to the next


@dataclass
class ShmSwapchain:
    """Swapchain-like images for ``xshm.XShm``: the frame is rendered into memory the X
    server maps, so presenting is one small request (the fields of ``Swapchain`` that
    ``Targets`` reads)."""

    ctx: Context
    format: int
    width: int
    height: int
    images: list[VkImage] = field(default_factory=list)
    views: list[VkImageView] = field(default_factory=list)
    shm: list[ShmImage] = field(default_factory=list)   # per image

    def destroy(self) -> None:
        dev = self.ctx.device
        for v in self.views:
            vk.vkDestroyImageView(dev, v, None)
        for img in self.shm:
            vk.vkDestroyImage(dev, img.handle, None)
            self.ctx.allocator.free_memory(img.memory)   # counted with the device's
            img.memory = None
            img.segment.close()
        self.views, self.shm, self.images = [], [], []


def host_memory_supported(ctx: Context) -> bool:
    """Whether ``ctx`` can render into shared memory: VK_EXT_external_memory_host enabled
    and linear BGRA colour attachments."""
    return HOST_MEMORY in ctx.extensions and _renders_linear(ctx, SHM_FORMAT)


def _renders_linear(ctx: Context, fmt: int) -> bool:
    """Whether ``ctx`` renders into linear images of format ``fmt``."""
    props = vk.vkGetPhysicalDeviceFormatProperties(ctx.physical_device, fmt)
    return bool(props.linearTilingFeatures & vk.VK_FORMAT_FEATURE_COLOR_ATTACHMENT_BIT)


def _host_alignment(ctx: Context) -> int:
    props = vk.VkPhysicalDeviceExternalMemoryHostPropertiesEXT()
    vk.vkGetPhysicalDeviceProperties2(ctx.physical_device,
                                      vk.VkPhysicalDeviceProperties2(pNext=props))
    return max(int(props.minImportedHostPointerAlignment), 1)


def create_shm_swapchain(ctx: Context, xshm: XShm, fmt: int, width: int, height: int,
                         count: int = 3) -> ShmSwapchain:
    """``count`` images of ``width`` x ``height`` in format ``fmt`` (``shm_format``) in
    shared memory attached to ``xshm``'s server. Raises ``xshm.XShmUnavailable`` when the
    memory cannot be shared."""
    sc = ShmSwapchain(ctx, fmt, width, height)
    try:
        for _ in range(count):
            _add_image(ctx, xshm, sc)
    except BaseException:
        sc.destroy()
        raise
    return sc


def _add_image(ctx: Context, xshm: XShm, sc: ShmSwapchain) -> None:
    dev = ctx.device
    external = vk.VkExternalMemoryImageCreateInfo(handleTypes=_HOST_ALLOCATION)
    info = vk.VkImageCreateInfo(
        pNext=external, imageType=vk.VK_IMAGE_TYPE_2D, format=sc.format,
        extent=vk.VkExtent3D(width=sc.width, height=sc.height, depth=1), mipLevels=1,
        arrayLayers=1, samples=vk.VK_SAMPLE_COUNT_1_BIT, tiling=vk.VK_IMAGE_TILING_LINEAR,
        usage=vk.VK_IMAGE_USAGE_COLOR_ATTACHMENT_BIT | vk.VK_IMAGE_USAGE_TRANSFER_SRC_BIT,
        sharingMode=vk.VK_SHARING_MODE_EXCLUSIVE, initialLayout=vk.VK_IMAGE_LAYOUT_UNDEFINED)
    handle = vk.vkCreateImage(dev, info, None)
    req = vk.vkGetImageMemoryRequirements(dev, handle)
    layout = vk.vkGetImageSubresourceLayout(
        dev, handle, vk.VkImageSubresource(aspectMask=COLOR, mipLevel=0, arrayLayer=0))
    align = max(_host_alignment(ctx), int(req.alignment))
    size = -(-int(req.size) // align) * align
    try:
        segment = xshm.segment(size)
    except BaseException:
        vk.vkDestroyImage(dev, handle, None)
        raise
    size_px = xshm.bits_per_pixel // 8
    img = ShmImage(handle, None, segment, int(layout.offset),
                   int(layout.rowPitch) // size_px)
    sc.shm.append(img)   # destroyed with the swapchain from here on
    if layout.rowPitch % size_px or img.stride_px > 0xFFFF:
        raise EngineError(f"unusable linear image layout (row pitch {layout.rowPitch})")
    # Raw: the binding's wrapper leaves the output struct's sType unset.
    get_props = _device_fn(ctx, "vkGetMemoryHostPointerPropertiesEXT")
    pointer = ffi.cast("void*", segment.address)
    props = ffi.new("VkMemoryHostPointerPropertiesEXT*")
    props.sType = vk.VK_STRUCTURE_TYPE_MEMORY_HOST_POINTER_PROPERTIES_EXT
    check(get_props(dev, _HOST_ALLOCATION, pointer, props),
          "vkGetMemoryHostPointerPropertiesEXT")
    index = ctx.memory_type(req.memoryTypeBits & props.memoryTypeBits,
                            vk.VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT)
    imported = vk.VkImportMemoryHostPointerInfoEXT(handleType=_HOST_ALLOCATION,
                                                   pHostPointer=pointer)
    # Imported memory is the image's own (no block can hold it), counted by the allocator.
    img.memory = ctx.allocator.allocate_memory(vk.VkMemoryAllocateInfo(
        pNext=imported, allocationSize=size, memoryTypeIndex=index), "a window image")
    vk.vkBindImageMemory(dev, handle, img.memory, 0)
    sc.images.append(handle)
    sc.views.append(create_view(ctx, handle, sc.format, COLOR))
