"""Scene animation and frustum culling as one compute pass (shaders/cull.comp).

Why: with the scene evaluated in numpy (scene.py) and culled and packed in numpy
(``SceneRenderer._write_draws``), the solar-system demo spent about 1 ms of Python a frame on
its 2,024 instances, 10 to 15 % of a frame. Here the CPU uploads, once, everything about the
scene that does not change (each instance's node, constant matrix, bounding sphere, material
and batch; each animated node's parent, constant matrix, rotation axis and curve segments) and
per frame writes only the frame's phases: ``fract(t / period)`` of every timed rotation and
curve, computed in float64 so that long-running animations stay exact (float32 ``t`` would
drift by a degree after a few hours). The compute shader, one invocation per instance, does the
rest and writes the draw records, so Python's work per frame no longer grows with the number
of instances.

Culled instances are not packed out: each keeps its slot (the draws stay one instanced draw
per batch, sizes known when recording) with a matrix that collapses it to a point behind the
eye, which the clipper rejects. Packing would need the counts on the GPU, i.e. indirect
draws, and on lavapipe 15 of those made the demo's frame 3 ms slower (measured; it seems to
drain its rasteriser before reading each command), several times what drawing a few culled
instances costs.

The batch order (opaque near to far, translucent far to near) needs each batch's distance,
which the shader also writes, with the number of visible instances per batch (statistics);
the renderer uses the distances of the slot's previous frame (two frames late: an ordering
heuristic, harmless to lag) and computes them on the CPU for a slot's first frame.

Used for scenes of ``renderer.GPU_CULLING_MIN_INSTANCES`` instances or more, unless the tree
of animated nodes is deeper than ``MAX_DEPTH`` (the shader walks each instance's chain of
nodes): the CPU path serves those.
"""

from __future__ import annotations

import numpy as np

from ..gpu import descriptors as ds
from ..gpu.context import Context
from ..gpu.memory import Buffer, create_buffer, upload_buffer
from ..gpu.pipeline import load_shader
from ..gpu.vk import ffi, lib, vk
from ..scene import Scene, SceneProgram
from . import layouts as L
from .counting import ResourceCount

MAX_DEPTH = 32
NONE = 0xFFFFFFFF
ROTATE, CURVE, ALIGN, SPIN = 1, 2, 4, 8
WORKGROUP = 64


_STORAGE = vk.VK_BUFFER_USAGE_STORAGE_BUFFER_BIT


def supported(scene: Scene) -> bool:
    """Whether the compute path can draw this scene (module docs)."""
    return scene.program.depth <= MAX_DEPTH


def phase_frequencies(program: SceneProgram) -> np.ndarray:
    """(R + C,) float64 turns per second: the rotations', then the curves'; the shader's
    ``phases[]`` are ``fract(t * frequency)`` in this order."""
    return np.concatenate((1.0 / program.rotations["period"], 1.0 / program.curves["period"]))


def node_table(program: SceneProgram) -> np.ndarray:
    """(K,) ``layouts.CULL_NODE`` records of the scene's animated nodes, in the program's order."""
    src = program.nodes
    k = program.node_count
    nodes = np.zeros(max(k, 1), dtype=L.CULL_NODE)[:k]
    if not k:
        return nodes
    rotations, curves = program.rotations, program.curves
    nodes["pre"] = src["pre"]
    nodes["parent"] = np.where(src["parent"] >= 0, src["parent"], NONE)
    for field, flag in (("rotation", ROTATE), ("spin", SPIN)):
        has = np.flatnonzero(src[field] >= 0)
        rows = src[field][has]
        nodes["flags"][has] |= flag
        out = "axis" if field == "rotation" else "spin"
        nodes[out][has, :3] = rotations["axis"][rows]
        nodes[out][has, 3] = rows   # the rotation's index in phases[]
    has = np.flatnonzero(src["curve"] >= 0)
    rows = src["curve"][has]
    nodes["flags"][has] |= CURVE | np.where(curves["align"][rows], ALIGN, 0).astype(np.uint32)
    nodes["curve"][has] = len(rotations) + rows
    nodes["seg_offset"][has] = curves["seg_offset"][rows]
    nodes["seg_count"][has] = curves["seg_count"][rows]
    return nodes


