"""Per-frame state in one place: a ``FrameData`` for each frame in flight.

While the GPU draws one frame the CPU writes the next, so everything a frame writes or
waits on exists ``FRAMES_IN_FLIGHT`` times. A frame's state, whoever made it:

* ``FrameData`` (made by ``FrameLoop``, the owner of the loop: ``OffscreenRenderer`` or the
  window): its fence, command buffer and prebuilt submit info; in a window also the
  semaphore that says its swapchain image is free, that image's index and the present info;
* ``FrameData.scene``, a ``SceneFrame`` (made by ``SceneRenderer``, which a live reload
  replaces): the uniform, draw, light and line buffers, descriptor set 0, what the CPU
  path wrote this frame and, on lavapipe, the timestamp queries of the pass's hand-overs;
* ``SceneFrame.cull``, a ``CullFrame`` (made by ``culling.GpuCulling``): the compute pass's
  phases, visible counts and batch distances;
* ``FrameData.overlay``, an ``OverlayFrame`` (made by the window's ``overlay.Overlay``): the
  on-screen text's vertex buffer.

A new per-frame resource is a field and one line in the ``create`` of the part that uses it;
its ``DeletionQueue`` destroys it. ``FRAMES_IN_FLIGHT`` is the one definition of how many
frames there are; the other parts make one per ``FrameData`` or per ``SceneFrame``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..gpu.commands import CommandBuffer
from ..gpu.context import Context
from ..gpu.lifetime import DeletionQueue
from ..gpu.memory import Buffer, create_buffer
from ..gpu.sync import FENCE_TIMEOUT_NS, Fence, Semaphore
from ..gpu.tally import Tally
from ..gpu.vk import CData, VulkanError, check, ffi, lib, vk
from ..interrupts import uninterrupted
from . import layouts as L

FRAMES_IN_FLIGHT = 2
# Render targets up to this many pixels get the plain fence timeout; larger ones more, in
# proportion (a 16384 x 16384 frame on lavapipe takes seconds, not milliseconds).
TIMEOUT_PIXELS = 4096 * 4096
_STORAGE = vk.VK_BUFFER_USAGE_STORAGE_BUFFER_BIT
_UNIFORM = vk.VK_BUFFER_USAGE_UNIFORM_BUFFER_BIT


def fence_timeout(width: int, height: int) -> int:
    """Nanoseconds to wait for one frame of ``width`` x ``height`` before calling the GPU
    hung: ``FENCE_TIMEOUT_NS``, scaled up for targets over ``TIMEOUT_PIXELS``."""
    return int(FENCE_TIMEOUT_NS * max(1.0, width * height / TIMEOUT_PIXELS))


@dataclass(eq=False)
class CullFrame:
    """The GPU culling pass's buffers for one frame (``culling.py``).

    ``input`` holds a ``layouts.CULL_HEADER`` then P float32 phases; ``visible`` (B,)
    uint32 and ``far`` (2B,) float32 are written by the shader, per batch (``far``'s
    second half: the level of detail's screen scales, ``GpuCulling.take_sizes``).
    """

    input: Buffer
    visible: Buffer
    far: Buffer
    header: np.ndarray          # (1,) CULL_HEADER view of ``input``
    phases: np.ndarray          # (P,) float32 view of ``input``
    visible_view: np.ndarray    # (B,) uint32
    far_view: np.ndarray        # (B,) float32, ``far``'s first half
    size_view: np.ndarray       # (B,) float32, ``far``'s second half
    set_array: CData = None    # VkDescriptorSet[1] of the pass's set for this frame
    has_result: bool = False    # a frame has run: far and visible are valid

    @classmethod
    def create(cls, ctx: Context, phases: int, batches: int, tally: Tally,
               deletions: DeletionQueue) -> CullFrame:
        """Its buffers, counted in ``tally`` (the renderer's)."""
        def storage(size: int) -> Buffer:
            # Written and read by the host every frame (coherent memory preferred).
            return deletions.adopt(create_buffer(ctx, size, _STORAGE, tally=tally,
                                                 use="stream"))

        inp = storage(L.CULL_HEADER.itemsize + 4 * max(phases, 1))
        visible = storage(4 * max(batches, 1))
        far = storage(8 * max(batches, 1))
        return cls(inp, visible, far, inp.view(L.CULL_HEADER, 1),
                   np.frombuffer(inp.mapped, dtype=np.float32, count=phases,
                                 offset=L.CULL_HEADER.itemsize),
                   visible.view(np.uint32, batches), far.view(np.float32, batches),
                   np.frombuffer(far.mapped, dtype=np.float32, count=batches,
                                 offset=4 * max(batches, 1)))


@dataclass(eq=False)
class SceneFrame:
    """``SceneRenderer``'s buffers for one frame, written by the CPU while the other frame
    renders: ``uniforms`` (one ``layouts.FRAME``), ``draws`` (N ``layouts.DRAW``),
    ``lights`` (L ``layouts.LIGHT``), ``lines`` (``layouts.LINE_VERTEX``, grows)."""

    index: int
    uniforms: Buffer
    draws: Buffer
    lights: Buffer
    lines: Buffer
    draw_view: np.ndarray           # (N,) DRAW view of ``draws``
    set0_array: CData = None       # VkDescriptorSet[1]: set 0 over the buffers above
    cull: CullFrame | None = None   # the GPU pass's part, when the scene uses it
    line_count: int = 0
    # Per batch, this frame (CPU path): where its visible instances start in ``draws``
    # and how many.
    batch_first: list[int] = field(default_factory=list)
    batch_count: list[int] = field(default_factory=list)
    camera: bytes = b""   # view and projection last written to this frame
    # CPU path with levels of detail (lod.py): per batch, its visible instances' largest
    # screen size this frame.
    lod_sizes: np.ndarray | None = None
    # Timestamp queries whose writes hand the binned part of the render pass to lavapipe's
    # rasteriser threads mid-pass (record.py, HAND_OVER_QUERIES of them); None: not used.
    hand_over: CData = None

    @classmethod
    def create(cls, ctx: Context, index: int, instances: int, lights: int,
               tally: Tally, deletions: DeletionQueue,
               hand_over_queries: int = 0) -> SceneFrame:
        """Its buffers (counted in ``tally``, the renderer's) and query pool."""
        def buffer(size: int, usage: int) -> Buffer:
            return deletions.adopt(create_buffer(ctx, size, usage, tally=tally,
                                                 use="stream"))

        n = max(instances, 1)
        uniforms = buffer(L.FRAME.itemsize, _UNIFORM)
        draws = buffer(n * L.DRAW.itemsize, _STORAGE)
        lights_buf = buffer(max(lights, 1) * L.LIGHT.itemsize, _UNIFORM)
        lines = create_buffer(ctx, 6 * L.LINE_VERTEX.itemsize,
                              vk.VK_BUFFER_USAGE_VERTEX_BUFFER_BIT, tally=tally, use="stream")
        frame = cls(index, uniforms, draws, lights_buf, lines, draws.view(L.DRAW, instances))
        deletions.push(lambda: frame.lines.destroy())   # the one there then (it grows)
        if hand_over_queries:
            info = vk.VkQueryPoolCreateInfo(queryType=vk.VK_QUERY_TYPE_TIMESTAMP,
                                            queryCount=hand_over_queries)
            pool = frame.hand_over = vk.vkCreateQueryPool(ctx.device, info, None)
            deletions.push(lambda: vk.vkDestroyQueryPool(ctx.device, pool, None))
        return frame

    def grow_lines(self, ctx: Context, nbytes: int, tally: Tally) -> None:
        """A line buffer of at least ``nbytes`` (this frame's previous one has finished),
        counted in ``tally`` as the one it replaces."""
        if nbytes > self.lines.size:
            self.lines.destroy()
            self.lines = create_buffer(ctx, nbytes * 2, vk.VK_BUFFER_USAGE_VERTEX_BUFFER_BIT,
                                       tally=tally, use="stream")


@dataclass(eq=False)
class OverlayFrame:
    """The window overlay's vertex buffer for one frame (``overlay.py``; it grows) and the
    vertex bytes last written to it."""

    buffer: Buffer | None = None
    drawn: bytes = b""

    def destroy(self) -> None:
        if self.buffer is not None:
            self.buffer.destroy()
            self.buffer = None


@dataclass(eq=False)
class FrameData:
    """One frame in flight (module docs). ``in_flight``: submitted and not yet waited for."""

    index: int
    fence: Fence
    commands: CommandBuffer
    submit: CData                       # VkSubmitInfo*, prebuilt
    image_ready: Semaphore | None = None  # window: the acquired image may be drawn
    image_index: CData = None           # window: uint32_t*, the acquired image
    present: CData = None               # window: VkPresentInfoKHR*
    scene: SceneFrame | None = None      # set by SceneRenderer.prepare
    overlay: OverlayFrame | None = None  # made by the window's Overlay when first drawn
    in_flight: bool = False
    what: str = ""                       # "frame 0 of 2", for messages

    def __post_init__(self) -> None:
        # Built once: the frame loop names its calls in every check, error or not.
        self.waiting = f"vkWaitForFences ({self.what})"
        self.submitting = f"vkQueueSubmit ({self.what})"


class FrameLoop:
    """The ``FrameData`` of every frame in flight, and the steps around each frame.

    ``start`` waits for the frame's previous submission and begins its command buffer;
    ``submit`` ends and submits it. Every result is checked: a fence that times out
    (``timeout_ns``) or a lost device raises ``VulkanError`` with one line, so a command
    buffer the GPU still holds is never reset and recorded again. ``present=True`` adds the
    window's per-frame parts (``swapchain`` is the ``VkSwapchainKHR[1]`` they present to).
    """

    def __init__(self, ctx: Context, present: bool = False, swapchain: CData = None,
                 frames: int = FRAMES_IN_FLIGHT, timeout_ns: int = FENCE_TIMEOUT_NS) -> None:
        self.ctx = ctx
        self.timeout_ns = timeout_ns
        self.deletions = DeletionQueue()
        self.frames: list[FrameData] = []
        # Submits wait for the acquired image at the colour output stage only.
        self._wait_stage = ffi.new("VkPipelineStageFlags[1]",
                                   [vk.VK_PIPELINE_STAGE_COLOR_ATTACHMENT_OUTPUT_BIT])
        with self.deletions.guard():
            for i in range(frames):
                self.frames.append(self._create(i, frames, present, swapchain))
        self._next = 0

    def _create(self, i: int, frames: int, present: bool, swapchain: CData) -> FrameData:
        ctx, q = self.ctx, self.deletions
        commands = q.adopt(CommandBuffer(ctx))
        # Nothing is in flight yet: ``in_flight`` says when to wait, so no signalled start.
        fence = q.adopt(Fence.create(ctx))
        submit = commands.submit_info()
        frame = FrameData(i, fence, commands, submit, what=f"frame {i} of {frames}")
        if present:
            frame.image_ready = q.adopt(Semaphore.create(ctx))
            submit.waitSemaphoreCount = 1
            submit.pWaitSemaphores = frame.image_ready.array
            submit.pWaitDstStageMask = self._wait_stage
            submit.signalSemaphoreCount = 1   # pSignalSemaphores: the image's, per frame
            frame.image_index = ffi.new("uint32_t*")
            info = frame.present = ffi.new("VkPresentInfoKHR*")
            info.sType = vk.VK_STRUCTURE_TYPE_PRESENT_INFO_KHR
            info.waitSemaphoreCount = 1
            info.swapchainCount = 1
            info.pSwapchains = swapchain
            info.pImageIndices = frame.image_index
        return frame

    def __len__(self) -> int:
        return len(self.frames)

    @property
    def current(self) -> FrameData:
        """The frame to draw next (not yet waited for); ``advance`` once it is submitted."""
        return self.frames[self._next]

    def advance(self) -> None:
        """Make the following frame, in turn, the current one."""
        self._next = (self._next + 1) % len(self.frames)

    def wait(self, frame: FrameData) -> None:
        """Wait until ``frame``'s last submission has finished (at once if none is out).

        A Vulkan error (a timeout, a lost device) ends the submission: nothing waits for
        it again. Anything else that stops the wait (a ``KeyboardInterrupt``) leaves it in
        flight, so that ``destroy`` still waits for it before freeing what it uses.
        """
        if frame.in_flight:
            try:
                frame.fence.wait(frame.waiting, self.timeout_ns)
            except VulkanError:
                frame.in_flight = False
                raise
            frame.in_flight = False

    def start(self, frame: FrameData) -> CData:
        """Wait for ``frame``'s previous submission, then begin its command buffer.

        The fence is reset only in ``submit``: a frame that fails while it is recorded
        leaves nothing in flight, so nothing ever waits for a submission that never happened.
        """
        self.wait(frame)
        return frame.commands.begin()

    def submit(self, frame: FrameData) -> None:
        frame.commands.end()
        # A Ctrl-C between the submit and ``in_flight`` would free a pending frame.
        with uninterrupted():
            frame.fence.reset()
            check(lib.vkQueueSubmit(self.ctx.queue, 1, frame.submit, frame.fence.handle),
                  frame.submitting)
            frame.in_flight = True

    def wait_all(self) -> None:
        for frame in self.frames:
            self.wait(frame)

    def destroy(self) -> None:
        """Wait for the frames in flight, then destroy their objects (idempotent; a
        Ctrl-C meanwhile is raised once they are destroyed)."""
        with uninterrupted():
            try:
                if self.ctx.device is not None:
                    self.wait_all()
            finally:
                self.deletions.flush()
                self.frames = []

    def __enter__(self) -> FrameLoop:
        return self

    def __exit__(self, *exc: object) -> None:
        self.destroy()


__all__ = ["FRAMES_IN_FLIGHT", "CullFrame", "FrameData", "FrameLoop", "OverlayFrame", "SceneFrame",
           "fence_timeout"]
