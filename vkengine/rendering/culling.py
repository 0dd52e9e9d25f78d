"""Scene animation and frustum culling as one compute pass (shaders/cull.comp).

Why: with the scene evaluated in numpy (scene.py) and culled and packed in numpy
(``cull_on_cpu``), the solar-system demo spent about 1 ms of Python a frame on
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
from ..gpu.lifetime import DeletionQueue
from ..gpu.memory import create_buffer, upload_buffer
from ..gpu.pipeline import PipelineLayout, load_shader
from ..gpu.tally import Tally
from ..gpu.vk import CData, ffi, lib, vk
from ..scene import Scene, SceneProgram
from . import layouts as L
from .batching import BatchPlan
from .frame import CullFrame, SceneFrame

MAX_DEPTH = 32
# "No parent / no animated node" in the records' uint32 fields. A numpy scalar of the
# fields' own type: numpy 2.5 refuses a Python int that does not fit an int32 operand.
NONE = np.uint32(0xFFFFFFFF)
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
    nodes["parent"] = np.where(src["parent"] >= 0, src["parent"].astype(np.uint32), NONE)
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


def instance_table(program: SceneProgram, plan: BatchPlan) -> np.ndarray:
    """(N,) ``layouts.CULL_INSTANCE`` records in the plan's draw order."""
    order = plan.order
    src = program.instances[order]
    n = src.shape[0]
    out = np.zeros(max(n, 1), dtype=L.CULL_INSTANCE)[:n]
    out["rel"] = src["rel"]
    out["bound"][:, :3] = plan.centre[order]
    out["bound"][:, 3] = plan.radius[order]
    out["node"] = np.where(src["node"] >= 0, src["node"].astype(np.uint32), NONE)
    out["material"] = src["material"]
    out["batch"] = plan.batch_of
    return out


def eye_position(view: np.ndarray) -> np.ndarray:
    """(3,) world-space eye position of a view matrix (rotation and translation only)."""
    eye: np.ndarray = -view[:3, :3].T @ view[:3, 3]
    return eye


def frustum_planes(clip: np.ndarray) -> np.ndarray:
    """(6, 4) planes (a, b, c, d), normalised, of Vulkan's clip volume in world space.

    Inside is ``a x + b y + c z + d >= 0`` for -w <= x, y <= w and 0 <= z <= w.
    """
    m = clip.astype(np.float64)
    planes = np.stack([m[3] + m[0], m[3] - m[0], m[3] + m[1], m[3] - m[1], m[2], m[3] - m[2]])
    norms = np.linalg.norm(planes[:, :3], axis=1, keepdims=True)
    # A far plane too far for float32 (far / near beyond ~1e7) comes out as (0, 0, 0, d):
    # no plane at all, so nothing is culled by it.
    flat = norms[:, 0] == 0.0
    planes[flat] = (0.0, 0.0, 0.0, 1.0)
    norms[flat] = 1.0
    unit: np.ndarray = planes / norms
    return unit