def instance_table(program: SceneProgram, order: np.ndarray, batch_of: np.ndarray,
                   centre: np.ndarray, radius: np.ndarray) -> np.ndarray:
    """(N,) ``layouts.CULL_INSTANCE`` records in draw order ``order`` (scene index per
    sorted position)."""
    src = program.instances[order]
    n = src.shape[0]
    out = np.zeros(max(n, 1), dtype=L.CULL_INSTANCE)[:n]
    out["rel"] = src["rel"]
    out["bound"][:, :3] = centre[order]
    out["bound"][:, 3] = radius[order]
    out["node"] = np.where(src["node"] >= 0, src["node"], NONE)
    out["material"] = src["material"]
    out["batch"] = batch_of
    return out


class _Slot:
    def __init__(self, ctx: Context, phases: int, batches: int, count: ResourceCount) -> None:
        self.far = self.visible = None
        self.input = count.buffer(
            create_buffer(ctx, L.CULL_HEADER.itemsize + 4 * max(phases, 1), _STORAGE))
        try:
            self.visible = count.buffer(create_buffer(ctx, 4 * max(batches, 1), _STORAGE))
            self.far = count.buffer(create_buffer(ctx, 4 * max(batches, 1), _STORAGE))
        except BaseException:
            self.destroy()   # out of memory, typically: the buffers made so far go too
            raise
        self.header = self.input.view(L.CULL_HEADER, 1)
        self.phases = np.frombuffer(self.input.mapped, dtype=np.float32, count=phases,
                                    offset=L.CULL_HEADER.itemsize)
        self.visible_view = self.visible.view(np.uint32, batches)
        self.far_view = self.far.view(np.float32, batches)
        self.set_array = None
        self.has_result = False   # a frame of this slot has run: far and visible are valid

    def destroy(self) -> None:
        for b in (self.far, self.visible, self.input):
            if b is not None:
                b.destroy()


