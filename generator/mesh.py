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

    The constructor converts its inputs to C-contiguous arrays of those dtypes
    (a no-op when they already are) and checks the shapes, so a Mesh handed to
    the renderer can be uploaded as it is.
    """

    positions: np.ndarray
    normals: np.ndarray
    uvs: np.ndarray
    indices: np.ndarray

    def __post_init__(self) -> None:
        # object.__setattr__ because the dataclass is frozen: normalise once here
        # so that every consumer can rely on dtype and layout.
        for name, dtype, width in (
            ("positions", np.float32, 3),
            ("normals", np.float32, 3),
            ("uvs", np.float32, 2),
            ("indices", np.uint32, 3),
        ):
            arr = np.ascontiguousarray(getattr(self, name), dtype=dtype)
            if arr.ndim != 2 or arr.shape[1] != width:
                raise ValueError(f"Mesh.{name} must have shape (n, {width}), got {arr.shape}")
            object.__setattr__(self, name, arr)
        n = self.positions.shape[0]
        if self.normals.shape[0] != n or self.uvs.shape[0] != n:
            raise ValueError("Mesh positions, normals and uvs must have the same length")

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
        out = np.empty((self.vertex_count, 8), dtype=np.float32)
        out[:, 0:3] = self.positions
        out[:, 3:6] = self.normals
        out[:, 6:8] = self.uvs
        return out
