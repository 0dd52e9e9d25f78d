"""Level of detail: coarser index buffers over a model's own vertices, picked by screen size.

Why: a million-vertex sphere drawn 400 pixels wide is two million mostly sub-pixel triangles,
and lavapipe bins every one of them on a single thread. Far fewer triangles give the same
pixels once each is a few pixels wide.

How a level is made: vertex clustering. The model's bounding box is cut into cubic cells; in
each cell the vertices that also share a coarse normal direction and texture-coordinate tile
(so that creases and texture seams survive) become one, their vertex nearest the cell's target
point (both sides of a seam or crease aim at the same point, so the surface does not open);
triangles left without area vanish. Every level is therefore an index buffer over the *same*
vertices: the levels share the model's vertex buffer. Each level records its error: the
farthest any vertex of the model moved (model units), so its screen error is that times the
instance's scale times pixels per unit at its bounding sphere's nearest point.

When: models under ``MIN_TRIANGLES`` get none; up to ``SYNC_TRIANGLES`` all levels are built
when the model is first drawn (milliseconds); bigger models get one level per grid a frame
asks for, on a daemon thread (``MeshLod``), drawn in full until it is there.

Quadric simplifiers (meshoptimizer's ``simplify``, fast-simplification) give fewer triangles
for the same error but took 18 to 36 s on the million-vertex sphere on this machine (the first
frame takes 1.2 s); a clustering pass in numpy takes about a second there under load, and
needs no compiled dependency (meshoptimizer's PyPI releases are alpha source archives that
build C++ on install; its fast ``simplify_sloppy`` is clustering too).

Which level a batch gets (``draws``): the coarsest whose screen error is at most
``PIXEL_ERROR`` pixels at its nearest visible instance. The budget is the conformance tests'
measure: blurred MAE < 0.5 (0..255) against the full mesh (tests/rendering/test_lod.py renders
scenes both ways and compares). On the CPU path (scenes under 64 instances, or
``gpu_culling=False``) the sizes come from the frame's own culling; on the GPU path the
culling pass writes each batch's largest scale / depth (shaders/cull.comp) and the frame uses
those of its previous submission, two frames old (a camera rushing towards a model gets its
finer level two frames late).
"""

from __future__ import annotations

import threading
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:  # the gpu layer is imported where a level is uploaded
    from generator.mesh import Mesh

    from ..gpu.context import Context
    from ..gpu.memory import Buffer
    from ..gpu.vk import VkBuffer
    from .resources import GpuMesh

# Screen error a level may have where it is drawn: the farthest any vertex moved, in pixels.
# It is a loose bound (most vertices move along the surface): measured at 512x512, levels
# at up to 7 px stayed under MAE 0.25 against the full mesh on a sphere, a torus and a box
# (Phong and Gouraud, textured or not; the budget is 0.5; tests/rendering/test_lod.py checks it).
PIXEL_ERROR = 6.0
# Models with fewer triangles get no levels: their draw costs less than choosing would save.
MIN_TRIANGLES = 256
# A level is kept only if it has at most this fraction of the previous level's triangles.
MIN_REDUCTION = 0.5
# No level coarser than this many triangles (a few-pixel blob needs no fewer).
MIN_LEVEL_TRIANGLES = 32
# Per normal component, how many direction bins split a cell: 4 keeps a cube's corners (three
# normals 90 degrees apart) apart, so creases stay sharp.
NORMAL_BINS = 4
# Texture coordinates are split into tiles of this many per unit: a seam's two sides (u near
# 0 and near 1) stay apart.
UV_TILES = 4
# Models up to this many triangles are simplified at once (milliseconds), so that every
# frame, the first included, is drawn the same; bigger ones on a worker thread.
SYNC_TRIANGLES = 32768
MAX_GRID = 1 << 10        # cells along the box's longest side (10 bits of the cluster key)


