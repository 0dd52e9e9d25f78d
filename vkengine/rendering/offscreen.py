"""An offscreen colour + depth target (multisampled where offered) read back to numpy."""

from __future__ import annotations

from typing import Literal, overload

import numpy as np

from ..errors import EngineError, vulkan_errors
from ..gpu.choices import depth_aspect
from ..gpu.context import Context
from ..gpu.framebuffer import Framebuffer
from ..gpu.image import barrier, copy_to_buffer, create_image
from ..gpu.lifetime import DeletionQueue
from ..gpu.memory import create_buffer, host_read_barrier, record_host_read
from ..gpu.vk import CData, vk
from ..interrupts import uninterrupted
from ..scene import Scene
from .frame import FrameLoop, fence_timeout
from .renderer import RenderOptions, SceneRenderer
from .resources import MeshCache, ModelPrefetch, TextureCache

COLOR_FORMAT = vk.VK_FORMAT_R8G8B8A8_UNORM


def _size_origin(scene: Scene, width: int, height: int) -> str:
    """Where a render size came from, for messages: the scene's <window> line, or the
    caller's size (``--size``, ``render(size=...)``)."""
    if (width, height) != (scene.width, scene.height):
        return "image size"
    line = scene.window_line
    return f"{scene.path}:{line}: <window>" if line else f"{scene.path}: <window>"


class OffscreenRenderer:
    """Renders a scene at ``width`` x ``height`` and reads frames back as (H, W, 4) uint8."""

    def __init__(self, ctx: Context, scene: Scene, width: int, height: int,
                 options: RenderOptions | None = None, prefetch: ModelPrefetch | None = None,
                 meshes: MeshCache | None = None,
                 textures: TextureCache | None = None) -> None:
        """``meshes``/``textures``: caches shared with other renders (not destroyed here)."""
        self.ctx = ctx
        self.width, self.height = width, height
        self.deletions = DeletionQueue()
        # Before any Vulkan object exists: an impossible size fails with nothing to undo.
        self.size_origin = _size_origin(scene, width, height)
        ctx.check_target_size(width, height, self.size_origin)
        with self.deletions.guard():
            self.renderer = self.deletions.adopt(SceneRenderer(
                ctx, scene, COLOR_FORMAT, vk.VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL, options,
                prefetch=prefetch, meshes=meshes, textures=textures))
            self._build()

    def _build(self) -> None:
        # Out of (device or host) memory, typically: name the size and where it came from.
        with vulkan_errors(lambda exc: EngineError(
                f"{self.size_origin} {self.width}x{self.height}: cannot create the render "
                f"target on {self.ctx.device_name} ({type(exc).__name__})")):
            self._build_targets()

    def _build_targets(self) -> None:
        ctx, w, h, q = self.ctx, self.width, self.height, self.deletions
        samples = self.renderer.samples
        att = vk.VK_IMAGE_USAGE_COLOR_ATTACHMENT_BIT
        self.color = q.adopt(create_image(ctx, w, h, COLOR_FORMAT,
                                          att | vk.VK_IMAGE_USAGE_TRANSFER_SRC_BIT))
        depth = self.renderer.depth_format
        self.depth = q.adopt(create_image(ctx, w, h, depth,
                                          vk.VK_IMAGE_USAGE_DEPTH_STENCIL_ATTACHMENT_BIT,
                                          aspect=depth_aspect(depth), samples=samples))
        views = [self.color.view, self.depth.view]
        if samples > 1:
            self.msaa = q.adopt(create_image(ctx, w, h, COLOR_FORMAT,
                                             att | vk.VK_IMAGE_USAGE_TRANSIENT_ATTACHMENT_BIT,
                                             samples=samples))
            views = [self.msaa.view, self.depth.view, self.color.view]
        self.framebuffer = q.adopt(Framebuffer.create(ctx, self.renderer.render_pass, views,
                                                      w, h))
        self.readback = q.adopt(create_buffer(ctx, w * h * 4,
                                              vk.VK_BUFFER_USAGE_TRANSFER_DST_BIT,
                                              use="readback"))
        self._host_read = host_read_barrier(self.readback)
        # Destroyed first: waits for the frames in flight before anything they use goes.
        self.loop = q.adopt(FrameLoop(ctx, timeout_ns=fence_timeout(w, h)))
        self.view, self.proj = self.renderer.camera_matrices(w, h)
        self.frames = 0

    @overload
    def draw(self, t: float, read: Literal[True]) -> np.ndarray: ...
    @overload
    def draw(self, t: float, read: bool = False) -> np.ndarray | None: ...

    def draw(self, t: float, read: bool = False) -> np.ndarray | None:
        """Render scene time ``t``; with ``read`` wait for it and return its pixels.

        A Ctrl-C is taken while the frame is waited for, never between making an object
        (a pipeline, a line buffer) and handing it to its owner: recording and submitting
        hold it back (``interrupts.uninterrupted``)."""
        frame = self.loop.current
        self.loop.wait(frame)
        with uninterrupted():
            cmd = self.loop.start(frame)
            self.renderer.prepare(frame, t, self.view, self.proj)
            self.renderer.record(frame, self.framebuffer.handle, self.width, self.height)
            if read:
                self._record_copy(cmd)
            self.loop.submit(frame)
            self.loop.advance()
            self.frames += 1
        if read:
            self.loop.wait(frame)
            return self.pixels()
        return None

    def finish(self) -> None:
        self.loop.wait_all()

    def _record_copy(self, cmd: CData) -> None:
        copy_to_buffer(cmd, self.color.handle, self.readback.handle, self.width, self.height)
        barrier(cmd, self.color.handle, vk.VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL,
                vk.VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL, vk.VK_ACCESS_TRANSFER_READ_BIT, 0,
                vk.VK_PIPELINE_STAGE_TRANSFER_BIT, vk.VK_PIPELINE_STAGE_BOTTOM_OF_PIPE_BIT)
        record_host_read(cmd, self._host_read)   # the copy, before the host reads it

    def pixels(self) -> np.ndarray:
        """(H, W, 4) uint8 copy of the last frame read back."""
        return self.readback.view(np.uint8).reshape(self.height, self.width, 4).copy()

    def destroy(self) -> None:
        """Destroy in reverse order (idempotent)."""
        self.deletions.flush()

    def __enter__(self) -> OffscreenRenderer:
        return self

    def __exit__(self, *exc: object) -> None:
        self.destroy()
