"""Draws a loaded scene into any framebuffer of a compatible render pass.

Set-up (once): GPU copies of every distinct mesh and texture, one descriptor set per
texture, a material buffer, pipelines, and the batches: instances sorted by
(translucency, texture, mesh) so that each batch is one instanced draw whose per-draw
data (world and normal matrices, material index) sits contiguously in a storage buffer.

Per frame: ``prepare`` writes the frame's inputs and ``record`` issues a handful of raw
``vulkan.lib`` calls per batch. By default a compute pass (culling.py) evaluates the
animation and culls on the GPU, so Python's work per frame grows with the number of batches,
not of objects. The CPU path (very deep node trees, or ``RenderOptions(gpu_culling=False)``)
evaluates the scene in numpy and writes the visible instances' per-draw data with one numpy
copy. Both draw the same instances in the same order.
"""

from __future__ import annotations

import sys
from dataclasses import dataclass, field

import numpy as np

from ..errors import EngineError
from ..gpu import descriptors as ds
from ..gpu.context import Context
from ..gpu.image import create_sampler
from ..gpu.memory import Buffer, create_buffer
from ..gpu.pipeline import LINE_FORMAT, PipelineDesc, create_pipeline, create_render_pass
from ..gpu.vk import ffi, lib, vk
from ..scene import Scene
from ..scene.loader import read_named
from . import layouts as L
from .batching import draw_order, plan_batches
from .camera import perspective
from .counting import ResourceCount
from .culling import GpuCulling
from .culling import supported as gpu_culling_supported
from .resources import GpuMesh, MeshCache, ModelPrefetch, TextureCache, uv_warnings

DEPTH_FORMAT = vk.VK_FORMAT_D32_SFLOAT
# Below this many instances the CPU path costs less than building the compute pipeline
# (LLVM compiles it on lavapipe: ~0.1 s more before a one-frame render's first pixel).
GPU_CULLING_MIN_INSTANCES = 64
# The lights' uniform block (shaders/layouts.glsl): 512 coloured lights take 40 KB, within
# the 64 KB lavapipe and desktop GPUs offer; a device offering less gets fewer.
MAX_LIGHTS = 512
AXIS_LENGTH = 100.0
PATH_SAMPLES = 100
POLYGON_MODES = ("fill", "line", "point")
# Where a mesh edge lies exactly on an axis (a cone's base spokes), the course shows the
# axis: meshes get a few depth units of bias away from the viewer.
MESH_DEPTH_BIAS = 4.0
_POLY = {"fill": vk.VK_POLYGON_MODE_FILL, "line": vk.VK_POLYGON_MODE_LINE,
         "point": vk.VK_POLYGON_MODE_POINT}
GRAPHICS = vk.VK_PIPELINE_BIND_POINT_GRAPHICS


@dataclass
class RenderOptions:
    """What the user can switch; ``samples`` is clamped to what the device offers."""

    shading: str = "phong"      # "phong" (per fragment) or "gouraud" (per vertex)
    axes: bool = False
    paths: bool = False
    normals: bool = False
    polygon: str | None = None  # "fill", "line", "point"; None: fill if lit, else line
    samples: int | None = None  # None: 4 on a GPU, 1 on a CPU device (see _pick_samples)
    background: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 1.0)
    # Animate and cull on the GPU (culling.py): None for scenes of GPU_CULLING_MIN_INSTANCES
    # or more instances, True for any scene (if its tree is not too deep), False never.
    gpu_culling: bool | None = None


@dataclass
class Batch:
    """Instances ``first .. first+count`` of the sorted draw buffer, all of one mesh."""

    mesh: GpuMesh
    texture_set: object
    first: int
    count: int
    translucent: bool
    unlit: bool = False             # material has no diffuse or specular colour
    textured: bool = True           # False: the white texture, so nothing to sample
    vertex_buffers: object = None   # prebuilt cffi array for the raw bind call


@dataclass
class FrameSlot:
    """Per-frame-in-flight buffers: written by the CPU while the other slot renders."""

    uniforms: Buffer
    draws: Buffer
    lights: Buffer
    lines: Buffer
    set0: object
    set0_array: object
    line_count: int = 0
    draw_view: np.ndarray | None = None
    # Per batch, this frame: where its visible instances start in ``draws`` and how many.
    batch_first: list[int] = field(default_factory=list)
    batch_count: list[int] = field(default_factory=list)
    visible: int = 0
    camera: bytes = b""   # view and projection last written to this slot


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

    def lines(self) -> list[str]:
        return [f"{k.replace('_', ' ')}: {v}" for k, v in self.__dict__.items()]


