"""Images: render targets (colour, depth, multisampled) and mipmapped textures.

An image's memory is a range of one of the device's blocks (allocator.py), or memory of
its own where the driver prefers that. Every image is counted in a ``tally.Tally`` (the
one passed, else its context's) while it lives.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .context import Context
from .memory import create_buffer
from .suballocator import OPTIMAL, Allocation
from .tally import Tally
from .vk import CData, VkBuffer, VkImage, VkImageView, VkSampler, vk

COLOR = vk.VK_IMAGE_ASPECT_COLOR_BIT
DEPTH = vk.VK_IMAGE_ASPECT_DEPTH_BIT


@dataclass
class Image:
    """A 2D ``VkImage`` bound to ``allocation`` and one view over all its mip levels."""

    ctx: Context
    handle: VkImage
    allocation: Allocation | None
    view: VkImageView
    format: int
    width: int
    height: int
    mip_levels: int = 1
    samples: int = 1
    aspect: int = COLOR
    tally: Tally | None = None   # where it is counted while alive (create_image sets it)

    def destroy(self) -> None:
        if self.handle is None:
            return
        dev = self.ctx.device
        vk.vkDestroyImageView(dev, self.view, None)
        vk.vkDestroyImage(dev, self.handle, None)
        self.handle = VkImage(None)   # VK_NULL_HANDLE: destroyed
        allocation, self.allocation = self.allocation, None
        self.ctx.allocator.free(allocation)
        if self.tally is not None:
            self.tally.add(images=-1)

    def __enter__(self) -> Image:
        return self

    def __exit__(self, *exc: object) -> None:
        self.destroy()


def create_view(ctx: Context, image: VkImage, fmt: int, aspect: int, mips: int = 1
                ) -> VkImageView:
    rng = vk.VkImageSubresourceRange(aspectMask=aspect, baseMipLevel=0, levelCount=mips,
                                     baseArrayLayer=0, layerCount=1)
    info = vk.VkImageViewCreateInfo(image=image, viewType=vk.VK_IMAGE_VIEW_TYPE_2D, format=fmt,
                                    subresourceRange=rng)
    return VkImageView(vk.vkCreateImageView(ctx.device, info, None))


def create_image(ctx: Context, width: int, height: int, fmt: int, usage: int,
                 aspect: int = COLOR, samples: int = 1, mip_levels: int = 1,
                 tally: Tally | None = None) -> Image:
    """A device-local, optimally tiled image in ``UNDEFINED`` layout, counted in ``tally``
    (default: ``ctx.tally``) until destroyed."""
    info = vk.VkImageCreateInfo(
        imageType=vk.VK_IMAGE_TYPE_2D, format=fmt,
        extent=vk.VkExtent3D(width=width, height=height, depth=1),
        mipLevels=mip_levels, arrayLayers=1, samples=samples,
        tiling=vk.VK_IMAGE_TILING_OPTIMAL, usage=usage,
        sharingMode=vk.VK_SHARING_MODE_EXCLUSIVE,
        initialLayout=vk.VK_IMAGE_LAYOUT_UNDEFINED,
    )
    dev = ctx.device
    handle = vk.vkCreateImage(dev, info, None)
    allocation = None
    try:
        allocation = ctx.allocator.allocate_image(handle, "device", OPTIMAL)
        vk.vkBindImageMemory(dev, handle, allocation.memory, allocation.offset)
        view = create_view(ctx, handle, fmt, aspect, mip_levels)
    except BaseException:
        # Out of memory, typically: nothing half-made may outlive the error.
        vk.vkDestroyImage(dev, handle, None)
        ctx.allocator.free(allocation)
        raise
    owner = ctx.tally if tally is None else tally
    image = Image(ctx, handle, allocation, view, fmt, width, height, mip_levels, samples, aspect,
                  owner)
    owner.add(images=1)
    return image


def barrier(cmd: CData, image: VkImage, old: int, new: int, src_access: int, dst_access: int,
            src_stage: int, dst_stage: int, aspect: int = COLOR, base_mip: int = 0,
            mips: int = 1) -> None:
    rng = vk.VkImageSubresourceRange(aspectMask=aspect, baseMipLevel=base_mip, levelCount=mips,
                                     baseArrayLayer=0, layerCount=1)
    b = vk.VkImageMemoryBarrier(
        srcAccessMask=src_access, dstAccessMask=dst_access, oldLayout=old, newLayout=new,
        srcQueueFamilyIndex=vk.VK_QUEUE_FAMILY_IGNORED,
        dstQueueFamilyIndex=vk.VK_QUEUE_FAMILY_IGNORED, image=image, subresourceRange=rng,
    )
    vk.vkCmdPipelineBarrier(cmd, src_stage, dst_stage, 0, 0, None, 0, None, 1, [b])


def copy_to_buffer(cmd: CData, image: VkImage, buffer: VkBuffer, width: int,
                   height: int) -> None:
    """Record a copy of mip 0 of a colour image in TRANSFER_SRC layout into ``buffer``."""
    region = vk.VkBufferImageCopy(
        bufferOffset=0, bufferRowLength=0, bufferImageHeight=0,
        imageSubresource=vk.VkImageSubresourceLayers(aspectMask=COLOR, mipLevel=0,
                                                     baseArrayLayer=0, layerCount=1),
        imageOffset=vk.VkOffset3D(x=0, y=0, z=0),
        imageExtent=vk.VkExtent3D(width=width, height=height, depth=1))
    vk.vkCmdCopyImageToBuffer(cmd, image, vk.VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL, buffer, 1,
                              [region])


def mip_count(width: int, height: int) -> int:
    return int(np.floor(np.log2(max(width, height)))) + 1


def create_texture(ctx: Context, rgba: np.ndarray, tally: Tally | None = None) -> Image:
    """A sampled RGBA8 texture with a full mip chain built by linear blits, counted in
    ``tally`` as ``create_image``'s.

    ``rgba``: (H, W, 4) uint8, row 0 at the top of the picture (v = 0).
    """
    h, w = rgba.shape[:2]
    fmt = vk.VK_FORMAT_R8G8B8A8_UNORM
    props = vk.vkGetPhysicalDeviceFormatProperties(ctx.physical_device, fmt)
    can_blit = bool(props.optimalTilingFeatures
                    & vk.VK_FORMAT_FEATURE_SAMPLED_IMAGE_FILTER_LINEAR_BIT)
    mips = mip_count(w, h) if can_blit else 1
    usage = (vk.VK_IMAGE_USAGE_SAMPLED_BIT | vk.VK_IMAGE_USAGE_TRANSFER_DST_BIT
             | vk.VK_IMAGE_USAGE_TRANSFER_SRC_BIT)
    tex = create_image(ctx, w, h, fmt, usage, mip_levels=mips, tally=tally)
    try:
        _upload(ctx, tex, rgba)
    except BaseException:
        tex.destroy()
        raise
    return tex


def _upload(ctx: Context, tex: Image, rgba: np.ndarray) -> None:
    """Copy ``rgba`` into mip 0 of ``tex`` and build the other levels from it."""
    w, h, mips = tex.width, tex.height, tex.mip_levels
    T = vk.VK_PIPELINE_STAGE_TRANSFER_BIT
    with create_buffer(ctx, rgba.nbytes, vk.VK_BUFFER_USAGE_TRANSFER_SRC_BIT,
                       use="upload") as staging:
        staging.write(rgba)

        def record(cmd: CData) -> None:
            barrier(cmd, tex.handle, vk.VK_IMAGE_LAYOUT_UNDEFINED,
                    vk.VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL, 0, vk.VK_ACCESS_TRANSFER_WRITE_BIT,
                    vk.VK_PIPELINE_STAGE_TOP_OF_PIPE_BIT, T, mips=mips)
            region = vk.VkBufferImageCopy(
                bufferOffset=0, bufferRowLength=0, bufferImageHeight=0,
                imageSubresource=vk.VkImageSubresourceLayers(aspectMask=COLOR, mipLevel=0,
                                                             baseArrayLayer=0, layerCount=1),
                imageOffset=vk.VkOffset3D(x=0, y=0, z=0),
                imageExtent=vk.VkExtent3D(width=w, height=h, depth=1),
            )
            vk.vkCmdCopyBufferToImage(cmd, staging.handle, tex.handle,
                                      vk.VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL, 1, [region])
            _record_mipmaps(cmd, tex)

        ctx.submit_once(record)


def _record_mipmaps(cmd: CData, tex: Image) -> None:
    """Each level from the one above; every level ends in SHADER_READ_ONLY_OPTIMAL."""
    T = vk.VK_PIPELINE_STAGE_TRANSFER_BIT
    F = vk.VK_PIPELINE_STAGE_FRAGMENT_SHADER_BIT
    DST = vk.VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL
    SRC = vk.VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL
    READ = vk.VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL
    W, R = vk.VK_ACCESS_TRANSFER_WRITE_BIT, vk.VK_ACCESS_TRANSFER_READ_BIT
    S = vk.VK_ACCESS_SHADER_READ_BIT
    w, h = tex.width, tex.height
    for level in range(1, tex.mip_levels):
        barrier(cmd, tex.handle, DST, SRC, W, R, T, T, base_mip=level - 1)
        nw, nh = max(w // 2, 1), max(h // 2, 1)
        blit = vk.VkImageBlit(
            srcSubresource=vk.VkImageSubresourceLayers(aspectMask=COLOR, mipLevel=level - 1,
                                                       baseArrayLayer=0, layerCount=1),
            srcOffsets=[vk.VkOffset3D(x=0, y=0, z=0), vk.VkOffset3D(x=w, y=h, z=1)],
            dstSubresource=vk.VkImageSubresourceLayers(aspectMask=COLOR, mipLevel=level,
                                                       baseArrayLayer=0, layerCount=1),
            dstOffsets=[vk.VkOffset3D(x=0, y=0, z=0), vk.VkOffset3D(x=nw, y=nh, z=1)],
        )
        vk.vkCmdBlitImage(cmd, tex.handle, SRC, tex.handle, DST, 1, [blit],
                          vk.VK_FILTER_LINEAR)
        barrier(cmd, tex.handle, SRC, READ, R, S, T, F, base_mip=level - 1)
        w, h = nw, nh
    barrier(cmd, tex.handle, DST, READ, W, S, T, F, base_mip=tex.mip_levels - 1)


def create_sampler(ctx: Context, mip_levels: int = 1000) -> VkSampler:
    """Trilinear, repeating, as the course's textures expect (all mip levels by default)."""
    rep = vk.VK_SAMPLER_ADDRESS_MODE_REPEAT
    info = vk.VkSamplerCreateInfo(
        magFilter=vk.VK_FILTER_LINEAR, minFilter=vk.VK_FILTER_LINEAR,
        mipmapMode=vk.VK_SAMPLER_MIPMAP_MODE_LINEAR, addressModeU=rep, addressModeV=rep,
        addressModeW=rep, minLod=0.0, maxLod=float(mip_levels),
    )
    return VkSampler(vk.vkCreateSampler(ctx.device, info, None))


__all__ = ["COLOR", "DEPTH", "Image", "barrier", "copy_to_buffer", "create_image",
           "create_sampler",
           "create_texture", "create_view", "mip_count"]
