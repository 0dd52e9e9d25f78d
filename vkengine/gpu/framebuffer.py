"""Framebuffers: image views bound to a render pass at one size."""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

from .handles import DeviceHandle
from .vk import CData, vk

if TYPE_CHECKING:
    from .context import Context


class Framebuffer(DeviceHandle):
    """A ``VkFramebuffer`` of ``width`` x ``height``."""

    DESTROY = "vkDestroyFramebuffer"

    def __init__(self, ctx: Context, handle: CData, width: int, height: int) -> None:
        super().__init__(ctx, handle)
        self.width, self.height = width, height

    @classmethod
    def create(cls, ctx: Context, render_pass: CData, views: Sequence[CData], width: int,
               height: int) -> Framebuffer:
        """Over ``views`` (in the render pass's attachment order), one layer."""
        info = vk.VkFramebufferCreateInfo(renderPass=render_pass, attachmentCount=len(views),
                                          pAttachments=list(views), width=width,
                                          height=height, layers=1)
        return cls(ctx, vk.vkCreateFramebuffer(ctx.device, info, None), width, height)


__all__ = ["Framebuffer"]
