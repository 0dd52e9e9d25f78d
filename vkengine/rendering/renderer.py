"""Draws a loaded scene into any framebuffer of a compatible render pass.

Set-up (once): GPU copies of every distinct mesh and texture, one descriptor set per
texture, a material buffer, pipelines (pipelines.py), and the batches: instances sorted by
(translucency, texture, mesh) so that each batch is one instanced draw whose per-draw
data (world and normal matrices, material index) sits contiguously in a storage buffer.

Per frame: ``prepare`` writes the frame's inputs into its ``SceneFrame`` (frame.py) and
``record`` issues a handful of raw ``vulkan.lib`` calls per batch (record.py). By default a
compute pass (culling.py) evaluates the animation and culls on the GPU, so Python's work per
frame grows with the number of batches, not of objects. The CPU path (very deep node trees,
or ``RenderOptions(gpu_culling=False)``) evaluates the scene in numpy, culls it with
``culling.cull_on_cpu`` and writes the visible instances' per-draw data with one numpy copy.
Both draw the same instances in the same order. Lights are packed by lights.py, the overlay
lines made by lines.py.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..gpu import choices
from ..gpu import descriptors as ds
from ..gpu.context import Context
from ..gpu.image import create_sampler
from ..gpu.lifetime import DeletionQueue
from ..gpu.memory import Buffer, create_buffer
from ..gpu.pipeline import PipelineLayout, create_render_pass
from ..gpu.tally import Tally
from ..gpu.vk import CData, VkBuffer, VkDescriptorSetLayout, VkSampler, ffi, vk
from ..interrupts import uninterrupted
from ..log import child
from ..modes import PolygonMode, Shading
from ..scene import Frame, Scene
from ..scene.loader import read_named
from . import layouts as L
from . import lines, lod
from .batching import Batch, BatchPlan, draw_order, plan_batches
from .camera import framing_camera, perspective
from .counting import ResourceCount
from .culling import GpuCulling, cull_on_cpu, eye_position, frustum_planes
from .culling import supported as gpu_culling_supported
from .frame import FRAMES_IN_FLIGHT, FrameData, SceneFrame
from .lights import LightTable
from .pipelines import PipelineCache, PipelineKind, batch_specular
from .record import HAND_OVER_QUERIES, PassRecorder, pass_parts
from .resources import GpuMesh, GpuTexture, MeshCache, ModelPrefetch, TextureCache, uv_warnings

_log = child(__name__)

# Below this many instances the CPU path costs less than building the compute pipeline
# (LLVM compiles it on lavapipe: ~0.1 s more before a one-frame render's first pixel).
GPU_CULLING_MIN_INSTANCES = 64


@dataclass
class RenderOptions:
    """What the user can switch; ``samples`` is clamped to what the device offers."""

    shading: Shading = "phong"  # "phong" (per fragment) or "gouraud" (per vertex)
    axes: bool = False
    paths: bool = False
    normals: bool = False
    polygon: PolygonMode | None = None  # None: fill if lit, else line
    samples: int | None = None  # None: 4 on a GPU, 1 on a CPU device (gpu/choices.pick_samples)
    background: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 1.0)
    # Animate and cull on the GPU (culling.py): None for scenes of GPU_CULLING_MIN_INSTANCES
    # or more instances, True for any scene (if its tree is not too deep), False never.
    gpu_culling: bool | None = None
    # Level of detail (lod.py): instances far enough away are drawn from coarser index
    # buffers of their model, within a screen error budget; False: always the full mesh.
    lod: bool = True


@dataclass
class Stats:
    buffers: int = 0
    textures: int = 0
    descriptor_sets: int = 0
    draws: int = 0
    triangles: int = 0
    instances: int = 0
    culled: int = 0     # instances outside the view frustum in the last frame
    meshes: int = 0
    samples: int = 1    # MSAA count used
    hand_overs: int = 0  # lavapipe: timestamps that cut the last pass into parts (record.py)
    # The device's memory (gpu/allocator.py), for everything on it, not only this scene:
    # blocks (per memory type), live VkDeviceMemory objects, bytes bound, largest free range.
    memory_blocks: str = "0"
    memory_objects: int = 0
    memory_bytes_in_use: int = 0
    largest_free_range: int = 0

    def lines(self) -> list[str]:
        return [f"{k.replace('_', ' ')}: {v}" for k, v in self.__dict__.items()]


@dataclass
class SceneLayouts:
    """The scene's descriptor set layouts and their pipeline layout: set 0 per frame
    (uniforms, draws, materials, lights), set 1 per texture (one immutable sampler)."""

    set0: VkDescriptorSetLayout
    sampler: VkSampler
    set1: VkDescriptorSetLayout
    pipeline: PipelineLayout
    deletions: DeletionQueue

    @classmethod
    def create(cls, ctx: Context) -> SceneLayouts:
        dev, q = ctx.device, DeletionQueue()
        with q.guard():
            set0 = ds.create_layout(ctx, [ds.UBO, ds.SSBO, ds.SSBO, ds.UBO])
            q.push(lambda: vk.vkDestroyDescriptorSetLayout(dev, set0, None))
            # One sampler (trilinear, repeat) serves every texture: an immutable part of
            # the texture set layout.
            sampler = create_sampler(ctx)
            q.push(lambda: vk.vkDestroySampler(dev, sampler, None))
            set1 = ds.create_layout(ctx, [ds.SAMPLER], vk.VK_SHADER_STAGE_FRAGMENT_BIT,
                                    immutable_sampler=sampler)
            q.push(lambda: vk.vkDestroyDescriptorSetLayout(dev, set1, None))
            pipeline = q.adopt(PipelineLayout.create(ctx, [set0, set1]))
        return cls(set0, sampler, set1, pipeline, q)

    def destroy(self) -> None:
        self.deletions.flush()


@dataclass
class DrawState:
    """What the last frames chose, for the next frame and for ``stats``: the batches'
    draw order, the slot ``prepare`` last wrote and the batches ``record`` last drew from
    a coarser level (batch -> index buffer, first index, index count; lod.draws)."""

    order: list[int]
    slot: int = 0
    lod: dict[int, tuple[VkBuffer, int, int]] = field(default_factory=dict)


class SceneRenderer:
    """GPU state for one scene and one colour format; see the module docstring.

    ``frames``: how many frames may be in flight (each gets a ``SceneFrame``).
    ``hand_over_density``: the fewest triangles per pixel a pass is handed to lavapipe's
    rasterisers in parts at (record.py; a window passes ``WINDOW_DENSITY``).
    """

    def __init__(self, ctx: Context, scene: Scene, color_format: int, final_layout: int,
                 options: RenderOptions | None = None, frames: int = FRAMES_IN_FLIGHT,
                 prefetch: ModelPrefetch | None = None, meshes: MeshCache | None = None,
                 textures: TextureCache | None = None,
                 hand_over_density: float = 0.0) -> None:
        self.ctx = ctx
        self.hand_over_density = hand_over_density
        self.scene = scene
        self.options = options or RenderOptions()
        self.color_format = color_format
        # The device's depth format (choices.depth_format), of the render pass and targets.
        self.depth_format = ctx.depth_format
        # Line and point drawing need fillModeNonSolid.
        choices.check_polygon(ctx.limits, self.polygon, ctx.device_name,
                              _polygon_origin(scene, self.options.polygon))
        # Multisampled lines resolve to partial coverage, dimming the aliased one-pixel
        # wireframe the course draws; so MSAA is for filled scenes only.
        cpu = ctx.info.kind == vk.VK_PHYSICAL_DEVICE_TYPE_CPU
        self.samples = choices.pick_samples(ctx.limits, cpu, ctx.device_name,
                                            self.options.samples, self.polygon)
        # What this renderer holds, for --stats: what it creates is counted in its own
        # tally (a child of the context's) by the gpu layer as it makes it.
        self.count = ResourceCount(Tally(parent=ctx.tally))
        self.deletions = q = DeletionQueue()
        # Last of all (pushed first): the memory blocks left empty go back to the device.
        q.push(ctx.allocator.trim)
        # Caches passed in are shared with other renders (vkengine.Renderer) and outlive
        # this one: they are not destroyed here.
        self.meshes = meshes if meshes is not None else MeshCache(ctx, prefetch)
        self.textures = textures if textures is not None else TextureCache(ctx)
        for cache, shared in ((self.meshes, meshes), (self.textures, textures)):
            if shared is None:
                q.adopt(cache)
        with q.guard():
            self.render_pass = create_render_pass(ctx, color_format, self.depth_format,
                                                  self.samples, final_layout)
            q.push(lambda: vk.vkDestroyRenderPass(ctx.device, self.render_pass, None))
            self.layouts = q.adopt(SceneLayouts.create(ctx))
            # The shaders see the lights sorted by kind, with the counts as constants.
            self.lights = LightTable(ctx, scene.lights, scene.path)
            self.pipelines = q.adopt(PipelineCache(ctx, self.render_pass,
                                                   self.layouts.pipeline.handle, self.samples,
                                                   self.options.shading, self.lights.counts))
            # The pipeline the scene needs first, compiled while models are still read.
            self.pipelines.get(PipelineKind.for_batch(
                lit_scene=scene.has_lights, unlit=False, translucent=False, textured=True,
                polygon=self.polygon,
                specular=bool(scene.program.materials["specular"].any())))
            gpu_meshes, gpu_textures = self._read_assets()
            self.pool = ds.create_pool(ctx, frames + len(gpu_textures),
                                       {ds.UBO: 2 * frames, ds.SSBO: 2 * frames,
                                        ds.SAMPLER: len(gpu_textures)})
            q.push(lambda: vk.vkDestroyDescriptorPool(ctx.device, self.pool, None))
            self.materials = q.adopt(self._material_buffer())
            self.plan, self.batches = self._plan_batches(gpu_meshes, gpu_textures)
            self.slots, self.culling = self._build_frames(frames)
            self.recorder = PassRecorder(self.render_pass, self.layouts.pipeline.handle,
                                         self.samples, self.options.background, self.batches,
                                         self.pipelines, scene.has_lights, pass_parts(ctx),
                                         self.hand_over_density)
        # The batches whose model has levels (built once per model, on a worker thread).
        self.lods = ([(i, ml) for i, b in enumerate(self.batches)
                      if (ml := lod.start(b.mesh)) is not None] if self.options.lod else [])
        self.instance_material = np.asarray(scene.instance_material, dtype=np.uint32)
        self.drawn = DrawState(list(range(len(self.batches))))

    # -- set-up -------------------------------------------------------------------------

    def _read_assets(self) -> tuple[list[GpuMesh], list[GpuTexture]]:
        """The scene's meshes and textures, memoised by path (the white texture serves
        untextured draws); the camera of a scene without one, framing the meshes."""
        scene = self.scene
        gpu_meshes = [read_named(scene, self.meshes.get, p) for p in scene.model_files]
        self.count.meshes(gpu_meshes)
        if not scene.camera_written:   # the syntax before 2020/21 has no camera
            scene.camera = framing_camera(
                scene, np.array([m.centre for m in gpu_meshes] or [np.zeros(3)]),
                np.array([m.radius for m in gpu_meshes] or [0.0]))
            scene.camera_written = True
        for line in uv_warnings(scene, gpu_meshes):
            _log.warning("%s", line)
        gpu_textures = [read_named(scene, self.textures.get, p)
                        for p in scene.program.texture_files]
        self.count.textures(gpu_textures)
        return gpu_meshes, gpu_textures

    def _material_buffer(self) -> Buffer:
        """The materials: static, one buffer shared by all frames."""
        scene = self.scene
        mats = np.zeros(max(len(scene.materials), 1), dtype=L.MATERIAL)
        for i, m in enumerate(scene.materials):
            mats[i]["diffuse"] = (*m.diffuse, 1.0)
            mats[i]["ambient"] = (*m.ambient, 1.0)
            mats[i]["specular"] = (*m.specular, 1.0)
            mats[i]["emissive"] = (*m.emissive, 1.0)
            mats[i]["shininess"] = m.shininess
        buffer = create_buffer(self.ctx, mats.nbytes, vk.VK_BUFFER_USAGE_STORAGE_BUFFER_BIT,
                               tally=self.count.made, use="stream")
        buffer.write(mats)
        return buffer

    def _build_frames(self, frames: int) -> tuple[list[SceneFrame], GpuCulling | None]:
        """The frame slots, each with its descriptor set 0, and the culling pass where the
        scene takes it."""
        ctx, scene, q, tally = self.ctx, self.scene, self.deletions, self.count.made
        queries = HAND_OVER_QUERIES if pass_parts(ctx) > 1 else 0
        slots = [SceneFrame.create(ctx, i, scene.instance_count, len(scene.lights),
                                   tally, q, queries) for i in range(frames)]
        for sf in slots:
            sf.batch_first = list(self.plan.firsts)
            sf.batch_count = list(self.plan.counts)
        culling = None
        use_gpu = self.options.gpu_culling
        if use_gpu is None:
            use_gpu = scene.instance_count >= GPU_CULLING_MIN_INSTANCES
        if use_gpu and scene.instance_count and gpu_culling_supported(scene):
            culling = q.adopt(GpuCulling(ctx, scene, self.plan, slots, tally))
        set0 = ds.allocate_sets(ctx, self.pool, self.layouts.set0, frames, tally=tally)
        for sf, dset in zip(slots, set0, strict=True):
            sf.set0_array = ffi.new("VkDescriptorSet[1]", [dset])
            ds.write_buffers(ctx, dset, [
                (ds.UBO, sf.uniforms.handle, sf.uniforms.size),
                (ds.SSBO, sf.draws.handle, sf.draws.size),
                (ds.SSBO, self.materials.handle, self.materials.size),
                (ds.UBO, sf.lights.handle, sf.lights.size),
            ])
        return slots, culling

    def _plan_batches(self, gpu_meshes: list[GpuMesh], gpu_textures: list[GpuTexture]
                      ) -> tuple[BatchPlan, list[Batch]]:
        """The batch plan, with each instance's mesh bounding sphere (for culling and
        ordering batches), and the batches with their texture sets and vertex buffers."""
        ctx, scene = self.ctx, self.scene
        plan = plan_batches(
            scene.program, np.array([t.translucent for t in gpu_textures], dtype=bool),
            np.array([m.centre for m in gpu_meshes]), np.array([m.radius for m in gpu_meshes]))
        tex_sets = ds.allocate_sets(ctx, self.pool, self.layouts.set1, len(gpu_textures),
                                    tally=self.count.made)
        for dset, tex in zip(tex_sets, gpu_textures, strict=True):
            ds.write_image(ctx, dset, tex.image.view, self.layouts.sampler)
        batches = []
        specular = batch_specular(scene.program, plan)
        for (first, count, model, tex, translucent, unlit, flat), shiny in zip(
                plan.batches.tolist(), specular, strict=True):
            mesh = gpu_meshes[model]
            batches.append(Batch(mesh, tex_sets[tex], first, count, translucent, unlit=unlit,
                                 textured=tex != 0, flat=flat, specular=shiny,
                                 vertex_buffers=ffi.new("VkBuffer[1]", [mesh.vertices.handle])))
        return plan, batches

    @property
    def polygon(self) -> PolygonMode:
        """The polygon mode in use: scenes without lights are wireframe, as in the course,
        except those with textures or colours (``Scene.filled_unlit``)."""
        if self.options.polygon:
            return self.options.polygon
        return "fill" if self.scene.has_lights or self.scene.filled_unlit else "line"

    # -- per frame ----------------------------------------------------------------------

    def camera_matrices(self, width: int, height: int) -> tuple[np.ndarray, np.ndarray]:
        """The scene camera's (view, projection) for a target of this size."""
        cam = self.scene.camera
        proj = perspective(cam.fov, width / max(height, 1), cam.near, cam.far)
        return cam.view_matrix(), proj

    def prepare(self, frame: FrameData, t: float, view: np.ndarray, proj: np.ndarray) -> None:
        """Write everything ``frame`` needs to draw scene time ``t`` into its ``SceneFrame``
        (which this sets as ``frame.scene``).

        The frame's previous submission must have finished (its fence waited for).
        """
        sf = frame.scene = self.slots[frame.index]
        self.drawn.slot = frame.index
        # What depends on the camera only is rewritten when the camera moved.
        camera = view.tobytes() + proj.tobytes()
        moved = camera != sf.camera
        if moved:
            sf.camera = camera
            self._write_camera(sf, view, proj)
        state = None
        if self.culling is not None:
            cull = sf.cull
            assert cull is not None  # GpuCulling gave every slot its part
            self.culling.prepare(cull, t)
            if self.lods:
                sizes = GpuCulling.take_sizes(cull)
                if sizes is not None:
                    sf.lod_sizes = lod.from_gpu(sizes, proj)
            far = self.culling.take_far(cull)
            if far is not None:
                self._order_batches(far)
            else:  # the frame's first submission: the batch order from the CPU
                state = self.scene.evaluate(t)
                self._write_draws(sf, state, view, proj)
        elif self.scene.instance_count and (moved or self.scene.animated):
            # A still scene seen from where this frame last saw it draws what it drew: its
            # draws, their culling and order stay (the course's test_4_6, four textured
            # models on a grass plane, ../shared/reference/phase4/: 0.2 ms of Python a frame).
            state = self.scene.evaluate(t)
            self._write_draws(sf, state, view, proj)
        self._write_lines(sf, t, state)

    def _write_camera(self, sf: SceneFrame, view: np.ndarray, proj: np.ndarray) -> None:
        u = np.zeros(1, dtype=L.FRAME)
        u["view"] = view.T
        u["proj"] = proj.T
        u["global_ambient"] = (1.0, 1.0, 1.0, 1.0)
        u["point_size"] = 1.0
        sf.uniforms.write(u)
        if self.scene.lights:
            sf.lights.write(self.lights.eye_space(view))
        if sf.cull is not None:
            GpuCulling.set_camera(sf.cull, frustum_planes(proj @ view), eye_position(view),
                                  view[2, :3])

    def _write_draws(self, sf: SceneFrame, state: Frame, view: np.ndarray,
                     proj: np.ndarray) -> None:
        """Cull, order and write this frame's per-draw data with whole-array numpy.

        Instances whose bounding sphere lies outside the view frustum are dropped; the
        visible ones are packed batch by batch, so each batch is still one instanced
        draw (``batch_first``/``batch_count``). Batches are ordered for the GPU: opaque
        ones near to far, then translucent ones far to near. A batch's depth is the
        farthest point of its instances' bounding spheres, so large backdrops (a ground
        plane, a sky) come last and early depth testing skips the pixels that objects in
        front already cover: on lavapipe that doubles the frame rate of the course's
        test_4_6 (a grass plane filling the view behind four textured models;
        ../shared/reference/phase4/test_4_6.xml).
        """
        world = state.world                                     # (N, 4, 4), scene order
        plan = self.plan
        idx, counts, centre, radius = cull_on_cpu(world, plan, frustum_planes(proj @ view))
        k = idx.size
        d = sf.draw_view
        d["world"][:k] = world[idx]
        d["material"][:k] = self.instance_material[idx]
        sf.batch_count = counts.tolist()
        sf.batch_first = (np.cumsum(counts) - counts).tolist()
        if self.lods:   # per batch, its visible instances' largest screen scale
            r = radius[idx]
            scale = r / np.maximum(plan.radius[idx], 1e-30)
            sf.lod_sizes = lod.batch_max(lod.screen_sizes(centre[idx], r, scale, view, proj),
                                         counts)
        if len(self.batches) > 1:
            far = np.sqrt(((centre - eye_position(view)) ** 2).sum(axis=1)) + radius
            self._order_batches(np.maximum.reduceat(far[plan.order], plan.batches["first"]))

    def _order_batches(self, far: np.ndarray) -> None:
        """Opaque batches near to far, then translucent ones far to near, by ``far`` (B,)."""
        if len(self.batches) > 1:
            self.drawn.order = draw_order(self.plan.batches, far)

    def _write_lines(self, sf: SceneFrame, t: float, state: Frame | None) -> None:
        """The overlay lines; ``state`` is the scene at ``t`` if already evaluated."""
        opts = self.options
        if not (opts.axes or opts.paths or opts.normals or sf.line_count):
            return
        data = lines.overlay(opts, self.scene.paths, t,
                             lambda: state or self.scene.evaluate(t), self.batches,
                             self.plan.order)
        sf.grow_lines(self.ctx, data.nbytes, self.count.made)
        if data.size:
            sf.lines.write(data)
        sf.line_count = int(data.size)

    def record(self, frame: FrameData, framebuffer: CData, width: int, height: int) -> None:
        """Record ``frame``'s passes (``prepare`` came first) into its command buffer,
        already begun: the compute pass if any, then the render pass into ``framebuffer``."""
        sf, cmd = frame.scene, frame.commands.handle
        assert sf is not None  # set by prepare()
        if self.culling is not None:
            assert sf.cull is not None  # GpuCulling gave every slot its part
            self.culling.record(cmd, sf.cull)
            counts, firsts = self.plan.counts, self.plan.firsts
        else:
            counts, firsts = sf.batch_count, sf.batch_first
        sizes = sf.lod_sizes
        self.drawn.lod = ({} if sizes is None
                          else lod.draws(self.ctx, self.lods, sizes, height))
        self.recorder.record(cmd, sf, counts, firsts, self.drawn.order, self.polygon,
                             framebuffer, width, height, self.drawn.lod)

    def forget_framebuffer(self, framebuffer: CData) -> None:
        """Drop cached begin-infos of a framebuffer that is being destroyed."""
        self.recorder.forget_framebuffer(framebuffer)

    def stats(self) -> Stats:
        s = Stats()
        s.meshes = len(self.count.mesh_ids)
        s.textures = len(self.count.texture_ids)
        s.buffers = self.count.buffers
        s.descriptor_sets = self.count.descriptor_sets
        last = self.slots[self.drawn.slot]
        if self.culling is None:
            counts = last.batch_count
        else:
            assert last.cull is not None  # GpuCulling gave every slot its part
            counts = self.culling.visible(last.cull).tolist()
        s.draws = sum(1 for c in counts if c) + (1 if last.line_count else 0)
        drawn = self.drawn.lod
        s.hand_overs = self.recorder.hand_overs
        s.triangles = sum((drawn[i][2] if i in drawn else b.mesh.index_count) // 3 * c
                          for i, (b, c) in enumerate(zip(self.batches, counts, strict=True)))
        s.instances = self.scene.instance_count
        s.culled = self.scene.instance_count - sum(counts)
        s.samples = self.samples
        mem = self.ctx.allocator.stats()
        per_type = ", ".join(f"type {t}: {n}" for t, n in sorted(mem.blocks.items()))
        s.memory_blocks = f"{sum(mem.blocks.values())}" + (f" ({per_type})" if per_type else "")
        s.memory_objects = mem.memory_objects
        s.memory_bytes_in_use = mem.bytes_in_use
        s.largest_free_range = mem.largest_free
        return s

    def destroy(self) -> None:
        """Destroy everything in reverse order of creation (idempotent)."""
        if self.ctx.device is None:
            return
        with uninterrupted():   # a Ctrl-C between the wait and the flush would free in use
            self.ctx.wait_idle()
            self.deletions.flush()


def _polygon_origin(scene: Scene, asked: PolygonMode | None) -> str:
    """Who asked for a polygon mode, for the message refusing it: the option, or the
    scene (without lights, drawn as wireframe as in the course)."""
    if asked:
        return f"polygon mode {asked}"
    return f"{scene.path}: a scene without lights, drawn as wireframe (polygon mode line)"


__all__ = ["GPU_CULLING_MIN_INSTANCES", "RenderOptions", "SceneRenderer", "Stats"]
