"""An offscreen colour + depth target (multisampled where offered) read back to numpy."""

from __future__ import annotations

import numpy as np

from ..errors import EngineError
from ..gpu.context import Context
from ..gpu.image import DEPTH, barrier, copy_to_buffer, create_image
from ..gpu.memory import create_buffer
from ..gpu.vk import ffi, lib, vk
from ..scene import Scene
from .renderer import DEPTH_FORMAT, RenderOptions, SceneRenderer

COLOR_FORMAT = vk.VK_FORMAT_R8G8B8A8_UNORM
FENCE_TIMEOUT_NS = 60 * 10**9


def _size_origin(scene: Scene, width: int, height: int) -> str:
    """Where a render size came from, for messages: the scene's <window> line, or the
    caller's size (``--size``, ``render(size=...)``)."""
    if (width, height) != (scene.width, scene.height):
        return "image size"
    line = getattr(scene, "window_line", None)
    return f"{scene.path}:{line}: <window>" if line else f"{scene.path}: <window>"


class FrameLoop:
    """Command buffers, fences and prebuilt submit infos for frames in flight."""

    def __init__(self, ctx: Context, slots: int) -> None:
        self.ctx = ctx
        self.cmds = list(vk.vkAllocateCommandBuffers(ctx.device, vk.VkCommandBufferAllocateInfo(
            commandPool=ctx.command_pool, level=vk.VK_COMMAND_BUFFER_LEVEL_PRIMARY,
            commandBufferCount=slots)))
        self.fences = []
        try:
            for _ in range(slots):
                self.fences.append(vk.vkCreateFence(ctx.device, vk.VkFenceCreateInfo(
                    flags=vk.VK_FENCE_CREATE_SIGNALED_BIT), None))
        except BaseException:
            # Nothing was submitted yet: no fence to wait for.
            for f in self.fences:
                vk.vkDestroyFence(ctx.device, f, None)
            vk.vkFreeCommandBuffers(ctx.device, ctx.command_pool, slots, self.cmds)
            raise
        self.fence_arrays = [ffi.new("VkFence[1]", [f]) for f in self.fences]
        self.cmd_arrays = [ffi.new("VkCommandBuffer[1]", [c]) for c in self.cmds]
        self.begin = ffi.new("VkCommandBufferBeginInfo*")
        self.begin.sType = vk.VK_STRUCTURE_TYPE_COMMAND_BUFFER_BEGIN_INFO
        self.begin.flags = vk.VK_COMMAND_BUFFER_USAGE_ONE_TIME_SUBMIT_BIT
        self.submits = []
        for arr in self.cmd_arrays:
            s = ffi.new("VkSubmitInfo*")
            s.sType = vk.VK_STRUCTURE_TYPE_SUBMIT_INFO
            s.commandBufferCount = 1
            s.pCommandBuffers = arr
            self.submits.append(s)

    def wait(self, i: int) -> None:
        lib.vkWaitForFences(self.ctx.device, 1, self.fence_arrays[i], vk.VK_TRUE,
                            FENCE_TIMEOUT_NS)

    def start(self, i: int) -> object:
        """Wait for slot ``i``'s previous frame, then begin its command buffer.

        The fence is reset only in ``submit``: a frame that fails while it is recorded
        leaves it signalled, so nothing ever waits for a submission that never happened.
        """
        self.wait(i)
        cmd = self.cmds[i]
        lib.vkResetCommandBuffer(cmd, 0)
        lib.vkBeginCommandBuffer(cmd, self.begin)
        return cmd

    def submit(self, i: int, submit: object = None) -> None:
        lib.vkEndCommandBuffer(self.cmds[i])
        lib.vkResetFences(self.ctx.device, 1, self.fence_arrays[i])
        result = lib.vkQueueSubmit(self.ctx.queue, 1, submit or self.submits[i],
                                   self.fences[i])
        if result != vk.VK_SUCCESS:
            # Nothing will signal the reset fence: a fresh, signalled one replaces it.
            dev = self.ctx.device
            vk.vkDestroyFence(dev, self.fences[i], None)
            self.fences[i] = vk.vkCreateFence(dev, vk.VkFenceCreateInfo(
                flags=vk.VK_FENCE_CREATE_SIGNALED_BIT), None)
            self.fence_arrays[i][0] = self.fences[i]
            raise vk.exception_codes[result]

    def wait_all(self) -> None:
        for i in range(len(self.fences)):
            self.wait(i)

    def destroy(self) -> None:
        if not self.fences:
            return
        self.wait_all()
        for f in self.fences:
            vk.vkDestroyFence(self.ctx.device, f, None)
        vk.vkFreeCommandBuffers(self.ctx.device, self.ctx.command_pool, len(self.cmds),
                                self.cmds)
        self.fences, self.cmds = [], []