@dataclass(frozen=True)
class LodChain:
    """A model's levels: ``indices`` (T,) uint32, every level's triangles one after another,
    level 0 the model's own; ``first``, ``count`` (L,) int64, each level's first index and
    index count in it; ``error`` (L,) float64 ascending, each level's farthest vertex move in
    model units (0 for level 0)."""

    indices: np.ndarray
    first: np.ndarray
    count: np.ndarray
    error: np.ndarray

    @property
    def levels(self) -> int:
        return int(self.error.shape[0])


def single_level(indices: np.ndarray) -> LodChain:
    """The chain of a model drawn only as it is: (M, 3) or (3M,) uint32 ``indices``."""
    idx = np.ascontiguousarray(indices, dtype=np.uint32).reshape(-1)
    return LodChain(idx, np.zeros(1, np.int64), np.array([idx.size], np.int64),
                    np.zeros(1, np.float64))


def position_groups(positions: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per vertex of ``positions`` (N, 3) float32, (N,) int64 each: a number shared by the
    vertices at exactly its position, and how many they are (1 for most; 2 on a texture
    seam or a crease, 3 at a box corner)."""
    bits = np.ascontiguousarray(positions, dtype=np.float32).view(np.uint32).astype(np.uint64)
    # One 64-bit hash per position, sorted once (a lexsort of three columns costs 3x more);
    # a collision would only merge two groups, which steers a choice, nothing more.
    h = (bits[:, 0] * np.uint64(0x9E3779B97F4A7C15) ^ bits[:, 1] * np.uint64(0xC2B2AE3D27D4EB4F)
         ^ bits[:, 2] * np.uint64(0x165667B19E3779F9))
    order = np.argsort(h)
    b = h[order]
    starts = np.concatenate(([0], np.flatnonzero(b[1:] != b[:-1]) + 1))
    sizes = np.diff(np.append(starts, b.shape[0]))
    group = np.empty(positions.shape[0], dtype=np.int64)
    size = np.empty(positions.shape[0], dtype=np.int64)
    group[order] = np.repeat(np.arange(starts.size), sizes)
    size[order] = np.repeat(sizes, sizes)
    return group, size


def _heads(values: np.ndarray, starts: np.ndarray, group: np.ndarray) -> np.ndarray:
    """Per group of a sorted array, the first position holding the group's smallest of
    ``values`` (K,); ``starts`` (G,) where each group begins, ``group`` (K,) of each."""
    at_min = np.flatnonzero(values == np.minimum.reduceat(values, starts)[group])
    return at_min[np.concatenate(([True], group[at_min[1:]] != group[at_min[:-1]]))]


def attribute_keys(normals: np.ndarray, uvs: np.ndarray) -> np.ndarray:
    """(N,) int64 per vertex: its normal bin and texture tile (14 bits), the part of the
    cluster key that does not depend on the grid; ``normals`` (N, 3), ``uvs`` (N, 2)."""
    nb = np.clip(((normals + 1.0) * (NORMAL_BINS / 2)).astype(np.int64), 0, NORMAL_BINS - 1)
    # A whole number u > 0 belongs to the tile below it: u = 1 (a seam's far side) shares
    # its tile with u = 0.99, where copies of a pole are too (else a seam cracks there).
    ut = uvs * np.float32(UV_TILES)
    ub = (np.floor(ut) - ((ut > 0) & (ut % UV_TILES == 0))).astype(np.int64) & 15
    keys: np.ndarray = (nb[:, 0] << 4 | nb[:, 1] << 2 | nb[:, 2]) << 8 | (ub[:, 0] << 4
                                                                          | ub[:, 1])
    return keys


def cluster(positions: np.ndarray, attributes: np.ndarray, grid: int,
            groups: tuple[np.ndarray, np.ndarray],
            active: np.ndarray | None = None) -> np.ndarray:
    """(N,) int64: for each vertex, the vertex that replaces it at ``grid`` cells along the
    bounding box's longest side; ``positions`` (N, 3) float32, ``attributes`` (N,) from
    ``attribute_keys``, ``groups`` from ``position_groups``.

    Only vertices where ``active`` (N,) bool is set take part (default all); the others map
    to themselves. Each cell gets one target point: of its vertices shared by the most
    duplicates (a corner, then a crease or seam), the one nearest their mean. The cell's
    vertices with the same normal bin and texture tile are replaced by their vertex nearest
    that point, so that both sides of a crease or seam move to the same place. Where they
    still would not (a side's cluster lacks that point), those duplicates stay: no cracks.
    """
    n = positions.shape[0]
    ids = np.arange(n, dtype=np.int64) if active is None else np.flatnonzero(active)
    rep = np.arange(n, dtype=np.int64)
    if ids.size == 0:
        return rep
    p = positions if active is None else positions[ids]
    lo = p.min(axis=0)
    side = float((p.max(axis=0) - lo).max())
    scale = np.float32(grid / side if side > 0 else 1.0)
    q = np.minimum((p - lo) * scale, np.float32(grid - 1)).astype(np.int64)
    cell = (q[:, 0] << 10 | q[:, 1]) << 10 | q[:, 2]
    key = cell << 14 | attributes[ids]
    order = np.argsort(key)   # by cell first (its high bits), then by cluster
    pos_group, mult = groups
    ks, cs, ps, ms = key[order], cell[order], p[order], mult[ids][order]
    c_starts = np.concatenate(([0], np.flatnonzero(cs[1:] != cs[:-1]) + 1))
    c_group = np.repeat(np.arange(c_starts.size), np.diff(np.append(c_starts, cs.size)))
    # The cell's target: among its most duplicated vertices, the one nearest their mean.
    cand = ms == np.maximum.reduceat(ms, c_starts)[c_group]
    w = cand.astype(np.float64)
    mean = (np.add.reduceat(ps * w[:, None], c_starts, axis=0)
            / np.add.reduceat(w, c_starts)[:, None])
    d = np.where(cand, ((ps - mean[c_group]) ** 2).sum(axis=1), np.inf)
    target = ps[_heads(d, c_starts, c_group)]
    k_starts = np.concatenate(([0], np.flatnonzero(ks[1:] != ks[:-1]) + 1))
    k_group = np.repeat(np.arange(k_starts.size), np.diff(np.append(k_starts, ks.size)))
    d = ((ps - target[c_group]) ** 2).sum(axis=1)
    heads = _heads(d, k_starts, k_group)
    rep[ids[order]] = ids[order[heads]][k_group]
    # Duplicates of one position must land on one position, or the surface opens there.
    dup = ids[mult[ids] > 1]
    if dup.size:
        g = pos_group[dup]
        o = np.argsort(g, kind="stable")
        g, dup = g[o], dup[o]
        starts = np.concatenate(([0], np.flatnonzero(g[1:] != g[:-1]) + 1))
        at = positions[rep[dup]]
        split = (np.maximum.reduceat(at, starts) != np.minimum.reduceat(at, starts)).any(axis=1)
        sizes = np.diff(np.append(starts, g.size))
        stay = dup[np.repeat(split, sizes)]
        rep[stay] = stay
    return rep


def first_grid(vertices: int) -> int:
    """A surface of N vertices spans ~sqrt(N) of them along a side: the grid where a cell
    holds a few dozen, about the first that removes half the triangles."""
    return min(MAX_GRID, 1 << max(2, int(np.ceil(np.log2(np.sqrt(max(vertices, 1)) / 4)))))


class Simplifier:
    """What clustering needs of one model, computed once: ``positions``, ``normals``
    (N, 3), ``uvs`` (N, 2) float32, ``indices`` (M, 3) uint32. ``level(grid)`` is one
    level, clustered from the full mesh (a level made from the previous one leaves
    T-junctions on creases that open into gaps a level further down)."""

    def __init__(self, positions: np.ndarray, normals: np.ndarray, uvs: np.ndarray,
                 indices: np.ndarray) -> None:
        self.tri = np.ascontiguousarray(indices, dtype=np.uint32).reshape(-1, 3)
        self.pos = np.ascontiguousarray(positions, dtype=np.float32)
        used = np.zeros(self.pos.shape[0], dtype=bool)
        used[self.tri.reshape(-1)] = True
        self.used = np.flatnonzero(used)
        self.groups = position_groups(self.pos)
        self.attributes = attribute_keys(normals, uvs)

    def level(self, grid: int) -> tuple[np.ndarray, float]:
        """(K, 3) uint32 triangles at ``grid`` cells along the longest side, and the
        farthest any vertex moved (model units)."""
        pos = self.pos
        step = cluster(pos, self.attributes, grid, self.groups)
        moved = step[self.tri]
        moved = moved[(moved[:, 0] != moved[:, 1]) & (moved[:, 1] != moved[:, 2])
                      & (moved[:, 0] != moved[:, 2])]
        # Also degenerate: no area (two corners at one position, duplicates of a seam
        # vertex, or three corners on one line, as along a box's edge).
        at = pos[moved].astype(np.float64)
        e1, e2 = at[:, 1] - at[:, 0], at[:, 2] - at[:, 0]
        area2 = (np.cross(e1, e2) ** 2).sum(axis=1)
        longest = np.maximum((e1 ** 2).sum(axis=1), (e2 ** 2).sum(axis=1))
        coarse = moved[area2 > 1e-12 * longest ** 2].astype(np.uint32)
        u = self.used
        shift = float(np.sqrt(((pos[u] - pos[step[u]]) ** 2).sum(axis=1).max())) if u.size \
            else 0.0
        return coarse, shift

    def first_grid(self) -> int:
        return first_grid(self.pos.shape[0])


def build_levels(positions: np.ndarray, normals: np.ndarray, uvs: np.ndarray,
                 indices: np.ndarray) -> LodChain:
    """Every level of a model at once: ``positions``, ``normals`` (N, 3), ``uvs`` (N, 2)
    float32, ``indices`` (M, 3) uint32 (module docs); grids halving from
    ``Simplifier.first_grid``, a level kept where it has at most ``MIN_REDUCTION`` of the
    previous one's triangles. (Big models get theirs one at a time, as asked: ``MeshLod``.)
    """
    tri = np.ascontiguousarray(indices, dtype=np.uint32).reshape(-1, 3)
    if tri.shape[0] < MIN_TRIANGLES or positions.shape[0] == 0:
        return single_level(tri)
    simp = Simplifier(positions, normals, uvs, tri)
    parts, errors = [tri.reshape(-1)], [0.0]
    grid = simp.first_grid()
    while grid >= 2:
        coarse, shift = simp.level(grid)
        grid //= 2
        if coarse.shape[0] > MIN_REDUCTION * parts[-1].size / 3:
            continue   # too little gained at this grid: try a coarser one
        if coarse.shape[0] < MIN_LEVEL_TRIANGLES:
            break
        parts.append(coarse.reshape(-1))
        errors.append(max(shift, errors[-1]))
    count = np.array([p.size for p in parts], dtype=np.int64)
    first = np.concatenate(([0], np.cumsum(count)[:-1])).astype(np.int64)
    return LodChain(np.concatenate(parts), first, count, np.array(errors, dtype=np.float64))


def pixels_per_unit(proj: np.ndarray, height: int, depth: np.ndarray) -> np.ndarray:
    """(K,) float64 pixels per world unit at eye-space distances ``depth`` (K,) in front of
    the eye (positive), for projection ``proj`` (4, 4) into a ``height``-pixel image; infinite
    at or behind the eye. Works for perspective (w = depth) and orthographic (w = 1)."""
    w = -proj[3, 2] * np.asarray(depth, dtype=np.float64) + proj[3, 3]
    f = abs(float(proj[1, 1])) * height / 2.0
    with np.errstate(divide="ignore"):
        return np.where(w > 1e-9, f / np.maximum(w, 1e-9), np.inf)


@dataclass
class _Level:
    grid: int
    error: float          # farthest vertex move, model units
    count: int            # indices
    indices: Buffer


class MeshLod:
    """One model's levels on the GPU, shared by every renderer of its mesh cache.

    A model of up to ``SYNC_TRIANGLES`` triangles gets all its levels at once (milliseconds,
    so every frame, the first included, is drawn the same). A bigger one gets a level when a
    frame after the first asks for it (``choose``): the grid whose bound (a cell's diagonal)
    meets the budget is built on a daemon thread, about a second for a million vertices, while the
    frames go on with what is there (the full mesh at first); a camera that stays put costs
    one pass over the model, not one per level.
    """

    def __init__(self, source: Mesh) -> None:
        self._source: Mesh | None = source
        self._simp: Simplifier | None = None
        self._levels: list[_Level] = []                 # uploaded, any order
        self._built: list[tuple[int, np.ndarray, float]] = []   # from the worker
        self._asked: set[int] = set()
        self._asks = 0                     # choose() calls so far
        self._useless: set[int] = set()    # grids that removed too little
        self._lock = threading.Lock()
        self._idle = threading.Event()
        self._idle.set()
        self._worker: threading.Thread | None = None
        self.triangles = int(source.indices.shape[0])
        self.side = 0.0   # the box's longest side over all vertices, when first needed
        self._first_grid = first_grid(source.positions.shape[0])
        if self.triangles <= SYNC_TRIANGLES:
            chain = build_levels(source.positions, source.normals,
                                 source.uvs, source.indices)
            for k in range(1, chain.levels):
                tri = chain.indices[chain.first[k]:chain.first[k] + chain.count[k]]
                self._built.append((-k, tri, float(chain.error[k])))
            self._source = None
            self.complete = True   # nothing more to build
        else:
            self.complete = False

    # -- the worker --------------------------------------------------------------------------

    def _ask(self, grid: int) -> None:
        with self._lock:
            if grid in self._asked:
                return
            self._asked.add(grid)
            self._idle.clear()
            if self._worker is None:
                self._worker = threading.Thread(target=self._work, name="vkengine-lod",
                                                daemon=True)
                self._worker.start()

    def _work(self) -> None:
        done: set[int] = set()
        while True:
            with self._lock:
                todo = sorted(self._asked - done)
                if not todo:
                    self._worker = None
                    self._idle.set()
                    return
            grid = todo[0]
            done.add(grid)
            try:
                if self._simp is None:
                    src = self._source
                    assert src is not None  # dropped only once the simplifier holds it
                    self._simp = Simplifier(src.positions, src.normals,
                                            src.uvs, src.indices)
                    self._source = None
                tri, error = self._simp.level(grid)
            except MemoryError:   # no level then: the model is drawn as it is
                continue
            with self._lock:
                self._built.append((grid, tri, error))

    def wait(self, timeout: float | None = None) -> bool:
        """Wait until every level asked for is built (tests and benchmarks); whether so."""
        return self._idle.wait(timeout)

    # -- per frame -----------------------------------------------------------------------

    def _upload(self, ctx: Context) -> None:
        from ..gpu.memory import upload_buffer
        from ..gpu.vk import vk

        with self._lock:
            built, self._built = self._built, []
        for grid, tri, error in built:
            if tri.shape[0] > MIN_REDUCTION * self.triangles or tri.shape[0] == 0:
                self._useless.add(grid)
                continue
            buf = upload_buffer(ctx, tri.reshape(-1), vk.VK_BUFFER_USAGE_INDEX_BUFFER_BIT)
            self._levels.append(_Level(grid, error, int(tri.size), buf))

    def choose(self, ctx: Context, size: float,
               pixel_error: float = PIXEL_ERROR) -> tuple[VkBuffer, int] | None:
        """(index buffer, index count) of the coarsest level within ``pixel_error`` pixels
        at ``size`` pixels per model unit, or None for the full mesh; asks for the level
        that would serve if none built does."""
        if self._built:
            self._upload(ctx)
        if not size > 0:
            return None
        budget = pixel_error / size
        best = None
        for lv in self._levels:
            if lv.error <= budget and (best is None or lv.count < best.count):
                best = lv
        self._asks += 1
        # Not for a first frame: a one-frame render would pay the build and gain nothing.
        if not self.complete and self._asks > 1:
            if not self.side and self._source is not None:
                # Over all vertices: at least the side that clustering uses.
                self.side = float(np.ptp(self._source.positions, axis=0).max())
            # The bound: no vertex moves farther than a cell's diagonal.
            grid = 1 << max(2, int(np.ceil(np.log2(max(np.sqrt(3.0) * self.side / budget,
                                                       1.0)))))
            # Finer grids remove too little (and one that did, the next coarser): their
            # vertices mostly move less than the bound, and a level is used only if so.
            grid = min(grid, self._first_grid)
            while grid in self._useless and grid > 4:
                grid //= 2
            if grid <= MAX_GRID and grid not in self._useless and (
                    best is None or best.grid > grid):
                self._ask(grid)
        return None if best is None else (best.indices.handle, best.count)

    def destroy(self) -> None:
        for lv in self._levels:
            lv.indices.destroy()
        self._levels.clear()


def start(mesh: GpuMesh) -> MeshLod | None:
    """``mesh.lod`` (a ``resources.GpuMesh``), its build started on first call; None for a
    model with fewer than ``MIN_TRIANGLES`` triangles. Shared by every renderer of the
    mesh cache, so a model is simplified once."""
    if mesh.lod is None and mesh.source is not None:
        src = mesh.source
        mesh.source = None
        if src.indices.shape[0] >= MIN_TRIANGLES:
            mesh.lod = MeshLod(src)
    return mesh.lod


def screen_sizes(world_centre: np.ndarray, world_radius: np.ndarray, scale: np.ndarray,
                 view: np.ndarray, proj: np.ndarray) -> np.ndarray:
    """(K,) float64: per instance, screen pixels per model unit per pixel of image height at
    its bounding sphere's nearest point (times the image height: pixels per model unit);
    infinite where the sphere reaches the eye. ``world_centre`` (K, 3), ``world_radius`` and
    ``scale`` (K,) (its world matrix's largest axis length)."""
    depth = -(world_centre @ view[2, :3] + view[2, 3]) - world_radius
    sizes: np.ndarray = pixels_per_unit(proj, 1, depth) * np.asarray(scale, dtype=np.float64)
    return sizes


def from_gpu(sizes: np.ndarray, proj: np.ndarray) -> np.ndarray | None:
    """What ``batch_max(screen_sizes(...))`` gives, from the culling pass's per-batch
    scale / depth ``sizes`` (B,) (``GpuCulling.take_sizes``), for a perspective ``proj``
    (None for any other: the pass knows depth, not w)."""
    if proj[3, 3] != 0 or proj[3, 2] != -1:
        return None
    scaled: np.ndarray = sizes * (abs(float(proj[1, 1])) / 2.0)
    return scaled


def batch_max(values: np.ndarray, counts: np.ndarray) -> np.ndarray:
    """(B,) the largest of ``values`` (K,) per batch, the batches' ``counts`` (B,) summing to
    K in order; 0 for empty batches."""
    counts = np.asarray(counts)
    out = np.zeros(counts.shape[0], dtype=np.float64)
    full = counts > 0
    if full.any():
        starts = (np.cumsum(counts) - counts)[full]
        out[full] = np.maximum.reduceat(np.asarray(values, dtype=np.float64), starts)
    return out


def draws(ctx: Context, lods: list[tuple[int, MeshLod]], sizes: np.ndarray, height: int,
          pixel_error: float = PIXEL_ERROR) -> dict[int, tuple[VkBuffer, int, int]]:
    """Per batch drawn coarser than its model: batch -> (index buffer handle, first index,
    index count). ``lods``: (batch, its mesh's levels); ``sizes`` (B,) from ``batch_max``
    over ``screen_sizes``; ``height`` the image's in pixels."""
    out = {}
    for b, lod in lods:
        level = lod.choose(ctx, float(sizes[b]) * height, pixel_error)
        if level is not None:
            out[b] = (level[0], 0, level[1])
    return out
