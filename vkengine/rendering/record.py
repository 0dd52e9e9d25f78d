"""The record step: the scene's render pass into a command buffer, with raw ``lib`` calls.

Everything ``record`` passes to Vulkan is built before the first frame: viewport, scissor,
clear values, one begin info per framebuffer and size, and per polygon mode a draw plan
(per batch: pipeline, texture set, vertex and index buffer, index count). A frame binds a
pipeline or texture set only when it changes between consecutive batches.

Handing over mid-pass (lavapipe). lavapipe executes a command buffer on its queue thread,
which shades vertices and bins triangles for the whole render pass, and only then do
llvmpipe's rasteriser threads start; the command buffer ends waiting for them. Binning and
rasterising of one frame thus take turns: measured, the demo's queue thread slept while
the rasterisers ran and the other way round. A timestamp written inside the render pass
makes lavapipe flush what it has binned so far (without waiting) and bin the rest into a
new scene while the rasterisers draw the first part. So on a CPU device the pass is cut
into about ``parts`` pieces of equal triangle counts, each ended by a timestamp nobody
reads. Where the cuts go is decided as data by ``handover.plan_pass`` (a plain list of
draws and hand-overs, tested without a GPU); ``record`` walks that list. The draws, their
order and so the pictures are the same; GPUs get no timestamps. In a window the X server's
copy of each frame needs the time a serial frame leaves idle: measured under Xvfb on two
cores, hand-overs made sparse passes slower (test_4_6, the course's phase-4 scene of a
textured cone, sphere, teapot and box on a grass plane that fills the view, in
../shared/reference/phase4/; the solar systems at 1900x900: fewer than 0.03 triangles a
pixel) and dense ones much faster (1,000 to 10,000 instances at
512x512: 0.12 to 1.2 triangles a pixel), so a window hands over only a pass with at least
``WINDOW_DENSITY`` triangles per pixel (docs/performance.md has the figures).
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from typing import NamedTuple

from ..gpu.context import Context
from ..gpu.vk import CData, VkBuffer, ffi, lib, vk
from ..modes import PolygonMode
from .batching import Batch
from .frame import SceneFrame
from .handover import HAND_OVER, HAND_OVER_QUERIES, MIN_PART_TRIANGLES, Step, plan_pass
from .pipelines import LINES, PipelineCache, PipelineKind

GRAPHICS = vk.VK_PIPELINE_BIND_POINT_GRAPHICS
BOTTOM_OF_PIPE = vk.VK_PIPELINE_STAGE_BOTTOM_OF_PIPE_BIT
DEFAULT_PARTS = 8
PARTS_VAR = "VKENGINE_PASS_PARTS"
# A window hands over only a pass of at least this many triangles per pixel (module docs).
WINDOW_DENSITY = 0.05


def pass_parts(ctx: Context) -> int:
    """How many pieces to hand a render pass over in (module docs): ``DEFAULT_PARTS`` on a
    CPU device whose queue writes timestamps, else 1. ``VKENGINE_PASS_PARTS`` overrides it
    where it is ASCII digits (a measuring knob: 1 turns hand-overs off)."""
    knob = os.environ.get(PARTS_VAR, "")
    if not ctx.limits.timestamp_bits:
        return 1
    if knob.isascii() and knob.isdigit():   # int() of 5,000 digits would raise
        most = HAND_OVER_QUERIES + 1
        return max(1, min(int(knob), most) if len(knob) <= 3 else most)
    return DEFAULT_PARTS if ctx.info.kind == vk.VK_PHYSICAL_DEVICE_TYPE_CPU else 1


class BatchDraw(NamedTuple):
    """What ``record`` binds and draws for one batch in one polygon mode (``_plan``)."""

    pipeline: CData          # VkPipeline
    texture_set: CData       # VkDescriptorSet[1]
    vertex_array: CData      # VkBuffer[1], for the bind call
    vertices: VkBuffer       # its handle, to tell a change
    indices: VkBuffer
    index_count: int


#: Per batch, what ``record`` draws it with in one polygon mode.
DrawPlan = list[BatchDraw]


@dataclass
class _Structs:
    """cffi structures reused by every ``record`` call."""

    viewport: CData = field(default_factory=lambda: ffi.new("VkViewport*"))
    scissor: CData = field(default_factory=lambda: ffi.new("VkRect2D*"))
    clears: CData = field(default_factory=lambda: ffi.new("VkClearValue[3]"))
    zero: CData = field(default_factory=lambda: ffi.new("VkDeviceSize[1]"))
    line_buffer: CData = field(default_factory=lambda: ffi.new("VkBuffer[1]"))


class PassRecorder:
    """Records one renderer's render pass (module docs)."""

    def __init__(self, render_pass: CData, layout: CData, samples: int,
                 background: tuple[float, float, float, float], batches: list[Batch],
                 pipelines: PipelineCache, lit_scene: bool, parts: int = 0,
                 min_density: float = 0.0) -> None:
        """``parts``: how many pieces to hand a pass to the rasteriser in (module docs);
        0 or 1: the pass in one piece, no timestamps. ``min_density``: no hand-overs in a
        pass of fewer triangles per pixel (a window's ``WINDOW_DENSITY``)."""
        self.render_pass, self.layout, self.samples = render_pass, layout, samples
        self.parts = min(parts, HAND_OVER_QUERIES + 1)
        self.min_density = min_density
        self.hand_overs = 0   # timestamps the last record() wrote
        self.batches, self.pipelines, self.lit_scene = batches, pipelines, lit_scene
        self._s = _Structs()
        for i in range(4):
            self._s.clears[0].color.float32[i] = background[i]
        self._s.clears[1].depthStencil.depth = 1.0
        self._plans: dict[PolygonMode, DrawPlan] = {}
        # Per batch, the triangles of one instance of its full mesh (a level of detail
        # draws fewer: record() overrides those).
        self._triangles = [b.mesh.index_count // 3 for b in batches]
        self._begin: dict[tuple[int, int, int], CData] = {}

    def record(self, cmd: CData, frame: SceneFrame, counts: list[int], firsts: list[int],
               draw_order: list[int], polygon: PolygonMode, framebuffer: CData, width: int,
               height: int, lod: dict[int, tuple[VkBuffer, int, int]] | None = None) -> None:
        """The pass drawing ``counts[i]`` instances of batch ``i`` from ``firsts[i]``, in
        ``draw_order``, after ``frame``'s overlay lines. ``lod``: batches drawn from a
        coarser level, batch -> (index buffer, first index, index count) (lod.draws)."""
        s = self._s
        plan = self._plans.get(polygon) or self._plan(polygon)
        pool = frame.hand_over if self.parts > 1 else None
        triangles = self._triangles
        if lod:
            triangles = list(triangles)
            for i, level in lod.items():
                triangles[i] = level[2] // 3
        steps = plan_pass(draw_order, triangles, counts, firsts,
                          self.parts if pool is not None else 1,
                          min_total=self.min_density * width * height)
        if pool is not None and HAND_OVER in steps:
            # Outside the pass: a query is reset before it is written.
            lib.vkCmdResetQueryPool(cmd, pool, 0, HAND_OVER_QUERIES)
        lib.vkCmdBeginRenderPass(cmd, self._begin_info(framebuffer, width, height),
                                 vk.VK_SUBPASS_CONTENTS_INLINE)
        vp = s.viewport
        vp.x, vp.y, vp.width, vp.height, vp.minDepth, vp.maxDepth = 0, 0, width, height, 0, 1
        s.scissor.extent.width, s.scissor.extent.height = width, height
        lib.vkCmdSetViewport(cmd, 0, 1, vp)
        lib.vkCmdSetScissor(cmd, 0, 1, s.scissor)
        lib.vkCmdBindDescriptorSets(cmd, GRAPHICS, self.layout, 0, 1, frame.set0_array, 0,
                                    ffi.NULL)
        # Overlay lines first, like the course engine draws its axes: where a mesh edge
        # lies exactly on an axis the axis stays visible (depth test LESS).
        if frame.line_count:
            lib.vkCmdBindPipeline(cmd, GRAPHICS, self.pipelines.get(LINES))
            s.line_buffer[0] = frame.lines.handle
            lib.vkCmdBindVertexBuffers(cmd, 0, 1, s.line_buffer, s.zero)
            lib.vkCmdDraw(cmd, frame.line_count, 1, 0, 0)
        self.hand_overs = self._walk(cmd, steps, plan, lod, pool)
        lib.vkCmdEndRenderPass(cmd)

    def _walk(self, cmd: CData, steps: list[Step], plan: DrawPlan,
              lod: dict[int, tuple[VkBuffer, int, int]] | None, pool: CData) -> int:
        """Record ``steps`` (handover.plan_pass), binding what changes between draws;
        returns how many timestamps were written."""
        layout, zero, uint32 = self.layout, self._s.zero, vk.VK_INDEX_TYPE_UINT32
        batch = pipe = tex = vertices = indices = None
        first_index = index_count = written = 0
        for step in steps:
            if isinstance(step, str):   # HAND_OVER
                lib.vkCmdWriteTimestamp(cmd, BOTTOM_OF_PIPE, pool, written)
                written += 1
                continue
            i, first, count = step
            if i != batch:
                batch = i
                b_pipe, b_tex, b_vertex_array, b_vertices, b_indices, index_count = plan[i]
                level = lod.get(i) if lod else None
                first_index = 0
                if level is not None:
                    b_indices, first_index, index_count = level
                if b_pipe is not pipe:
                    lib.vkCmdBindPipeline(cmd, GRAPHICS, b_pipe)
                    pipe = b_pipe
                if b_tex is not tex:
                    lib.vkCmdBindDescriptorSets(cmd, GRAPHICS, layout, 1, 1, b_tex, 0, ffi.NULL)
                    tex = b_tex
                if b_vertices is not vertices:
                    lib.vkCmdBindVertexBuffers(cmd, 0, 1, b_vertex_array, zero)
                    vertices = b_vertices
                if b_indices is not indices:
                    lib.vkCmdBindIndexBuffer(cmd, b_indices, 0, uint32)
                    indices = b_indices
            lib.vkCmdDrawIndexed(cmd, index_count, count, first_index, 0, first)
        return written

    def _plan(self, polygon: PolygonMode) -> DrawPlan:
        """Per batch, what ``record`` binds and draws in polygon mode ``polygon``."""
        plan: DrawPlan = []
        tex_arrays: dict[int, CData] = {}
        for b in self.batches:
            kind = PipelineKind.for_batch(lit_scene=self.lit_scene, unlit=b.unlit,
                                          translucent=b.translucent, textured=b.textured,
                                          polygon=polygon, flat=b.flat, specular=b.specular)
            key = int(ffi.cast("uintptr_t", b.texture_set))
            tex = tex_arrays.setdefault(key, ffi.new("VkDescriptorSet[1]", [b.texture_set]))
            plan.append(BatchDraw(self.pipelines.get(kind), tex, b.vertex_buffers,
                                  b.mesh.vertices.handle, b.mesh.indices.handle,
                                  b.mesh.index_count))
        self._plans[polygon] = plan
        return plan

    def _begin_info(self, framebuffer: CData, width: int, height: int) -> CData:
        key = (int(ffi.cast("uintptr_t", framebuffer)), width, height)
        info = self._begin.get(key)
        if info is None:
            info = ffi.new("VkRenderPassBeginInfo*")
            info.sType = vk.VK_STRUCTURE_TYPE_RENDER_PASS_BEGIN_INFO
            info.renderPass = self.render_pass
            info.framebuffer = framebuffer
            info.renderArea.extent.width = width
            info.renderArea.extent.height = height
            info.clearValueCount = 3 if self.samples > 1 else 2
            info.pClearValues = self._s.clears
            self._begin[key] = info
        return info

    def forget_framebuffer(self, framebuffer: CData) -> None:
        """Drop cached begin infos of a framebuffer that is being destroyed."""
        addr = int(ffi.cast("uintptr_t", framebuffer))
        for key in [k for k in self._begin if k[0] == addr]:
            del self._begin[key]


__all__ = ["DEFAULT_PARTS", "HAND_OVER_QUERIES", "MIN_PART_TRIANGLES", "PARTS_VAR",
           "WINDOW_DENSITY", "BatchDraw", "DrawPlan", "PassRecorder", "pass_parts"]
