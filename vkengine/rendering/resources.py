"""Memoised GPU copies of model files and images, keyed by resolved path.

A scene that names the same model (or texture) a thousand times gets one vertex and
index buffer (or one texture) for it: the seed's ``VertexBuffers`` map.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from generator.inputs import resolve
from generator.mesh import Mesh

from ..errors import EngineError
from ..gpu.context import Context
from ..gpu.image import Image, create_texture
from ..gpu.memory import Buffer, upload_buffer
from ..gpu.vk import vk
from ..log import child
from ..scene.images import read_image, to_rgba  # noqa: F401  (read here for the caches)

if TYPE_CHECKING:
    from ..scene import Scene
    from .lod import MeshLod

_log = child(__name__)


@dataclass
class GpuMesh:
    vertices: Buffer
    indices: Buffer
    index_count: int
    vertex_count: int
    # Kept on the CPU for the normals overlay; (N, 3) float32 each.
    positions: np.ndarray
    normals: np.ndarray
    centre: np.ndarray | None = None   # (3,) bounding-sphere centre (box centre) in model space
    radius: float = 0.0
    has_uvs: bool = True  # False: the file had no texture coordinates (all zero)
    # Level of detail (lod.py): the model as read, until its levels are asked for, then
    # the levels (a lod.MeshLod, None for models too small to simplify).
    source: Mesh | None = None
    lod: MeshLod | None = None

    def destroy(self) -> None:
        if self.lod is not None:
            self.lod.destroy()
        self.indices.destroy()
        self.vertices.destroy()


@dataclass
class GpuTexture:
    image: Image
    translucent: bool  # some texel has alpha < 255: drawn blended, after opaque geometry

    def destroy(self) -> None:
        self.image.destroy()


def cache_key(path: Path) -> Path:
    """The resolved path a cache keys a file by; a loop of symbolic links is an
    EngineError naming it."""
    try:
        return resolve(path)
    except OSError as exc:
        raise EngineError(f"{path}: cannot read: {exc.strerror or exc}") from None


class ModelPrefetch:
    """Reads model files on a worker thread while Vulkan is being set up.

    File reading and numpy's checks release the GIL, so a big model is read while the
    main thread creates the instance, device and pipelines (first frame sooner).
    """

    def __init__(self, paths: list[Path]) -> None:
        from concurrent.futures import ThreadPoolExecutor

        from generator import read_model

        self._pool = ThreadPoolExecutor(max_workers=1, thread_name_prefix="vkengine-models")
        self._futures = {}
        for p in paths:
            try:
                key = resolve(p)
            except OSError:
                continue  # not prefetched: MeshCache.get reports it
            self._futures[key] = self._pool.submit(read_model, p)
        self._pool.shutdown(wait=False)

    def take(self, path: Path) -> Mesh | None:
        """The Mesh read for ``path`` (re-raising its ModelError), or None if not asked."""
        future = self._futures.pop(path, None)
        return None if future is None else future.result()

    def cancel(self) -> None:
        for f in self._futures.values():
            f.cancel()
        self._futures.clear()


class MeshCache:
    """One ``GpuMesh`` per distinct model file."""

    def __init__(self, ctx: Context, prefetch: ModelPrefetch | None = None) -> None:
        self.ctx = ctx
        self._meshes: dict[Path, GpuMesh] = {}
        self._prefetch = prefetch

    def get(self, path: Path) -> GpuMesh:
        key = cache_key(path)
        mesh = self._meshes.get(key)
        if mesh is None:
            mesh = self._meshes[key] = self._load(key)
        return mesh

    def _load(self, path: Path) -> GpuMesh:
        from generator import ModelError, read_model

        try:
            m = self._prefetch.take(path) if self._prefetch is not None else None
            if m is None:
                m = read_model(path)
        except ModelError as exc:
            raise EngineError(str(exc)) from None
        vbuf = upload_buffer(self.ctx, m.interleaved(), vk.VK_BUFFER_USAGE_VERTEX_BUFFER_BIT)
        try:
            idx = np.ascontiguousarray(m.indices, dtype=np.uint32).reshape(-1)
            ibuf = upload_buffer(self.ctx, idx, vk.VK_BUFFER_USAGE_INDEX_BUFFER_BIT)
        except BaseException:
            vbuf.destroy()
            raise
        lo = m.positions.min(axis=0) if len(m.positions) else np.zeros(3)
        hi = m.positions.max(axis=0) if len(m.positions) else np.zeros(3)
        centre = (lo + hi) / 2.0
        # The box's circumscribed sphere: a bound, cheap even for a million vertices.
        radius = float(np.linalg.norm(hi - lo)) / 2.0
        return GpuMesh(vbuf, ibuf, int(idx.size), int(m.positions.shape[0]), m.positions,
                       m.normals, centre.astype(np.float64), radius, m.has_uvs, m)

    def __len__(self) -> int:
        return len(self._meshes)

    def __contains__(self, key: Path) -> bool:
        """Whether the mesh of the file ``key`` (a ``cache_key``) is held."""
        return key in self._meshes

    def evict(self, key: Path) -> None:
        """Destroy the mesh of ``key`` if held (no draw in flight may still use it)."""
        mesh = self._meshes.pop(key, None)
        if mesh is not None:
            mesh.destroy()

    def prefetch(self, paths: list[Path]) -> None:
        """Read the model files ``paths`` on a worker thread from now on, for ``get``
        (what an earlier call asked and ``get`` did not take is cancelled)."""
        if self._prefetch is not None:
            self._prefetch.cancel()
        self._prefetch = ModelPrefetch(paths) if paths else None

    def destroy(self) -> None:
        if self._prefetch is not None:
            self._prefetch.cancel()
        for mesh in reversed(list(self._meshes.values())):
            mesh.destroy()
        self._meshes.clear()


def uv_warnings(scene: Scene, meshes: list[GpuMesh]) -> list[str]:
    """One line per model file without texture coordinates that the scene textures.

    ``meshes`` parallels ``scene.model_files``. Such a model samples its texture at
    s = t = 0 everywhere, so it shows one colour: worth telling the user.
    """
    textured: dict[int, Path] = {}
    for mi, mat in zip(scene.instance_model.tolist(), scene.instance_material.tolist(),
                       strict=True):
        tex = scene.materials[mat].texture
        if tex is not None and not meshes[mi].has_uvs:
            textured.setdefault(mi, tex)
    return [f"{scene.model_files[mi]}: the model has no texture coordinates, so its "
            f"texture {Path(tex).name} shows as one colour (the texel at s = t = 0)"
            for mi, tex in sorted(textured.items())]


def _warn(line: str) -> None:
    _log.warning("%s", line)


class TextureCache:
    """One ``GpuTexture`` per distinct image file; ``None`` maps to a 1x1 white texture.

    Images larger than the device's ``maxImageDimension2D`` are downscaled to it, with
    a warning on the ``vkengine.rendering.resources`` logger (vkengine/log.py).
    """

    def __init__(self, ctx: Context) -> None:
        self.ctx = ctx
        self._textures: dict[Path | None, GpuTexture] = {}

    def get(self, path: Path | None) -> GpuTexture:
        key = None if path is None else cache_key(path)
        tex = self._textures.get(key)
        if tex is None:
            rgba = (np.full((1, 1, 4), 255, dtype=np.uint8) if key is None
                    else read_image(key, self.ctx.limits.max_image_dimension, _warn))
            translucent = bool((rgba[..., 3] < 255).any())
            tex = self._textures[key] = GpuTexture(create_texture(self.ctx, rgba), translucent)
        return tex

    def __len__(self) -> int:
        return len(self._textures)

    def __contains__(self, key: Path | None) -> bool:
        """Whether the texture of ``key`` (a ``cache_key``, or None) is held."""
        return key in self._textures

    def evict(self, key: Path | None) -> None:
        """Destroy the texture of ``key`` if held (no draw in flight may still use it)."""
        tex = self._textures.pop(key, None)
        if tex is not None:
            tex.destroy()

    def destroy(self) -> None:
        for tex in reversed(list(self._textures.values())):
            tex.destroy()
        self._textures.clear()
