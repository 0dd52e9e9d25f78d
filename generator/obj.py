"""Wavefront OBJ output (v / vn / vt / f a/a/a), for tools that do not read PLY."""

from __future__ import annotations

import os

import numpy as np

from ._atomic import atomic_writer
from .mesh import Mesh


def _rows(fmt: str, rows: np.ndarray, chunk: int = 65536) -> list[bytes]:
    """Format (n, k) rows with a per-row printf format, a chunk at a time."""
    out = []
    for start in range(0, rows.shape[0], chunk):
        block = rows[start : start + chunk]
        out.append(((fmt * block.shape[0]) % tuple(block.ravel().tolist())).encode("ascii"))
    return out


def write_obj(path: str | os.PathLike[str], mesh: Mesh, comment: str = "") -> None:
    """Write ``mesh`` as OBJ, atomically.

    Position, normal and texture coordinate share one index per vertex, so
    faces are written as ``f a/a/a b/b/b c/c/c`` with 1-based indices.
    """
    with atomic_writer(path) as f:
        if comment:
            f.write(("# " + " ".join(comment.split()) + "\n").encode("ascii", "replace"))
        f.write(f"# {mesh.vertex_count} vertices, {mesh.triangle_count} triangles\n".encode())
        for part in (
            _rows("v %.9g %.9g %.9g\n", mesh.positions),
            _rows("vn %.9g %.9g %.9g\n", mesh.normals),
            _rows("vt %.9g %.9g\n", mesh.uvs),
            _rows(
                "f %d/%d/%d %d/%d/%d %d/%d/%d\n",
                np.repeat(mesh.indices.astype(np.int64) + 1, 3, axis=1),
            ),
        ):
            for chunk in part:
                f.write(chunk)
