"""Vectorised building blocks shared by the primitives: argument checks and index templates."""

from __future__ import annotations

import math

import numpy as np

from .errors import UsageError

#: Largest vertex count a primitive may be asked for. 50 M vertices is 1.6 GB of
#: vertex data; beyond that a typo (an extra zero) would exhaust memory instead
#: of giving a clear error.
MAX_VERTICES = 50_000_000


def check_length(name: str, value: float) -> float:
    """Return ``value`` as float if it is a finite number > 0, else raise UsageError naming it."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise UsageError(f"{name} must be a positive number (got {value!r})") from None
    if not math.isfinite(v) or v <= 0.0:
        raise UsageError(f"{name} must be a positive number (got {value!r})")
    return v


def check_count(name: str, value: int, minimum: int) -> int:
    """Return ``value`` as int if it is an integer >= ``minimum``, else raise UsageError."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        if isinstance(value, float) and value.is_integer():
            value = int(value)
        else:
            raise UsageError(f"{name} must be an integer >= {minimum} (got {value!r})")
    if value < minimum:
        raise UsageError(f"{name} must be an integer >= {minimum} (got {value!r})")
    return int(value)


def check_vertex_budget(vertices: int) -> None:
    """Refuse meshes above MAX_VERTICES before any array is allocated."""
    if vertices > MAX_VERTICES:
        raise UsageError(
            f"the requested mesh would have {vertices:,} vertices, more than the limit "
            f"of {MAX_VERTICES:,}; use fewer divisions/slices/stacks"
        )


def grid_triangles(rows: int, cols: int, stride: int, offset: int = 0) -> np.ndarray:
    """Triangles of a grid of ``rows`` x ``cols`` quads.

    Vertex (r, c) has index ``offset + r * stride + c``. Each quad is split along its
    (r, c+1)-(r+1, c) diagonal into (r,c)(r,c+1)(r+1,c) and (r,c+1)(r+1,c+1)(r+1,c),
    counter-clockwise seen from the side of ``d/dc x d/dr`` (the column direction
    crossed with the row direction). That diagonal is the course engine's: its
    wireframe screenshots show it. Returns (rows*cols*2, 3) uint32.
    """
    base = (
        np.arange(rows, dtype=np.uint32)[:, None] * np.uint32(stride)
        + np.arange(cols, dtype=np.uint32)[None, :]
        + np.uint32(offset)
    )
    s = np.uint32(stride)
    one = np.uint32(1)
    tri = np.empty((rows, cols, 2, 3), dtype=np.uint32)
    tri[:, :, 0, 0] = base
    tri[:, :, 0, 1] = base + one
    tri[:, :, 0, 2] = base + s
    tri[:, :, 1, 0] = base + one
    tri[:, :, 1, 1] = base + s + one
    tri[:, :, 1, 2] = base + s
    return tri.reshape(-1, 3)


def flipped(tris: np.ndarray) -> np.ndarray:
    """Reverse the winding of (M, 3) triangles (swap the last two corners)."""
    return np.ascontiguousarray(tris[:, [0, 2, 1]])