@dataclass
class _Recording:
    """cffi structures reused by every ``record`` call."""

    viewport: object = field(default_factory=lambda: ffi.new("VkViewport*"))
    scissor: object = field(default_factory=lambda: ffi.new("VkRect2D*"))
    clears: object = field(default_factory=lambda: ffi.new("VkClearValue[3]"))
    begin: object = field(default_factory=lambda: ffi.new("VkRenderPassBeginInfo*"))
    zero: object = field(default_factory=lambda: ffi.new("VkDeviceSize[1]"))
    line_buffer: object = field(default_factory=lambda: ffi.new("VkBuffer[1]"))


class SceneRenderer:
    """GPU state for one scene and one colour format; see the module docstring."""

    def __init__(self, ctx: Context, scene: Scene, color_format: int, final_layout: int,
                 options: RenderOptions | None = None, slots: int = 2,
                 prefetch: ModelPrefetch | None = None, meshes: MeshCache | None = None,
                 textures: TextureCache | None = None) -> None:
        self.ctx = ctx
        self.scene = scene
        self.options = options or RenderOptions()
        self.color_format = color_format
        # Multisampled lines resolve to partial coverage, dimming the aliased one-pixel
        # wireframe the course draws; so MSAA is for filled scenes only.
        self.samples = _pick_samples(ctx, self.options.samples, self.polygon)
        self._destroyers: list = []
        self._pipelines: dict[tuple[str, str, bool], object] = {}
        self.count = ResourceCount()   # what this renderer holds, for --stats
        # Caches passed in are shared with other renders (vkengine.Renderer) and outlive
        # this one: they are not destroyed here.
        self.meshes = meshes if meshes is not None else MeshCache(ctx, prefetch)
        self.textures = textures if textures is not None else TextureCache(ctx)
        self._destroyers += [c.destroy for c, shared in ((self.meshes, meshes),
                                                         (self.textures, textures))
                             if shared is None]
        try:
            self._build(final_layout, slots)
        except BaseException:
            self.destroy()
            raise

    # -- set-up -------------------------------------------------------------------------

    def _build(self, final_layout: int, slots: int) -> None:
        ctx, scene = self.ctx, self.scene
        dev = ctx.device
        self.render_pass = create_render_pass(ctx, self.color_format, DEPTH_FORMAT,
                                              self.samples, final_layout)
        self._destroyers.append(lambda: vk.vkDestroyRenderPass(dev, self.render_pass, None))
        self.set0_layout = ds.create_layout(ctx, [ds.UBO, ds.SSBO, ds.SSBO, ds.UBO])
        self._destroyers.append(
            lambda: vk.vkDestroyDescriptorSetLayout(dev, self.set0_layout, None))
        # One sampler (trilinear, repeat) serves every texture: an immutable part of the
        # texture set layout.
        self.sampler = create_sampler(ctx)
        self._destroyers.append(lambda: vk.vkDestroySampler(dev, self.sampler, None))
        self.set1_layout = ds.create_layout(ctx, [ds.SAMPLER], vk.VK_SHADER_STAGE_FRAGMENT_BIT,
                                            immutable_sampler=self.sampler)
        self._destroyers.append(
            lambda: vk.vkDestroyDescriptorSetLayout(dev, self.set1_layout, None))
        self.layout = vk.vkCreatePipelineLayout(dev, vk.VkPipelineLayoutCreateInfo(
            setLayoutCount=2, pSetLayouts=[self.set0_layout, self.set1_layout]), None)
        self._destroyers.append(lambda: vk.vkDestroyPipelineLayout(dev, self.layout, None))

        # The shaders see the lights sorted by kind, with the counts as constants.
        kinds = ("directional", "point", "spot")
        self._light_order = sorted(scene.lights, key=lambda lt: kinds.index(lt.kind))
        self._light_counts = tuple(sum(lt.kind == k for lt in scene.lights) for k in kinds)
        limits = vk.vkGetPhysicalDeviceProperties(ctx.physical_device).limits
        max_lights = min(MAX_LIGHTS, limits.maxUniformBufferRange // L.LIGHT.itemsize)
        if len(scene.lights) > max_lights:
            raise EngineError(f"{scene.path}: {len(scene.lights)} lights; the engine draws at "
                              f"most {max_lights}")
        # The pipeline the scene needs first, compiled while models are still being read.
        self.pipeline("lit" if scene.has_lights else "flat", self.polygon)

        # Meshes and textures, memoised by path; the white texture serves untextured draws.
        gpu_meshes = [read_named(scene, self.meshes.get, p) for p in scene.model_files]
        for line in uv_warnings(scene, gpu_meshes):
            print(f"vkengine: warning: {line}", file=sys.stderr)
        self.count.meshes(gpu_meshes)
        gpu_textures = [read_named(scene, self.textures.get, p)
                        for p in scene.program.texture_files]
        self.count.textures(gpu_textures)

        self.pool = ds.create_pool(ctx, slots + len(gpu_textures),
                                   {ds.UBO: 2 * slots, ds.SSBO: 2 * slots,
                                    ds.SAMPLER: len(gpu_textures)})
        self._destroyers.append(lambda: vk.vkDestroyDescriptorPool(dev, self.pool, None))
        tex_sets = self.count.sets(ds.allocate_sets(ctx, self.pool, self.set1_layout,
                                                    len(gpu_textures)))
        for dset, tex in zip(tex_sets, gpu_textures, strict=True):
            ds.write_image(ctx, dset, tex.image.view, self.sampler)
        self._texture_sets = tex_sets

        # Materials: static, one buffer shared by all frames.
        mats = np.zeros(max(len(scene.materials), 1), dtype=L.MATERIAL)
        for i, m in enumerate(scene.materials):
            mats[i]["diffuse"] = (*m.diffuse, 1.0)
            mats[i]["ambient"] = (*m.ambient, 1.0)
            mats[i]["specular"] = (*m.specular, 1.0)
            mats[i]["emissive"] = (*m.emissive, 1.0)
            mats[i]["shininess"] = m.shininess
        self.materials = self.count.buffer(
            create_buffer(ctx, mats.nbytes, vk.VK_BUFFER_USAGE_STORAGE_BUFFER_BIT))
        self.materials.write(mats)
        self._destroyers.append(self.materials.destroy)

        self._build_batches(gpu_meshes, gpu_textures, tex_sets)
        self.slots = [self._make_slot(i) for i in range(slots)]
        self.culling: GpuCulling | None = None
        use_gpu = self.options.gpu_culling
        if use_gpu is None:
            use_gpu = scene.instance_count >= GPU_CULLING_MIN_INSTANCES
        if use_gpu and scene.instance_count and gpu_culling_supported(scene):
            self.culling = GpuCulling(ctx, scene, self.order, self._batch_of,
                                      self._bound_centre, self._bound_radius,
                                      [s.draws for s in self.slots], self.count)
            self._destroyers.append(self.culling.destroy)
        set0 = self.count.sets(ds.allocate_sets(ctx, self.pool, self.set0_layout, slots))
        for i, slot in enumerate(set0):
            s = self.slots[i]
            s.set0 = slot
            s.set0_array = ffi.new("VkDescriptorSet[1]", [slot])
            ds.write_buffers(ctx, slot, [
                (ds.UBO, s.uniforms.handle, s.uniforms.size),
                (ds.SSBO, s.draws.handle, s.draws.size),
                (ds.SSBO, self.materials.handle, self.materials.size),
                (ds.UBO, s.lights.handle, s.lights.size),
            ])
        self._rec = _Recording()
        self._plans: dict[str, list[tuple]] = {}
        self._last_slot = 0
        self._framebuffer_begin: dict = {}

    def _build_batches(self, gpu_meshes: list[GpuMesh], gpu_textures: list,
                       tex_sets: list) -> None:
        scene = self.scene
        plan = plan_batches(scene.program,
                            np.array([t.translucent for t in gpu_textures], dtype=bool))
        self.order = plan.order
        self.batches: list[Batch] = []
        for first, count, model, tex, translucent, unlit in plan.batches.tolist():
            mesh = gpu_meshes[model]
            b = Batch(mesh, tex_sets[tex], first, count, translucent, unlit=unlit,
                      textured=tex != 0)
            b.vertex_buffers = ffi.new("VkBuffer[1]", [mesh.vertices.handle])
            self.batches.append(b)
        # Per instance: its mesh's bounding sphere, for culling and ordering batches.
        mesh_idx = scene.program.instances["model"]
        centres = np.array([m.centre for m in gpu_meshes] or [[0.0, 0.0, 0.0]])
        radii = np.array([m.radius for m in gpu_meshes] or [0.0])
        self._bound_centre = centres[mesh_idx]   # scene order
        self._bound_radius = radii[mesh_idx]
        self._instance_material = np.asarray(scene.instance_material, dtype=np.uint32)
        # Every instance of each batch, in the draw buffer's order: the GPU path's draws.
        self._batch_firsts = plan.batches["first"].tolist()
        self._batch_counts = plan.batches["count"].tolist()
        self._batch_starts = plan.batches["first"]
        self._batch_of = plan.batch_of
        self._batch_table = plan.batches
        self.draw_order: list[int] = list(range(len(self.batches)))

    def _make_slot(self, index: int) -> FrameSlot:
        ctx, n = self.ctx, max(self.scene.instance_count, 1)
        usage_s = vk.VK_BUFFER_USAGE_STORAGE_BUFFER_BIT
        uniforms = self.count.buffer(
            create_buffer(ctx, L.FRAME.itemsize, vk.VK_BUFFER_USAGE_UNIFORM_BUFFER_BIT))
        self._destroyers.append(uniforms.destroy)
        draws = self.count.buffer(create_buffer(ctx, n * L.DRAW.itemsize, usage_s))
        self._destroyers.append(draws.destroy)
        lights = self.count.buffer(
            create_buffer(ctx, max(len(self.scene.lights), 1) * L.LIGHT.itemsize,
                          vk.VK_BUFFER_USAGE_UNIFORM_BUFFER_BIT))
        self._destroyers.append(lights.destroy)
        lines = self.count.buffer(create_buffer(ctx, 6 * L.LINE_VERTEX.itemsize,
                                                vk.VK_BUFFER_USAGE_VERTEX_BUFFER_BIT))
        slot = FrameSlot(uniforms, draws, lights, lines, None, None)
        slot.batch_first = list(self._batch_firsts)
        slot.batch_count = list(self._batch_counts)
        self._destroyers.append(lambda: slot.lines.destroy())
        slot.draw_view = draws.view(L.DRAW, self.scene.instance_count)
        return slot

    def pipeline(self, kind: str, polygon: str, textured: bool = True) -> object:
        """The pipeline for ``kind``, built on first use.

        ``lit``/``lit_blend`` (the chosen shading), ``unlit``/``unlit_blend`` (per-vertex
        shaders for materials that light cannot change), ``flat`` (white) or ``line``.
        """
        key = (kind, polygon, textured)
        pipe = self._pipelines.get(key)
        if pipe is not None:
            return pipe
        shading = "gouraud" if self.options.shading == "gouraud" else "phong"
        if kind.startswith("unlit"):
            shading = "gouraud"
        mode = _POLY[polygon] if self.ctx.non_solid_fill else vk.VK_POLYGON_MODE_FILL
        if kind == "line":
            desc = PipelineDesc("line.vert.spv", "line.frag.spv", vertex_format=LINE_FORMAT,
                                topology=vk.VK_PRIMITIVE_TOPOLOGY_LINE_LIST,
                                cull=vk.VK_CULL_MODE_NONE)
        elif kind == "flat":
            desc = PipelineDesc("flat.vert.spv", "flat.frag.spv", polygon_mode=mode,
                                depth_bias=MESH_DEPTH_BIAS)
        else:
            desc = PipelineDesc(f"lit_{shading}.vert.spv", f"lit_{shading}.frag.spv",
                                polygon_mode=mode, blend=kind.endswith("_blend"),
                                depth_bias=MESH_DEPTH_BIAS,
                                depth_write=not kind.endswith("_blend"),
                                constants=self._constants(textured))
        pipe = create_pipeline(self.ctx, desc, self.layout, self.render_pass, self.samples)
        self._pipelines[key] = pipe
        return pipe

    def _constants(self, textured: bool) -> tuple[int, ...]:
        """The lit shaders' specialization constants (layouts.SpecConstant)."""
        directional, point, spot = self._light_counts
        return L.spec_constants(directional_count=directional, point_count=point,
                                spot_count=spot, textured=int(textured),
                                light_capacity=max(len(self.scene.lights), 1))

    @property
    def polygon(self) -> str:
        """The polygon mode in use: scenes without lights are wireframe, as in the course."""
        if self.options.polygon:
            return self.options.polygon
        return "fill" if self.scene.has_lights else "line"

    # -- per frame ----------------------------------------------------------------------

    def camera_matrices(self, width: int, height: int) -> tuple[np.ndarray, np.ndarray]:
        """The scene camera's (view, projection) for a target of this size."""
        cam = self.scene.camera
        proj = perspective(cam.fov, width / max(height, 1), cam.near, cam.far)
        return cam.view_matrix(), proj

    def prepare(self, slot_index: int, t: float, view: np.ndarray, proj: np.ndarray) -> None:
        """Write everything slot ``slot_index`` needs to draw scene time ``t``.

        The slot's previous frame must have finished (its fence waited for).
        """
        slot = self.slots[slot_index]
        self._last_slot = slot_index
        # What depends on the camera only is rewritten when the camera moved.
        camera = view.tobytes() + proj.tobytes()
        if camera != slot.camera:
            slot.camera = camera
            self._write_camera(slot_index, view, proj)
        frame = None
        if self.culling is not None:
            self.culling.prepare(slot_index, t)
            far = self.culling.take_far(slot_index)
            if far is not None:
                self._order_batches(far)
            else:  # the slot's first frame: the batch order from the CPU
                frame = self.scene.evaluate(t)
                self._write_draws(slot, frame, view, proj)
        elif self.scene.instance_count:
            frame = self.scene.evaluate(t)
            self._write_draws(slot, frame, view, proj)
        self._write_lines(slot, t, frame)

    def _write_camera(self, slot_index: int, view: np.ndarray, proj: np.ndarray) -> None:
        slot = self.slots[slot_index]
        u = np.zeros(1, dtype=L.FRAME)
        u["view"] = view.T
        u["proj"] = proj.T
        u["global_ambient"] = (1.0, 1.0, 1.0, 1.0)
        u["point_size"] = 1.0
        slot.uniforms.write(u)
        if self.scene.lights:
            slot.lights.write(self._eye_lights(view))
        if self.culling is not None:
            self.culling.set_camera(slot_index, _frustum_planes(proj @ view), _eye(view),
                                    view[2, :3])

    def _write_draws(self, slot: FrameSlot, frame: object, view: np.ndarray,
                     proj: np.ndarray) -> None:
        """Cull, order and write this frame's per-draw data with whole-array numpy.

        Instances whose bounding sphere lies outside the view frustum are dropped; the
        visible ones are packed batch by batch, so each batch is still one instanced
        draw (``batch_first``/``batch_count``). Batches are ordered for the GPU: opaque
        ones near to far, then translucent ones far to near. A batch's depth is the
        farthest point of its instances' bounding spheres, so large backdrops (a ground
        plane, a sky) come last and early depth testing skips the pixels that objects in
        front already cover: on lavapipe that doubles the frame rate of test_4_6.
        """
        world = frame.world                                     # (N, 4, 4), scene order
        c = self._bound_centre                                  # (N, 3) model space
        centre = (world[:, :3, 3] + world[:, :3, 0] * c[:, 0:1] + world[:, :3, 1] * c[:, 1:2]
                  + world[:, :3, 2] * c[:, 2:3])
        # Elementwise over (N,) columns: numpy's reductions over tiny axes cost ~5x more.
        sq = world[:, :3, :3] ** 2
        cols = sq[:, 0, :] + sq[:, 1, :] + sq[:, 2, :]          # squared axis lengths
        scale = np.sqrt(np.maximum(np.maximum(cols[:, 0], cols[:, 1]), cols[:, 2]))
        radius = scale * self._bound_radius
        planes = _frustum_planes(proj @ view)
        dist = planes[:, :3] @ centre.T + planes[:, 3:4]        # (6, N) signed distances
        nearest = dist[0]
        for row in dist[1:]:
            nearest = np.minimum(nearest, row)
        inside = (nearest >= -radius)[self.order]
        idx = self.order[inside]                                # visible, batch by batch
        k = idx.size
        d = slot.draw_view
        d["world"][:k] = world[idx]
        d["material"][:k] = self._instance_material[idx]
        counts = np.bincount(self._batch_of[inside], minlength=len(self.batches))
        slot.batch_count = counts.tolist()
        slot.batch_first = (np.cumsum(counts) - counts).tolist()
        slot.visible = k
        if len(self.batches) > 1:
            far = np.sqrt(((centre - _eye(view)) ** 2).sum(axis=1)) + radius
            self._order_batches(np.maximum.reduceat(far[self.order], self._batch_starts))

    def _order_batches(self, far: np.ndarray) -> None:
        """Opaque batches near to far, then translucent ones far to near, by ``far`` (B,)."""
        if len(self.batches) > 1:
            self.draw_order = draw_order(self._batch_table, far)

    def _eye_lights(self, view: np.ndarray) -> np.ndarray:
        """(L,) LIGHT records in eye space, in ``self._light_order`` (by kind)."""
        out = np.zeros(len(self._light_order), dtype=L.LIGHT)
        rot = view[:3, :3]
        for i, light in enumerate(self._light_order):
            if light.kind == "directional":
                d = rot @ light.direction
                out[i]["position"] = (*(d / np.linalg.norm(d)), 0.0)
            else:
                out[i]["position"] = (*(view @ np.append(light.position, 1.0))[:3], 1.0)
            if light.kind == "spot":
                d = rot @ light.direction
                out[i]["direction"] = (*(d / np.linalg.norm(d)),
                                       np.cos(np.radians(light.cutoff)))
            out[i]["diffuse"][:3] = light.diffuse
            out[i]["specular"][:3] = light.specular
            out[i]["ambient"][:3] = light.ambient
        return out

    def _write_lines(self, slot: FrameSlot, t: float, frame: object | None) -> None:
        """The overlay lines; ``frame`` is the scene at ``t`` if already evaluated."""
        opts = self.options
        if not (opts.axes or opts.paths or opts.normals or slot.line_count):
            return
        parts = []
        if opts.axes:
            a = AXIS_LENGTH
            v = np.zeros(6, dtype=L.LINE_VERTEX)
            for k in range(3):
                v["position"][2 * k, k], v["position"][2 * k + 1, k] = -a, a
                v["colour"][2 * k: 2 * k + 2, k] = 1.0
            parts.append(v)
        if opts.paths:
            for path in self.scene.paths:
                pts = np.asarray(path.sample(PATH_SAMPLES), dtype=np.float64)
                m = np.asarray(path.parent_matrix(t), dtype=np.float64)
                world = pts @ m[:3, :3].T + m[:3, 3]
                seg = np.zeros(2 * len(world), dtype=L.LINE_VERTEX)
                seg["position"][0::2] = world
                seg["position"][1::2] = np.roll(world, -1, axis=0)
                seg["colour"] = (1.0, 1.0, 0.3)
                parts.append(seg)
        if opts.normals:
            parts.append(self._normal_lines(frame or self.scene.evaluate(t)))
        data = np.concatenate(parts) if parts else np.zeros(0, dtype=L.LINE_VERTEX)
        if data.nbytes > slot.lines.size:
            slot.lines.destroy()
            slot.lines = self.count.buffer(create_buffer(self.ctx, data.nbytes * 2,
                                                         vk.VK_BUFFER_USAGE_VERTEX_BUFFER_BIT))
        if data.size:
            slot.lines.write(data)
        slot.line_count = int(data.size)

    def _normal_lines(self, frame: object, limit: int = 500_000) -> np.ndarray:
        """World-space segments from each vertex along its normal (capped in number)."""
        out = []
        total = 0
        scale = 0.1
        for b in self.batches:
            idx = self.order[b.first:b.first + b.count]
            p, n = b.mesh.positions, b.mesh.normals
            if total + len(idx) * len(p) > limit:
                break
            w = frame.world[idx].astype(np.float64)
            nm = frame.normal[idx].astype(np.float64)
            wp = np.einsum("kij,vj->kvi", w[:, :3, :3], p) + w[:, None, :3, 3]
            wn = np.einsum("kij,vj->kvi", nm, n)
            wn /= np.maximum(np.linalg.norm(wn, axis=2, keepdims=True), 1e-12)
            seg = np.zeros((len(idx), len(p), 2), dtype=L.LINE_VERTEX)
            seg["position"][..., 0, :] = wp
            seg["position"][..., 1, :] = wp + scale * wn
            seg["colour"] = (0.2, 0.8, 1.0)
            out.append(seg.reshape(-1))
            total += len(idx) * len(p)
        return np.concatenate(out) if out else np.zeros(0, dtype=L.LINE_VERTEX)

    def record(self, cmd: object, slot_index: int, framebuffer: object, width: int,
               height: int) -> None:
        """Record the render pass for slot ``slot_index`` into ``cmd`` (already begun)."""
        rec, slot = self._rec, self.slots[slot_index]
        culling = self.culling
        if culling is not None:
            culling.record(cmd, slot_index)
            counts, firsts = self._batch_counts, self._batch_firsts
        else:
            counts, firsts = slot.batch_count, slot.batch_first
        begin = self._begin_info(framebuffer, width, height)
        lib.vkCmdBeginRenderPass(cmd, begin, vk.VK_SUBPASS_CONTENTS_INLINE)
        vp = rec.viewport
        vp.x, vp.y, vp.width, vp.height, vp.minDepth, vp.maxDepth = 0, 0, width, height, 0, 1
        rec.scissor.extent.width, rec.scissor.extent.height = width, height
        lib.vkCmdSetViewport(cmd, 0, 1, vp)
        lib.vkCmdSetScissor(cmd, 0, 1, rec.scissor)
        lib.vkCmdBindDescriptorSets(cmd, GRAPHICS, self.layout, 0, 1, slot.set0_array, 0,
                                    ffi.NULL)
        # Overlay lines first, like the course engine draws its axes: where a mesh edge
        # lies exactly on an axis the axis stays visible (depth test LESS).
        if slot.line_count:
            lib.vkCmdBindPipeline(cmd, GRAPHICS, self.pipeline("line", "fill"))
            rec.line_buffer[0] = slot.lines.handle
            lib.vkCmdBindVertexBuffers(cmd, 0, 1, rec.line_buffer, rec.zero)
            lib.vkCmdDraw(cmd, slot.line_count, 1, 0, 0)
        plan = self._plans.get(self.polygon) or self._plan(self.polygon)
        bound_pipe = bound_set = None
        layout, zero, uint32 = self.layout, rec.zero, vk.VK_INDEX_TYPE_UINT32
        for i in self.draw_order:
            count = counts[i]
            if not count:
                continue
            pipe, tex_set, vertex_buffers, indices, index_count = plan[i]
            if pipe is not bound_pipe:
                lib.vkCmdBindPipeline(cmd, GRAPHICS, pipe)
                bound_pipe = pipe
            if tex_set is not bound_set:
                lib.vkCmdBindDescriptorSets(cmd, GRAPHICS, layout, 1, 1, tex_set, 0, ffi.NULL)
                bound_set = tex_set
            lib.vkCmdBindVertexBuffers(cmd, 0, 1, vertex_buffers, zero)
            lib.vkCmdBindIndexBuffer(cmd, indices, 0, uint32)
            lib.vkCmdDrawIndexed(cmd, index_count, count, 0, 0, firsts[i])
        lib.vkCmdEndRenderPass(cmd)

    def _plan(self, poly: str) -> list[tuple]:
        """Per batch, what ``record`` binds and draws in polygon mode ``poly``."""
        base = "lit" if self.scene.has_lights else "flat"
        plan = []
        tex_arrays: dict[int, object] = {}
        for b in self.batches:
            kind = base
            if base == "lit":
                kind = ("unlit" if b.unlit else "lit") + ("_blend" if b.translucent else "")
            key = int(ffi.cast("uintptr_t", b.texture_set))
            tex = tex_arrays.setdefault(key, ffi.new("VkDescriptorSet[1]", [b.texture_set]))
            plan.append((self.pipeline(kind, poly, b.textured), tex, b.vertex_buffers,
                         b.mesh.indices.handle, b.mesh.index_count))
        self._plans[poly] = plan
        return plan

    def _begin_info(self, framebuffer: object, width: int, height: int) -> object:
        key = (int(ffi.cast("uintptr_t", framebuffer)), width, height)
        info = self._framebuffer_begin.get(key)
        if info is None:
            rec = self._rec
            bg = self.options.background
            for i in range(4):
                rec.clears[0].color.float32[i] = bg[i]
            rec.clears[1].depthStencil.depth = 1.0
            info = ffi.new("VkRenderPassBeginInfo*")
            info.sType = vk.VK_STRUCTURE_TYPE_RENDER_PASS_BEGIN_INFO
            info.renderPass = self.render_pass
            info.framebuffer = framebuffer
            info.renderArea.extent.width = width
            info.renderArea.extent.height = height
            info.clearValueCount = 3 if self.samples > 1 else 2
            info.pClearValues = rec.clears
            self._framebuffer_begin[key] = info
        return info

    def forget_framebuffer(self, framebuffer: object) -> None:
        """Drop cached begin-infos of a framebuffer that is being destroyed."""
        addr = int(ffi.cast("uintptr_t", framebuffer))
        for key in [k for k in self._framebuffer_begin if k[0] == addr]:
            del self._framebuffer_begin[key]

    def stats(self) -> Stats:
        s = Stats()
        s.meshes = len(self.count.mesh_ids)
        s.textures = len(self.count.texture_ids)
        s.buffers = self.count.buffers
        s.descriptor_sets = self.count.descriptor_sets
        last = self.slots[self._last_slot]
        counts = (last.batch_count if self.culling is None
                  else self.culling.visible(self._last_slot).tolist())
        s.draws = sum(1 for c in counts if c) + (1 if last.line_count else 0)
        s.triangles = sum(b.mesh.index_count // 3 * c
                          for b, c in zip(self.batches, counts, strict=True))
        s.instances = self.scene.instance_count
        s.culled = self.scene.instance_count - sum(counts)
        s.samples = self.samples
        return s

    def destroy(self) -> None:
        """Destroy everything in reverse order of creation (idempotent)."""
        if self.ctx.device is None:
            return
        self.ctx.wait_idle()
        for pipe in self._pipelines.values():
            vk.vkDestroyPipeline(self.ctx.device, pipe, None)
        self._pipelines.clear()
        while self._destroyers:
            self._destroyers.pop()()


def _eye(view: np.ndarray) -> np.ndarray:
    """(3,) world-space eye position of a view matrix (rotation and translation only)."""
    return -view[:3, :3].T @ view[:3, 3]


def _frustum_planes(clip: np.ndarray) -> np.ndarray:
    """(6, 4) planes (a, b, c, d), normalised, of Vulkan's clip volume in world space.

    Inside is ``a x + b y + c z + d >= 0`` for -w <= x, y <= w and 0 <= z <= w.
    """
    m = clip.astype(np.float64)
    planes = np.stack([m[3] + m[0], m[3] - m[0], m[3] + m[1], m[3] - m[1], m[2], m[3] - m[2]])
    return planes / np.linalg.norm(planes[:, :3], axis=1, keepdims=True)


def _pick_samples(ctx: Context, wanted: int | None, polygon: str = "fill") -> int:
    """The MSAA sample count: the one the device supports nearest ``wanted``.

    By default 4 on a GPU and 1 on a CPU rasteriser such as lavapipe, where 4x MSAA
    measured 3 to 8 times the frame time (benchmarks/bench_render.py). A count the
    device lacks (lavapipe has 1 and 4) gets a one-line notice of the count used, as
    does one asked of a wireframe or point drawing, which is never multisampled.
    """
    if polygon != "fill":
        if wanted not in (None, 1):
            print(f"vkengine: MSAA {wanted}: {polygon} drawing is not multisampled (the "
                  "course's aliased lines); using 1", file=sys.stderr)
        return 1
    if wanted is None:
        return ctx.nearest_samples(1 if ctx.info.kind == vk.VK_PHYSICAL_DEVICE_TYPE_CPU else 4)
    n = ctx.nearest_samples(wanted)
    if n != wanted:
        counts = ", ".join(map(str, ctx.sample_counts))
        print(f"vkengine: MSAA {wanted}: {ctx.device_name} supports {counts}; using {n}",
              file=sys.stderr)
    return n