def cull_on_cpu(world: np.ndarray, plan: BatchPlan, planes: np.ndarray,
                ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The CPU twin of the compute pass, with whole-array numpy.

    ``world`` (N, 4, 4) in scene order, ``plan`` the batches with each instance's mesh
    bounding sphere in model space, ``planes`` (6, 4) from ``frustum_planes``. Returns the
    visible instances' scene indices in draw order,
    batch by batch; per batch (B,) how many; and per instance (N,) the world-space
    bounding-sphere centres (3 columns) and radii, for the batch distances.
    """
    c, order = plan.centre, plan.order
    wc = (world[:, :3, 3] + world[:, :3, 0] * c[:, 0:1] + world[:, :3, 1] * c[:, 1:2]
          + world[:, :3, 2] * c[:, 2:3])
    # Elementwise over (N,) columns: numpy's reductions over tiny axes cost ~5x more.
    sq = world[:, :3, :3] ** 2
    cols = sq[:, 0, :] + sq[:, 1, :] + sq[:, 2, :]          # squared axis lengths
    scale = np.sqrt(np.maximum(np.maximum(cols[:, 0], cols[:, 1]), cols[:, 2]))
    r = scale * plan.radius
    dist = planes[:, :3] @ wc.T + planes[:, 3:4]            # (6, N) signed distances
    nearest = dist[0]
    for row in dist[1:]:
        nearest = np.minimum(nearest, row)
    inside = (nearest >= -r)[order]
    counts = np.bincount(plan.batch_of[inside], minlength=len(plan))
    return order[inside], counts, wc, r


class GpuCulling:
    """The compute pass for one ``SceneRenderer`` (module docs).

    ``frames`` are the renderer's per-frame parts: each gets its ``CullFrame`` here and its
    draw buffer is what the pass fills; ``tally`` counts what the pass creates (the
    renderer's, for ``--stats``; default: the context's).
    """

    def __init__(self, ctx: Context, scene: Scene, plan: BatchPlan, frames: list[SceneFrame],
                 tally: Tally | None = None) -> None:
        self.ctx = ctx
        self.tally = ctx.tally if tally is None else tally
        self.deletions = DeletionQueue()
        self.batch_count = len(plan)
        self.instance_count = scene.instance_count
        self.groups = -(-self.instance_count // WORKGROUP)
        with self.deletions.guard():
            self._build(scene, plan, frames)

    def _build(self, scene: Scene, plan: BatchPlan, frames: list[SceneFrame]) -> None:
        ctx, dev, q = self.ctx, self.ctx.device, self.deletions
        program = scene.program
        static = [
            instance_table(program, plan),
            node_table(program),
            program.segments.astype(np.float32),
        ]
        tally = self.tally
        self._static = [q.adopt(upload_buffer(ctx, data, _STORAGE, tally=tally) if data.size
                                else create_buffer(ctx, 16, _STORAGE, tally=tally,
                                                   use="device"))
                        for data in static]
        self._freq = phase_frequencies(program)
        self.phase_count = int(self._freq.shape[0])
        self._turns = np.empty_like(self._freq)
        self.set_layout = ds.create_layout(ctx, [ds.SSBO] * 7, vk.VK_SHADER_STAGE_COMPUTE_BIT)
        q.push(lambda: vk.vkDestroyDescriptorSetLayout(dev, self.set_layout, None))
        self.pool = ds.create_pool(ctx, len(frames), {ds.SSBO: 7 * len(frames)})
        q.push(lambda: vk.vkDestroyDescriptorPool(dev, self.pool, None))
        sets = ds.allocate_sets(ctx, self.pool, self.set_layout, len(frames), tally=tally)
        for frame, dset in zip(frames, sets, strict=True):
            cull = CullFrame.create(ctx, self.phase_count, self.batch_count, tally, q)
            ds.write_buffers(ctx, dset, [(ds.SSBO, b.handle, b.size) for b in (
                *self._static, cull.input, frame.draws, cull.visible, cull.far)])
            cull.set_array = ffi.new("VkDescriptorSet[1]", [dset])
            cull.header["instance_count"] = self.instance_count
            frame.cull = cull
        self.layout = q.adopt(PipelineLayout.create(ctx, [self.set_layout]))
        module = load_shader(ctx, "cull.comp.spv")
        try:
            stage = vk.VkPipelineShaderStageCreateInfo(stage=vk.VK_SHADER_STAGE_COMPUTE_BIT,
                                                       module=module, pName="main")
            info = vk.VkComputePipelineCreateInfo(stage=stage, layout=self.layout.handle)
            self.pipeline = vk.vkCreateComputePipelines(dev, ctx.pipeline_cache, 1, [info],
                                                        None)[0]
        finally:
            vk.vkDestroyShaderModule(dev, module, None)
        q.push(lambda: vk.vkDestroyPipeline(dev, self.pipeline, None))
        # Compute writes -> vertex shader reads, and host reads (statistics, batch order).
        self._barrier = ffi.new("VkMemoryBarrier*")
        self._barrier.sType = vk.VK_STRUCTURE_TYPE_MEMORY_BARRIER
        self._barrier.srcAccessMask = vk.VK_ACCESS_SHADER_WRITE_BIT
        self._barrier.dstAccessMask = vk.VK_ACCESS_SHADER_READ_BIT | vk.VK_ACCESS_HOST_READ_BIT
        self._dst_stages = (vk.VK_PIPELINE_STAGE_VERTEX_SHADER_BIT
                            | vk.VK_PIPELINE_STAGE_HOST_BIT)

    @staticmethod
    def set_camera(cull: CullFrame, planes: np.ndarray, eye: np.ndarray,
                   back: np.ndarray) -> None:
        """A frame's camera (its previous submission is done): ``planes`` (6, 4) frustum
        planes, ``eye`` (3,) the eye and ``back`` (3,) the unit direction behind it, all
        world space."""
        h = cull.header
        h["planes"][0] = planes
        h["eye"][0, :3] = eye
        h["hidden"][0, :3] = eye + back

    def prepare(self, cull: CullFrame, t: float) -> None:
        """Write a frame's phases for time ``t`` (its previous submission is done)."""
        if self.phase_count:
            # fract(t / period) in float64, then float32 (module docs).
            turns = np.multiply(self._freq, t, out=self._turns)
            np.subtract(turns, np.floor(turns), out=cull.phases, casting="same_kind")

    def record(self, cmd: CData, cull: CullFrame) -> None:
        """The compute pass and its barrier (outside any render pass)."""
        lib.vkCmdBindPipeline(cmd, vk.VK_PIPELINE_BIND_POINT_COMPUTE, self.pipeline)
        lib.vkCmdBindDescriptorSets(cmd, vk.VK_PIPELINE_BIND_POINT_COMPUTE,
                                    self.layout.handle, 0, 1, cull.set_array, 0, ffi.NULL)
        lib.vkCmdDispatch(cmd, self.groups, 1, 1)
        lib.vkCmdPipelineBarrier(cmd, vk.VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT,
                                 self._dst_stages, 0, 1, self._barrier, 0, ffi.NULL, 0,
                                 ffi.NULL)
        cull.has_result = True

    @staticmethod
    def visible(cull: CullFrame) -> np.ndarray:
        """(B,) visible instances per batch in the frame's last finished submission."""
        return cull.visible_view.copy()

    @staticmethod
    def take_sizes(cull: CullFrame) -> np.ndarray | None:
        """(B,) per batch, the largest world scale / depth of its visible instances'
        bounding spheres' nearest points from the frame's last finished submission (None
        before one; large where one reaches the eye): ``lod.screen_sizes`` times ``w``, and
        zero them for the next. Call before ``take_far``."""
        sizes = cull.size_view.astype(np.float64) if cull.has_result else None
        cull.size_view[:] = 0.0
        return sizes

    @staticmethod
    def take_far(cull: CullFrame) -> np.ndarray | None:
        """(B,) batch distances from the frame's last finished submission (None before one),
        and zero its outputs for the next."""
        far = cull.far_view.copy() if cull.has_result else None
        cull.far_view[:] = 0.0
        cull.visible_view[:] = 0
        return far

    def destroy(self) -> None:
        """Destroy in reverse order of creation (idempotent)."""
        self.deletions.flush()
