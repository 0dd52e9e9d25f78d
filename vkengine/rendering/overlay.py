"""The window's on-screen text: a bitmap-font atlas and one textured, blended draw.

The atlas (``vkengine/assets/font_5x7.png``, made by ``vkengine/assets/make_font.py``)
holds 5x7 glyphs in 6x8 cells. ``layout_text`` turns lines of text into pixel-aligned quads
(two triangles each, clip coordinates) over a translucent panel; ``Overlay`` draws them in
a render pass of its own that loads the finished frame and draws on top of it, so the
scene's render pass and pipelines stay exactly as they are offscreen: the overlay is in
window screenshots and never in ``--output`` renders.
"""

from __future__ import annotations

import numpy as np

from ..assets import make_font as font
from ..gpu import descriptors as ds
from ..gpu.context import Context
from ..gpu.framebuffer import Framebuffer
from ..gpu.image import create_sampler, create_texture
from ..gpu.lifetime import DeletionQueue
from ..gpu.memory import create_buffer
from ..gpu.pipeline import PipelineDesc, PipelineLayout, VertexFormat, create_pipeline
from ..gpu.vk import CData, ffi, lib, vk
from ..scene.images import read_image
from .frame import FrameData, OverlayFrame

# Per vertex: clip-space x, y; atlas texel u, v; colour r, g, b, a (float32 each).
OVERLAY_FORMAT = VertexFormat((2, 2, 4))
TEXT = (1.0, 1.0, 1.0, 1.0)
ERROR = (1.0, 0.35, 0.3, 1.0)
PANEL = (0.0, 0.0, 0.0, 0.6)
MARGIN = 4   # panel padding and distance from the window's corner, in glyph pixels
GRAPHICS = vk.VK_PIPELINE_BIND_POINT_GRAPHICS


