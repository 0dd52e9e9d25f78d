"""Which instances go into which draw, and in which order: pure functions, no GPU.

A batch is one instanced draw: consecutive instances of the sorted draw buffer that share a
mesh, a texture and a pipeline. Instances are sorted by (translucent, unlit, texture, flat,
mesh): opaque before translucent (blending needs what lies behind drawn first), then grouped so
that a pipeline or texture is bound only when it changes. Per frame the batches are drawn
opaque near to far, then translucent far to near (``draw_order``).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from typing import TYPE_CHECKING

import numpy as np

from ..scene import SceneProgram

if TYPE_CHECKING:
    from ..gpu.vk import CData
    from .resources import GpuMesh

BATCH = np.dtype([
    ("first", "<i8"),        # first position in the sorted draw buffer
    ("count", "<i8"),        # instances
    ("model", "<i4"),        # index into Scene.model_files
    ("texture", "<i4"),      # index into SceneProgram.texture_files (0: none)
    ("translucent", "?"),    # its texture has a texel with alpha < 255: drawn blended
    ("unlit", "?"),          # its material has no diffuse and no specular colour
    ("flat", "?"),           # its material is a glColor's flat colour (Material.flat)
])


@dataclass(frozen=True, eq=False)
class BatchPlan:
    """The batches of a scene and what culling needs of each instance, made once.

    order: (N,) int64, the scene index of each draw-buffer position; batches: (B,)
    ``BATCH`` in draw-buffer order; batch_of: (N,) int64, the batch of each position;
    centre (N, 3) and radius (N,): each instance's mesh bounding sphere in model space,
    in scene order.
    """

    order: np.ndarray
    batches: np.ndarray
    batch_of: np.ndarray
    centre: np.ndarray
    radius: np.ndarray

    def __len__(self) -> int:
        return int(self.batches.shape[0])

    @cached_property
    def firsts(self) -> list[int]:
        """Per batch, its first draw-buffer position (every instance drawn)."""
        firsts: list[int] = self.batches["first"].tolist()
        return firsts

    @cached_property
    def counts(self) -> list[int]:
        """Per batch, its instances (every instance drawn)."""
        counts: list[int] = self.batches["count"].tolist()
        return counts


@dataclass
class Batch:
    """Instances ``first .. first+count`` of the sorted draw buffer, all of one mesh: a
    ``BatchPlan`` row with the GPU objects it is drawn with (made by the renderer)."""

    mesh: GpuMesh
    texture_set: CData
    first: int
    count: int
    translucent: bool
    unlit: bool = False             # material has no diffuse or specular colour
    textured: bool = True           # False: the white texture, so nothing to sample
    flat: bool = False              # a glColor's flat colour: coloured also without lights
    specular: bool = True           # False: none of its materials has a specular colour
    vertex_buffers: CData = None   # prebuilt cffi array for the raw bind call


def unlit_materials(program: SceneProgram) -> np.ndarray:
    """(M,) bool: materials without diffuse and specular colour.

    Light cannot change their colour (emissive + ambient everywhere), so the per-vertex
    pipeline gives the very same pixels at a fraction of the cost (a full-screen sky, on
    lavapipe).
    """
    m = program.materials
    return np.asarray(~(m["diffuse"].any(axis=1) | m["specular"].any(axis=1)))


def plan_batches(program: SceneProgram, translucent_textures: np.ndarray,
                 centres: np.ndarray | None = None,
                 radii: np.ndarray | None = None) -> BatchPlan:
    """The batches of a scene; ``translucent_textures`` (T,) bool per
    ``program.texture_files`` entry (known once the images are read); ``centres`` (M, 3)
    and ``radii`` (M,) the bounding sphere of each model (``Scene.model_files``), known
    once the meshes are read (None: points at the origin, for a plan of the order alone)."""
    inst = program.instances
    n = int(inst.shape[0])
    if centres is None or radii is None or not n:
        centre, radius = np.zeros((n, 3)), np.zeros(n)
    else:   # scene order
        centre, radius = centres[inst["model"]], radii[inst["model"]]
    if not n:
        return BatchPlan(np.zeros(0, np.int64), np.zeros(0, BATCH), np.zeros(0, np.int64),
                         centre, radius)
    material = inst["material"]
    texture = program.materials["texture"][material].astype(np.int64)
    translucent = np.asarray(translucent_textures, dtype=bool)[texture]
    unlit = unlit_materials(program)[material]
    flat = program.materials["flat"][material]
    model = inst["model"].astype(np.int64)
    order = np.lexsort((model, texture, flat, unlit, translucent))
    keys = np.stack([translucent, unlit, texture, model, flat], axis=1)[order]
    first = np.concatenate(([0], np.flatnonzero((np.diff(keys, axis=0) != 0).any(axis=1)) + 1))
    batches = np.zeros(first.shape[0], dtype=BATCH)
    batches["first"] = first
    batches["count"] = np.diff(np.append(first, n))
    head = keys[first]
    batches["translucent"], batches["unlit"] = head[:, 0], head[:, 1]
    batches["texture"], batches["model"], batches["flat"] = head[:, 2], head[:, 3], head[:, 4]
    batch_of = np.repeat(np.arange(first.shape[0]), batches["count"])
    return BatchPlan(order, batches, batch_of, centre, radius)


def draw_order(batches: np.ndarray, far: np.ndarray) -> list[int]:
    """Batch indices, opaque ones near to far, then translucent ones far to near.

    ``far`` (B,): each batch's farthest bounding-sphere point from the eye, so that large
    backdrops (a ground plane, a sky) come last among the opaque batches and early depth
    testing skips the pixels that objects in front already cover.
    """
    translucent = batches["translucent"]
    order: list[int] = np.lexsort((np.where(translucent, -far, far), translucent)).tolist()
    return order
