"""The overlay lines (``--axes``, ``--paths``, ``--normals``) as ``layouts.LINE_VERTEX``
arrays in world space, two vertices per segment."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING

import numpy as np

from . import layouts as L

if TYPE_CHECKING:
    from ..scene import CatmullRom, Frame
    from .batching import Batch
    from .renderer import RenderOptions

AXIS_LENGTH = 100.0
PATH_SAMPLES = 100
NORMAL_LENGTH = 0.1
NORMAL_LIMIT = 500_000   # vertices whose normals are drawn, at most


def axes() -> np.ndarray:
    """(6,) the x, y and z axes, red, green and blue, from -AXIS_LENGTH to AXIS_LENGTH."""
    v = np.zeros(6, dtype=L.LINE_VERTEX)
    for k in range(3):
        v["position"][2 * k, k], v["position"][2 * k + 1, k] = -AXIS_LENGTH, AXIS_LENGTH
        v["color"][2 * k: 2 * k + 2, k] = 1.0
    return v


def paths(curves: Sequence[CatmullRom], t: float) -> list[np.ndarray]:
    """Each timed curve as a closed polyline of PATH_SAMPLES segments, placed by its
    parent's matrix at time ``t``."""
    out = []
    for path in curves:
        pts = np.asarray(path.sample(PATH_SAMPLES), dtype=np.float64)
        m = np.asarray(path.parent_matrix(t), dtype=np.float64)
        world = pts @ m[:3, :3].T + m[:3, 3]
        seg = np.zeros(2 * len(world), dtype=L.LINE_VERTEX)
        seg["position"][0::2] = world
        seg["position"][1::2] = np.roll(world, -1, axis=0)
        seg["color"] = (1.0, 1.0, 0.3)
        out.append(seg)
    return out


def normals(batches: Sequence[Batch], order: np.ndarray, frame: Frame,
            limit: int = NORMAL_LIMIT) -> np.ndarray:
    """World-space segments from each vertex along its normal, batch by batch until
    ``limit`` vertices; ``frame`` is the evaluated scene (``world``, ``normal``)."""
    out = []
    total = 0
    for b in batches:
        idx = order[b.first:b.first + b.count]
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
        seg["position"][..., 1, :] = wp + NORMAL_LENGTH * wn
        seg["color"] = (0.2, 0.8, 1.0)
        out.append(seg.reshape(-1))
        total += len(idx) * len(p)
    return np.concatenate(out) if out else np.zeros(0, dtype=L.LINE_VERTEX)


def overlay(options: RenderOptions, curves: Sequence[CatmullRom], t: float,
            evaluate: Callable[[], Frame], batches: Sequence[Batch],
            order: np.ndarray) -> np.ndarray:
    """(V,) every line the options ask for; ``evaluate()`` gives the scene at ``t``
    (called only for normals)."""
    parts = []
    if options.axes:
        parts.append(axes())
    if options.paths:
        parts += paths(curves, t)
    if options.normals:
        parts.append(normals(batches, order, evaluate()))
    return np.concatenate(parts) if parts else np.zeros(0, dtype=L.LINE_VERTEX)


__all__ = ["AXIS_LENGTH", "PATH_SAMPLES", "axes", "normals", "overlay", "paths"]
