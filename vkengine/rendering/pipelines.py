"""The scene's graphics pipelines: what kinds there are, and a cache building each once.

A pipeline is named by a ``PipelineKind`` (frozen, hashable: the cache key), never by a
string put together and taken apart again.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum

import numpy as np

from ..gpu.context import Context
from ..gpu.lifetime import DeletionQueue
from ..gpu.pipeline import LINE_FORMAT, PipelineDesc, create_pipeline
from ..gpu.vk import CData, vk
from ..modes import PolygonMode, Shading
from ..scene import SceneProgram
from . import layouts as L
from .batching import BatchPlan

# Where a mesh edge lies exactly on an axis (a cone's base spokes), the course shows the
# axis: meshes get a few depth units of bias away from the viewer.
MESH_DEPTH_BIAS = 4.0
_POLY: dict[PolygonMode, int] = {"fill": vk.VK_POLYGON_MODE_FILL, "line": vk.VK_POLYGON_MODE_LINE,
         "point": vk.VK_POLYGON_MODE_POINT}


class Program(Enum):
    """The shader pair a pipeline runs."""

    LIT = "lit"        # the chosen shading (Phong per fragment or Gouraud per vertex)
    UNLIT = "unlit"    # per-vertex shaders for materials that light cannot change
    FLAT = "flat"      # white, for scenes without lights (the course's wireframes)
    LINE = "line"      # overlay lines (axes, paths, normals)


@dataclass(frozen=True)
class PipelineKind:
    """Everything that tells two of the scene's pipelines apart."""

    program: Program
    polygon: PolygonMode = "fill"
    blend: bool = False        # translucent: blended, no depth writes
    textured: bool = True      # False: the white texture, nothing to sample
    specular: bool = True      # False: no material drawn has a specular colour

    @classmethod
    def for_batch(cls, *, lit_scene: bool, unlit: bool, translucent: bool, textured: bool,
                  polygon: PolygonMode, flat: bool = False, specular: bool = True
                  ) -> PipelineKind:
        """The kind that draws a batch: lit scenes by material, unlit scenes white, except
        ``flat`` materials (a glColor: emissive only), which the unlit program draws.
        ``specular``: some material of the batch has a specular colour."""
        if not lit_scene and not flat:
            return cls(Program.FLAT, polygon, textured=textured)
        return cls(Program.UNLIT if unlit else Program.LIT, polygon, blend=translucent,
                   textured=textured, specular=specular and not unlit)


LINES = PipelineKind(Program.LINE)


def batch_specular(program: SceneProgram, plan: BatchPlan) -> list[bool]:
    """Per batch of ``plan``: whether some instance's material has a specular colour (its
    pipeline then compiles the specular term in; the others leave it out)."""
    if not plan.batches.shape[0]:
        return []
    shiny = np.asarray(program.materials["specular"].any(axis=1))
    per_position = shiny[program.instances["material"][plan.order]]
    result: list[bool] = np.logical_or.reduceat(per_position, plan.batches["first"]).tolist()
    return result


@dataclass(frozen=True)
class LightCounts:
    """Lights of each kind, the lit shaders' specialization constants."""

    directional: int = 0
    point: int = 0
    spot: int = 0
    capacity: int = 1   # the light block's length (at least 1)
    attenuated: bool = False   # some light has attenuation or a spot exponent


class PipelineCache:
    """Pipelines of one render pass and layout, built on first use; ``destroy`` frees them.

    ``shading`` is ``"phong"`` or ``"gouraud"``; ``non_solid_fill`` whether the device
    draws ``line``/``point`` polygons (else everything is filled).
    """

    def __init__(self, ctx: Context, render_pass: CData, layout: CData, samples: int,
                 shading: Shading, lights: LightCounts) -> None:
        self.ctx = ctx
        self.render_pass, self.layout, self.samples = render_pass, layout, samples
        self.shading = shading
        self.lights = lights
        self._pipelines: dict[PipelineKind, CData] = {}
        self.deletions = DeletionQueue()

    def get(self, kind: PipelineKind) -> CData:
        pipe = self._pipelines.get(kind)
        if pipe is None:
            pipe = create_pipeline(self.ctx, self.describe(kind), self.layout,
                                   self.render_pass, self.samples)
            dev = self.ctx.device
            self.deletions.push(lambda: vk.vkDestroyPipeline(dev, pipe, None))
            self._pipelines[kind] = pipe
        return pipe

    def describe(self, kind: PipelineKind) -> PipelineDesc:
        mode = _POLY[kind.polygon] if self.ctx.limits.non_solid_fill else vk.VK_POLYGON_MODE_FILL
        if kind.program is Program.LINE:
            return PipelineDesc("line.vert.spv", "line.frag.spv", vertex_format=LINE_FORMAT,
                                topology=vk.VK_PRIMITIVE_TOPOLOGY_LINE_LIST,
                                cull=vk.VK_CULL_MODE_NONE)
        if kind.program is Program.FLAT:
            return PipelineDesc("flat.vert.spv", "flat.frag.spv", polygon_mode=mode,
                                depth_bias=MESH_DEPTH_BIAS)
        shading = "gouraud" if kind.program is Program.UNLIT else self.shading
        return PipelineDesc(f"lit_{shading}.vert.spv", f"lit_{shading}.frag.spv",
                            polygon_mode=mode, blend=kind.blend, depth_bias=MESH_DEPTH_BIAS,
                            depth_write=not kind.blend, constants=self.constants(kind))

    def constants(self, kind: PipelineKind) -> tuple[int, ...]:
        """The lit shaders' specialization constants (layouts.SpecConstant)."""
        n = self.lights
        return L.spec_constants(directional_count=n.directional, point_count=n.point,
                                spot_count=n.spot, textured=int(kind.textured),
                                light_capacity=n.capacity, attenuated=int(n.attenuated),
                                specular=int(kind.specular))

    def destroy(self) -> None:
        self._pipelines.clear()
        self.deletions.flush()


__all__ = ["LINES", "MESH_DEPTH_BIAS", "LightCounts", "PipelineCache",
           "PipelineKind", "Program", "batch_specular"]