def text_scale(width: int) -> int:
    """Screen pixels per font pixel: 1 up to 959 pixels wide, 2 to 1439, then 3."""
    return int(min(max(width // 480, 1), 3))


def layout_text(lines: list[tuple[str, tuple[float, float, float, float]]], width: int,
                height: int, scale: int | None = None) -> np.ndarray:
    """Quads for ``lines`` ((text, rgba) pairs) at the window's top-left corner.

    Returns (6 * (1 + glyphs), 8) float32 vertices in ``OVERLAY_FORMAT``: the panel first,
    then one quad per visible character. Characters outside 32..126 show as ``?``; text
    past the window's right edge is cut (lines are not wrapped).
    """
    s = text_scale(width) if scale is None else scale
    fits = max((width - 2 * MARGIN * s) // (font.CELL_W * s), 0)   # characters a line
    shown = [(text[:fits], color) for text, color in lines]
    longest = max((len(t) for t, _ in shown), default=0)
    cw, ch = font.CELL_W * s, font.CELL_H * s
    sx, sy = font.cell_origin(font.SOLID)
    # All lines at once: character codes, their row and column, one quad per non-space.
    lengths = np.array([len(t) for t, _ in shown], dtype=np.int64)
    joined = "".join(t for t, _ in shown).encode("ascii", "replace")
    codes = np.frombuffer(joined, dtype=np.uint8).astype(np.int64)
    codes[(codes < 32) | (codes > 126)] = ord("?")
    rows = np.repeat(np.arange(len(shown)), lengths)
    cols = np.arange(codes.size) - np.repeat(np.cumsum(lengths) - lengths, lengths)
    ink = codes != ord(" ")
    codes, rows, cols = codes[ink] - font.FIRST, rows[ink], cols[ink]
    # Per quad: x0, y0 (pixels), size w, h (pixels), u0, v0, du, dv (texels); and colour.
    # The panel comes first and samples the middle of the solid cell (full ink).
    quads = np.empty((1 + codes.size, 8), dtype=np.float32)
    quads[0] = (0, 0, 2 * MARGIN * s + longest * cw, 2 * MARGIN * s + len(shown) * ch,
                sx + 2, sy + 2, 0, 0)
    quads[1:, 0] = MARGIN * s + cols * cw
    quads[1:, 1] = MARGIN * s + rows * ch
    quads[1:, 2:4] = (cw, ch)
    quads[1:, 4] = (codes % font.COLUMNS) * font.CELL_W
    quads[1:, 5] = (codes // font.COLUMNS) * font.CELL_H
    quads[1:, 6:8] = (font.CELL_W, font.CELL_H)
    palette = np.array([PANEL] + [c for _, c in shown], dtype=np.float32).reshape(-1, 4)
    colors = palette[np.concatenate([[0], rows + 1])]
    q = quads[:, None, :]                                              # (Q, 1, 8)
    corners = np.array([(0, 0), (1, 0), (1, 1), (0, 0), (1, 1), (0, 1)],
                       dtype=np.float32)[None]                        # (1, 6, 2)
    out = np.empty((len(q), 6, 8), dtype=np.float32)
    # Vulkan clip space: x right, y down, -1..1 across the window.
    out[..., 0:2] = (q[..., 0:2] + corners * q[..., 2:4]) * (2.0 / np.array(
        [width, height], dtype=np.float32)) - 1.0
    out[..., 2:4] = q[..., 4:6] + corners * q[..., 6:8]
    out[..., 4:8] = colors[:, None, :]
    return out.reshape(-1, 8)


class Overlay:
    """GPU side of the overlay for one colour format; ``record`` draws one text block."""

    def __init__(self, ctx: Context, color_format: int, layout: int) -> None:
        self.ctx = ctx
        self.deletions = DeletionQueue()
        with self.deletions.guard():
            self._build(color_format, layout)

    def _build(self, color_format: int, layout: int) -> None:
        ctx = self.ctx
        dev = ctx.device
        self.render_pass = _load_pass(ctx, color_format, layout)
        self.deletions.push(lambda: vk.vkDestroyRenderPass(dev, self.render_pass, None))
        self.atlas = create_texture(ctx, read_image(font.ATLAS))
        self.deletions.push(self.atlas.destroy)
        self.sampler = create_sampler(ctx, 0)   # unused by texelFetch, required by the type
        self.deletions.push(lambda: vk.vkDestroySampler(dev, self.sampler, None))
        self.set_layout = ds.create_layout(ctx, [ds.SAMPLER], vk.VK_SHADER_STAGE_FRAGMENT_BIT,
                                           immutable_sampler=self.sampler)
        self.deletions.push(
            lambda: vk.vkDestroyDescriptorSetLayout(dev, self.set_layout, None))
        self.pool = ds.create_pool(ctx, 1, {ds.SAMPLER: 1})
        self.deletions.push(lambda: vk.vkDestroyDescriptorPool(dev, self.pool, None))
        dset = ds.allocate_sets(ctx, self.pool, self.set_layout, 1)[0]
        ds.write_image(ctx, dset, self.atlas.view, self.sampler)
        self.set_array = ffi.new("VkDescriptorSet[1]", [dset])
        self.layout = self.deletions.adopt(PipelineLayout.create(ctx, [self.set_layout]))
        desc = PipelineDesc("overlay.vert.spv", "overlay.frag.spv",
                            vertex_format=OVERLAY_FORMAT, cull=vk.VK_CULL_MODE_NONE,
                            depth_write=False, blend=True)
        self.pipeline = create_pipeline(ctx, desc, self.layout.handle, self.render_pass, 1)
        self.deletions.push(lambda: vk.vkDestroyPipeline(dev, self.pipeline, None))
        self._vertex_array = ffi.new("VkBuffer[1]")
        self._zero = ffi.new("VkDeviceSize[1]")
        self._viewport = ffi.new("VkViewport*")
        self._scissor = ffi.new("VkRect2D*")
        self._begin = ffi.new("VkRenderPassBeginInfo*")
        self._begin.sType = vk.VK_STRUCTURE_TYPE_RENDER_PASS_BEGIN_INFO
        self._begin.renderPass = self.render_pass

    def framebuffer(self, view: CData, width: int, height: int) -> Framebuffer:
        """A framebuffer over a swapchain image view for this pass (caller destroys it)."""
        return Framebuffer.create(self.ctx, self.render_pass, [view], width, height)

    def record(self, frame: FrameData, framebuffer: CData, width: int, height: int,
               vertices: np.ndarray) -> None:
        """Draw ``vertices`` (from ``layout_text``) over the frame in ``framebuffer``, into
        ``frame``'s command buffer, from its own vertex buffer (``frame.overlay``; the other
        frame's may still be drawing). Its previous submission must have finished.
        """
        cmd = frame.commands.handle
        part = frame.overlay
        if part is None:
            part = frame.overlay = self.deletions.adopt(OverlayFrame())
        raw = vertices.tobytes()
        buf = part.buffer
        if buf is None or buf.size < len(raw):
            part.destroy()
            buf = part.buffer = create_buffer(self.ctx, 2 * len(raw),
                                              vk.VK_BUFFER_USAGE_VERTEX_BUFFER_BIT,
                                              use="stream")
            part.drawn = b""
        if raw != part.drawn:
            buf.write(vertices)
            part.drawn = raw
        b = self._begin
        b.framebuffer = framebuffer
        b.renderArea.extent.width, b.renderArea.extent.height = width, height
        lib.vkCmdBeginRenderPass(cmd, b, vk.VK_SUBPASS_CONTENTS_INLINE)
        vp = self._viewport
        vp.x, vp.y, vp.width, vp.height, vp.minDepth, vp.maxDepth = 0, 0, width, height, 0, 1
        self._scissor.extent.width, self._scissor.extent.height = width, height
        lib.vkCmdSetViewport(cmd, 0, 1, vp)
        lib.vkCmdSetScissor(cmd, 0, 1, self._scissor)
        lib.vkCmdBindPipeline(cmd, GRAPHICS, self.pipeline)
        lib.vkCmdBindDescriptorSets(cmd, GRAPHICS, self.layout.handle, 0, 1, self.set_array, 0,
                                    ffi.NULL)
        self._vertex_array[0] = buf.handle
        lib.vkCmdBindVertexBuffers(cmd, 0, 1, self._vertex_array, self._zero)
        lib.vkCmdDraw(cmd, len(vertices), 1, 0, 0)
        lib.vkCmdEndRenderPass(cmd)

    def destroy(self) -> None:
        """Destroy everything in reverse order of creation (idempotent)."""
        if len(self.deletions):
            self.ctx.wait_idle()
        self.deletions.flush()


def _load_pass(ctx: Context, color_format: int, layout: int) -> CData:
    """One colour attachment, loaded and stored, in ``layout`` before and after (the
    scene's render pass leaves a swapchain image in PRESENT_SRC)."""
    attachment = vk.VkAttachmentDescription(
        format=color_format, samples=vk.VK_SAMPLE_COUNT_1_BIT,
        loadOp=vk.VK_ATTACHMENT_LOAD_OP_LOAD, storeOp=vk.VK_ATTACHMENT_STORE_OP_STORE,
        stencilLoadOp=vk.VK_ATTACHMENT_LOAD_OP_DONT_CARE,
        stencilStoreOp=vk.VK_ATTACHMENT_STORE_OP_DONT_CARE,
        initialLayout=layout, finalLayout=layout)
    ref = vk.VkAttachmentReference(attachment=0,
                                   layout=vk.VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL)
    subpass = vk.VkSubpassDescription(pipelineBindPoint=GRAPHICS, colorAttachmentCount=1,
                                      pColorAttachments=[ref])
    out = vk.VK_PIPELINE_STAGE_COLOR_ATTACHMENT_OUTPUT_BIT
    write = vk.VK_ACCESS_COLOR_ATTACHMENT_WRITE_BIT
    deps = [
        # The scene's pass wrote the image: blend on top only after it has.
        vk.VkSubpassDependency(srcSubpass=vk.VK_SUBPASS_EXTERNAL, dstSubpass=0,
                               srcStageMask=out, dstStageMask=out, srcAccessMask=write,
                               dstAccessMask=write | vk.VK_ACCESS_COLOR_ATTACHMENT_READ_BIT),
        # A screenshot copies the image out after the overlay is drawn.
        vk.VkSubpassDependency(srcSubpass=0, dstSubpass=vk.VK_SUBPASS_EXTERNAL,
                               srcStageMask=out, dstStageMask=vk.VK_PIPELINE_STAGE_TRANSFER_BIT,
                               srcAccessMask=write, dstAccessMask=vk.VK_ACCESS_TRANSFER_READ_BIT),
    ]
    info = vk.VkRenderPassCreateInfo(attachmentCount=1, pAttachments=[attachment],
                                     subpassCount=1, pSubpasses=[subpass],
                                     dependencyCount=len(deps), pDependencies=deps)
    return vk.vkCreateRenderPass(ctx.device, info, None)
