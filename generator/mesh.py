"""The indexed triangle mesh every primitive returns and the reader produces."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Mesh:
    """An indexed triangle mesh with one normal and one texture coordinate per vertex.

    Attributes:
        positions: (N, 3) float32, vertex positions x, y, z.
        normals: (N, 3) float32, unit vertex normals.
        uvs: (N, 2) float32, texture coordinates s, t.
        indices: (M, 3) uint32, vertex indices of each triangle; front faces are
            counter-clockwise seen from the side the normals point to.
        has_uvs: False when the source had no texture coordinates (``uvs`` is then
            all zero), so a renderer can warn when such a model is given a texture.

    The constructor packs the vertex attributes into one (N, 8) float32 array
    (``interleaved()``) and keeps ``positions``, ``normals`` and ``uvs`` as views
    into it; indices become C-contiguous uint32. A Mesh handed to the renderer is
    uploaded as it is.
    """

    positions: np.ndarray
    normals: np.ndarray
    uvs: np.ndarray
    indices: np.ndarray
    has_uvs: bool = True

    def __post_init__(self) -> None:
        # object.__setattr__ because the dataclass is frozen: normalise once here
        # so that every consumer can rely on dtype and layout. The three vertex
        # attributes end up as views into one (N, 8) float32 array, the layout of the
        # .3d file and of the GPU vertex buffer, so reading a model and uploading it
        # copies the vertex data once (a reader may hand over such views directly).
        pos, nrm, uv = self.positions, self.normals, self.uvs
        vertices = _interleaved_base(pos, nrm, uv)
        if vertices is None:
            for name, width in (("positions", 3), ("normals", 3), ("uvs", 2)):
                arr = np.asarray(getattr(self, name))
                if arr.ndim != 2 or arr.shape[1] != width:
                    raise ValueError(f"Mesh.{name} must have shape (n, {width}), got {arr.shape}")
            n = np.asarray(pos).shape[0]
            if np.asarray(nrm).shape[0] != n or np.asarray(uv).shape[0] != n:
                raise ValueError("Mesh positions, normals and uvs must have the same length")
            vertices = np.empty((n, 8), dtype=np.float32)
            vertices[:, 0:3] = pos
            vertices[:, 3:6] = nrm
            vertices[:, 6:8] = uv
        object.__setattr__(self, "positions", vertices[:, 0:3])
        object.__setattr__(self, "normals", vertices[:, 3:6])
        object.__setattr__(self, "uvs", vertices[:, 6:8])
        object.__setattr__(self, "_vertices", vertices)
        idx = np.ascontiguousarray(self.indices, dtype=np.uint32)
        if idx.ndim != 2 or idx.shape[1] != 3:
            raise ValueError(f"Mesh.indices must have shape (n, 3), got {idx.shape}")
        object.__setattr__(self, "indices", idx)

    @property
    def vertex_count(self) -> int:
        """Number of vertices N."""
        return int(self.positions.shape[0])

    @property
    def triangle_count(self) -> int:
        """Number of triangles M."""
        return int(self.indices.shape[0])

    def interleaved(self) -> np.ndarray:
        """Return the vertices as one (N, 8) float32 C-contiguous array.

        Columns are x y z nx ny nz s t, the layout of the .3d file and of the
        renderer's vertex buffer.
        """
        # Set by __post_init__ (not a dataclass field, so not in repr, eq or fields()).
        vertices: np.ndarray = self.__dict__["_vertices"]
        return vertices


def _interleaved_base(pos: object, nrm: object, uv: object) -> np.ndarray | None:
    """The (N, 8) float32 array that ``pos``, ``nrm`` and ``uv`` are column views of.

    None unless they are the x y z / nx ny nz / s t columns of one C-ordered (N, 8)
    float32 block of memory (what the .3d reader hands over), so no copy is needed.
    """
    if not (isinstance(pos, np.ndarray) and isinstance(nrm, np.ndarray)
            and isinstance(uv, np.ndarray)):
        return None
    arrays = (pos, nrm, uv)
    if not all(a.dtype == np.float32 and a.ndim == 2 for a in arrays):
        return None
    n = pos.shape[0]
    if [a.shape for a in arrays] != [(n, 3), (n, 3), (n, 2)]:
        return None
    if any(a.strides != (32, 4) for a in arrays) and n > 1:
        return None
    start = pos.__array_interface__["data"][0]
    if (nrm.__array_interface__["data"][0] != start + 12
            or uv.__array_interface__["data"][0] != start + 24):
        return None
    base = np.lib.stride_tricks.as_strided(pos, shape=(n, 8), strides=(32, 4))
    return base


def vertex_normals(positions: np.ndarray, indices: np.ndarray) -> np.ndarray:
    """Smooth, area-weighted unit vertex normals of a triangle mesh.

    ``positions`` (N, 3) float, ``indices`` (M, 3) integer (all < N); returns (N, 3)
    float32. Each triangle adds its unnormalised cross product (length twice its
    area) to its three corners, so big faces weigh more than slivers; a vertex that
    no triangle of non-zero area uses gets a zero normal (it draws nothing anyway).
    Computed in float64: coordinates up to float32's limit do not overflow.
    """
    pos = np.asarray(positions, dtype=np.float64)
    idx = np.asarray(indices).astype(np.intp, copy=False)
    n = pos.shape[0]
    with np.errstate(all="ignore"):
        a = pos[idx[:, 0]]
        u, v = pos[idx[:, 1]] - a, pos[idx[:, 2]] - a
        # The cross product by components: np.cross is several times slower on (M, 3).
        face = np.empty_like(u)
        face[:, 0] = u[:, 1] * v[:, 2] - u[:, 2] * v[:, 1]
        face[:, 1] = u[:, 2] * v[:, 0] - u[:, 0] * v[:, 2]
        face[:, 2] = u[:, 0] * v[:, 1] - u[:, 1] * v[:, 0]
        flat = idx.reshape(-1)
        acc = np.stack(
            [np.bincount(flat, weights=np.repeat(face[:, k], 3), minlength=n) for k in range(3)],
            axis=1,
        )
        length = np.linalg.norm(acc, axis=1, keepdims=True)
        out = np.where(length > 0, acc / np.where(length > 0, length, 1.0), 0.0)
    # A face spanning more than float64 can hold leaves inf/NaN: no usable direction.
    out[~np.isfinite(out).all(axis=1)] = 0.0
    return out.astype(np.float32)