class GpuCulling:
    """The compute pass for one ``SceneRenderer`` (module docs).

    ``draws`` are the renderer's per-slot draw buffers, which the pass fills; ``count``
    counts what the pass creates (the renderer's, for ``--stats``).
    """

    def __init__(self, ctx: Context, scene: Scene, order: np.ndarray, batch_of: np.ndarray,
                 centre: np.ndarray, radius: np.ndarray, draws: list[Buffer],
                 count: ResourceCount | None = None) -> None:
        self.ctx = ctx
        self.count = count if count is not None else ResourceCount()
        self._destroyers: list = []   # undone in reverse order, as in SceneRenderer
        self.batch_count = int(batch_of.max()) + 1 if batch_of.size else 0
        self.instance_count = scene.instance_count
        self.groups = -(-self.instance_count // WORKGROUP)
        try:
            self._build(scene, order, batch_of, centre, radius, draws)
        except BaseException:
            self.destroy()
            raise

    def _build(self, scene: Scene, order: np.ndarray, batch_of: np.ndarray,
               centre: np.ndarray, radius: np.ndarray, draws: list[Buffer]) -> None:
        ctx, dev = self.ctx, self.ctx.device
        program = scene.program
        static = [
            instance_table(program, order, batch_of, centre, radius),
            node_table(program),
            program.segments.astype(np.float32),
        ]
        self._static = []
        for data in static:
            buf = self.count.buffer(upload_buffer(ctx, data, _STORAGE) if data.size
                                    else create_buffer(ctx, 16, _STORAGE))
            self._destroyers.append(buf.destroy)
            self._static.append(buf)
        self._freq = phase_frequencies(program)
        self.phase_count = int(self._freq.shape[0])
        self._turns = np.empty_like(self._freq)
        self.slots = []
        for _ in draws:
            slot = _Slot(ctx, self.phase_count, self.batch_count, self.count)
            self._destroyers.append(slot.destroy)
            self.slots.append(slot)
        self.set_layout = ds.create_layout(ctx, [ds.SSBO] * 7, vk.VK_SHADER_STAGE_COMPUTE_BIT)
        self._destroyers.append(
            lambda: vk.vkDestroyDescriptorSetLayout(dev, self.set_layout, None))
        self.pool = ds.create_pool(ctx, len(draws), {ds.SSBO: 7 * len(draws)})
        self._destroyers.append(lambda: vk.vkDestroyDescriptorPool(dev, self.pool, None))
        sets = self.count.sets(ds.allocate_sets(ctx, self.pool, self.set_layout, len(draws)))
        for slot, dset, draw in zip(self.slots, sets, draws, strict=True):
            ds.write_buffers(ctx, dset, [(ds.SSBO, b.handle, b.size) for b in (
                *self._static, slot.input, draw, slot.visible, slot.far)])
            slot.set_array = ffi.new("VkDescriptorSet[1]", [dset])
        self.layout = vk.vkCreatePipelineLayout(dev, vk.VkPipelineLayoutCreateInfo(
            setLayoutCount=1, pSetLayouts=[self.set_layout]), None)
        self._destroyers.append(lambda: vk.vkDestroyPipelineLayout(dev, self.layout, None))
        module = load_shader(ctx, "cull.comp.spv")
        try:
            stage = vk.VkPipelineShaderStageCreateInfo(stage=vk.VK_SHADER_STAGE_COMPUTE_BIT,
                                                       module=module, pName="main")
            info = vk.VkComputePipelineCreateInfo(stage=stage, layout=self.layout)
            self.pipeline = vk.vkCreateComputePipelines(dev, None, 1, [info], None)[0]
        finally:
            vk.vkDestroyShaderModule(dev, module, None)
        self._destroyers.append(lambda: vk.vkDestroyPipeline(dev, self.pipeline, None))
        for slot in self.slots:
            slot.header["instance_count"] = self.instance_count
        # Compute writes -> vertex shader reads, and host reads (statistics, batch order).
        self._barrier = ffi.new("VkMemoryBarrier*")
        self._barrier.sType = vk.VK_STRUCTURE_TYPE_MEMORY_BARRIER
        self._barrier.srcAccessMask = vk.VK_ACCESS_SHADER_WRITE_BIT
        self._barrier.dstAccessMask = vk.VK_ACCESS_SHADER_READ_BIT | vk.VK_ACCESS_HOST_READ_BIT
        self._dst_stages = (vk.VK_PIPELINE_STAGE_VERTEX_SHADER_BIT
                            | vk.VK_PIPELINE_STAGE_HOST_BIT)

    def set_camera(self, slot_index: int, planes: np.ndarray, eye: np.ndarray,
                   back: np.ndarray) -> None:
        """Slot ``slot_index``'s camera (its previous frame is done): ``planes`` (6, 4)
        frustum planes, ``eye`` (3,) the eye and ``back`` (3,) the unit direction behind it,
        all world space."""
        h = self.slots[slot_index].header
        h["planes"][0] = planes
        h["eye"][0, :3] = eye
        h["hidden"][0, :3] = eye + back

    def prepare(self, slot_index: int, t: float) -> None:
        """Write slot ``slot_index``'s phases for time ``t`` (its previous frame is done)."""
        slot = self.slots[slot_index]
        if self.phase_count:
            # fract(t / period) in float64, then float32 (module docs).
            turns = np.multiply(self._freq, t, out=self._turns)
            np.subtract(turns, np.floor(turns), out=slot.phases, casting="same_kind")

    def record(self, cmd: object, slot_index: int) -> None:
        """The compute pass and its barrier (outside any render pass)."""
        slot = self.slots[slot_index]
        lib.vkCmdBindPipeline(cmd, vk.VK_PIPELINE_BIND_POINT_COMPUTE, self.pipeline)
        lib.vkCmdBindDescriptorSets(cmd, vk.VK_PIPELINE_BIND_POINT_COMPUTE, self.layout, 0, 1,
                                    slot.set_array, 0, ffi.NULL)
        lib.vkCmdDispatch(cmd, self.groups, 1, 1)
        lib.vkCmdPipelineBarrier(cmd, vk.VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT,
                                 self._dst_stages, 0, 1, self._barrier, 0, ffi.NULL, 0,
                                 ffi.NULL)
        slot.has_result = True

    def visible(self, slot_index: int) -> np.ndarray:
        """(B,) visible instances per batch in the slot's last finished frame."""
        return self.slots[slot_index].visible_view.copy()

    def take_far(self, slot_index: int) -> np.ndarray | None:
        """(B,) batch distances from the slot's last finished frame (None before one), and
        zero the slot's outputs for its next frame."""
        slot = self.slots[slot_index]
        far = slot.far_view.copy() if slot.has_result else None
        slot.far_view[:] = 0.0
        slot.visible_view[:] = 0
        return far

    def destroy(self) -> None:
        while self._destroyers:
            self._destroyers.pop()()