class OffscreenRenderer:
    """Renders a scene at ``width`` x ``height`` and reads frames back as (H, W, 4) uint8."""

    def __init__(self, ctx: Context, scene: Scene, width: int, height: int,
                 options: RenderOptions | None = None, prefetch: object = None,
                 meshes: object = None, textures: object = None) -> None:
        """``meshes``/``textures``: caches shared with other renders (not destroyed here)."""
        self.ctx = ctx
        self.width, self.height = width, height
        self._owned: list = []
        # Before any Vulkan object exists: an impossible size fails with nothing to undo.
        self.size_origin = _size_origin(scene, width, height)
        ctx.check_target_size(width, height, self.size_origin)
        try:
            self.renderer = SceneRenderer(ctx, scene, COLOR_FORMAT,
                                          vk.VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL, options,
                                          prefetch=prefetch, meshes=meshes,
                                          textures=textures)
            self._owned.append(self.renderer)
            self._build()
        except BaseException:
            self.destroy()
            raise

    def _build(self) -> None:
        try:
            self._build_targets()
        except Exception as exc:
            if not type(exc).__module__.startswith("vulkan"):
                raise
            # Out of (device or host) memory, typically: name the size and where it came from.
            raise EngineError(f"{self.size_origin} {self.width}x{self.height}: cannot create "
                              f"the render target on {self.ctx.device_name} "
                              f"({type(exc).__name__})") from None

    def _build_targets(self) -> None:
        ctx, w, h = self.ctx, self.width, self.height
        samples = self.renderer.samples
        att = vk.VK_IMAGE_USAGE_COLOR_ATTACHMENT_BIT
        self.color = create_image(ctx, w, h, COLOR_FORMAT,
                                  att | vk.VK_IMAGE_USAGE_TRANSFER_SRC_BIT)
        self._owned.append(self.color)
        self.depth = create_image(ctx, w, h, DEPTH_FORMAT,
                                  vk.VK_IMAGE_USAGE_DEPTH_STENCIL_ATTACHMENT_BIT,
                                  aspect=DEPTH, samples=samples)
        self._owned.append(self.depth)
        views = [self.color.view, self.depth.view]
        if samples > 1:
            self.msaa = create_image(ctx, w, h, COLOR_FORMAT,
                                     att | vk.VK_IMAGE_USAGE_TRANSIENT_ATTACHMENT_BIT,
                                     samples=samples)
            self._owned.append(self.msaa)
            views = [self.msaa.view, self.depth.view, self.color.view]
        self.framebuffer = vk.vkCreateFramebuffer(ctx.device, vk.VkFramebufferCreateInfo(
            renderPass=self.renderer.render_pass, attachmentCount=len(views),
            pAttachments=views, width=w, height=h, layers=1), None)
        self.readback = create_buffer(ctx, w * h * 4, vk.VK_BUFFER_USAGE_TRANSFER_DST_BIT)
        self._owned.append(self.readback)
        self.loop = FrameLoop(ctx, len(self.renderer.slots))
        self._owned.append(self.loop)
        self.view, self.proj = self.renderer.camera_matrices(w, h)
        self._slot = 0
        self.frames = 0

    def draw(self, t: float, read: bool = False) -> np.ndarray | None:
        """Render scene time ``t``; with ``read`` wait for it and return its pixels."""
        i = self._slot
        cmd = self.loop.start(i)
        self.renderer.prepare(i, t, self.view, self.proj)
        self.renderer.record(cmd, i, self.framebuffer, self.width, self.height)
        if read:
            self._record_copy(cmd)
        self.loop.submit(i)
        self._slot = (i + 1) % len(self.renderer.slots)
        self.frames += 1
        if read:
            self.loop.wait(i)
            return self.pixels()
        return None

    def finish(self) -> None:
        self.loop.wait_all()

    def _record_copy(self, cmd: object) -> None:
        copy_to_buffer(cmd, self.color.handle, self.readback.handle, self.width, self.height)
        barrier(cmd, self.color.handle, vk.VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL,
                vk.VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL, vk.VK_ACCESS_TRANSFER_READ_BIT, 0,
                vk.VK_PIPELINE_STAGE_TRANSFER_BIT, vk.VK_PIPELINE_STAGE_BOTTOM_OF_PIPE_BIT)

    def pixels(self) -> np.ndarray:
        """(H, W, 4) uint8 copy of the last frame read back."""
        return self.readback.view(np.uint8).reshape(self.height, self.width, 4).copy()

    def destroy(self) -> None:
        """Destroy in reverse order (idempotent)."""
        if getattr(self, "framebuffer", None) is not None and self.ctx.device is not None:
            self.ctx.wait_idle()
            vk.vkDestroyFramebuffer(self.ctx.device, self.framebuffer, None)
            self.framebuffer = None
        while self._owned:
            self._owned.pop().destroy()

    def __enter__(self) -> OffscreenRenderer:
        return self

    def __exit__(self, *exc: object) -> None:
        self.destroy()
