"""Mesh and texture caches kept between renders (``vkengine.Renderer``'s): they count
their uploads and read a file again once it changed on disk since its upload.

``file_signature`` is how a change is seen: (modification time, size) of the file, the
same test the window's live reload makes.
"""

from __future__ import annotations

from collections.abc import Iterable
from pathlib import Path

from ..errors import EngineError
from ..gpu.context import Context
from .resources import GpuMesh, GpuTexture, MeshCache, TextureCache, cache_key


def file_signature(path: Path) -> tuple[int, int] | None:
    """(modification time in ns, size) of a file, or None when it cannot be stat()ed: what
    the Renderer and the window compare to see that a file changed."""
    try:
        st = path.stat()
    except OSError:
        return None
    return st.st_mtime_ns, st.st_size


def _keys(paths: Iterable[Path | None]) -> set[Path]:
    """The cache keys of ``paths`` (None skipped); a path that cannot be resolved is
    skipped too: the cache's ``get`` reports it."""
    keys = set()
    for p in paths:
        if p is None:
            continue
        try:
            keys.add(cache_key(p))
        except EngineError:
            continue
    return keys


class ReloadingMeshCache(MeshCache):
    """A ``MeshCache`` that counts its uploads (``uploads``) and, at ``refresh``, drops
    the meshes whose file changed since their upload."""

    def __init__(self, ctx: Context) -> None:
        super().__init__(ctx)
        self.uploads = 0
        self.signatures: dict[Path, tuple[int, int] | None] = {}

    def get(self, path: Path) -> GpuMesh:
        key = cache_key(path)
        if key in self:
            return super().get(key)
        self.signatures[key] = file_signature(key)
        mesh = super().get(key)
        self.uploads += 1
        return mesh

    def refresh(self, paths: Iterable[Path]) -> None:
        """Drop meshes whose file changed since upload; read missing ones meanwhile on a
        worker thread (no render may be using this cache)."""
        missing = []
        for key in _keys(paths):
            if key in self and self.signatures.get(key) != file_signature(key):
                self.ctx.wait_idle()
                self.evict(key)
            if key not in self:
                missing.append(key)
        self.prefetch(missing)


class ReloadingTextureCache(TextureCache):
    """A ``TextureCache`` that counts its uploads (``uploads``, the white texture
    included) and, at ``refresh``, drops the textures whose file changed since upload."""

    def __init__(self, ctx: Context) -> None:
        super().__init__(ctx)
        self.uploads = 0
        self.signatures: dict[Path | None, tuple[int, int] | None] = {}

    def get(self, path: Path | None) -> GpuTexture:
        key = None if path is None else cache_key(path)
        if key in self:
            return super().get(key)
        self.signatures[key] = None if key is None else file_signature(key)
        tex = super().get(key)
        self.uploads += 1
        return tex

    def refresh(self, paths: Iterable[Path | None]) -> None:
        """Drop textures whose file changed since upload (no render may be using them)."""
        for key in _keys(paths):
            if key in self and self.signatures.get(key) != file_signature(key):
                self.ctx.wait_idle()
                self.evict(key)


__all__ = ["ReloadingMeshCache", "ReloadingTextureCache", "file_signature"]
