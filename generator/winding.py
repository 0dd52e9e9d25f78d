"""Which way other groups' triangles face, and the normals of models that have none.

Other groups' files list triangles as three consecutive vertices, counter-clockwise seen
from outside in most; groups whose engines never culled wrote some (or all) of them the
other way round. ``winding`` tells: with the file's normals, by the share of triangles
whose corner order disagrees with them; without, by the shared edges two triangles run
the same way (a consistently wound surface runs each shared edge once each way) and, for
a closed surface, by the sign of its volume. Such a model is drawn from both sides, as
their engines drew it: ``double_sided`` repeats each triangle with its corners reversed,
so whichever side faces the camera is a front face and back-face culling, the GPU
culling pass and every pipeline stay as they are (no per-model cull mode to carry).

``crease_normals`` computes the normals of a model without: smooth across edges whose
faces meet at less than 60 degrees, sharp at the others (a sphere is smooth and a box
keeps flat faces, as the generator's own models are).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: Faces meeting at more than this angle keep their own normals (degrees).
CREASE_DEGREES = 60.0
#: Corner pairs compared at most for crease normals; beyond it: smooth normals.
_MAX_PAIRS = 40_000_000


def weld(positions: np.ndarray) -> np.ndarray:
    """One id per distinct position (positions closer than 1e-6 of the model's size
    share one), (N,) int64: other groups repeat a shared corner in each triangle."""
    pos = np.asarray(positions, dtype=np.float64)
    if len(pos) == 0:
        return np.zeros(0, np.int64)
    extent = float(np.ptp(pos, axis=0).max()) or 1.0
    with np.errstate(all="ignore"):
        q = np.round(pos / (extent * 1e-6))
    q[~np.isfinite(q)] = 0
    return unique_rows(q)[1]


def unique_rows(table: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(the distinct rows of the 2-D ``table``, in sorted order; for each row of
    ``table`` the index of its distinct row, int64): ``np.unique(axis=0)``, by a lexical
    sort of the columns, several times faster."""
    if len(table) == 0:
        return table[:0], np.zeros(0, np.int64)
    order = np.lexsort(table.T[::-1])
    ordered = table[order]
    new = np.ones(len(table), bool)
    new[1:] = (ordered[1:] != ordered[:-1]).any(axis=1)
    ids = np.cumsum(new) - 1
    inverse = np.empty(len(table), np.int64)
    inverse[order] = ids
    return ordered[new], inverse


def _face_normals(pos: np.ndarray, faces: np.ndarray) -> np.ndarray:
    a = pos[faces[:, 0]]
    with np.errstate(all="ignore"):
        return np.cross(pos[faces[:, 1]] - a, pos[faces[:, 2]] - a)


@dataclass(frozen=True)
class Winding:
    """How a model's triangles are wound: ``reversed`` of ``counted`` triangles (of
    non-zero area) face the other way; ``inside_out`` when all of them do."""

    counted: int
    reversed: int
    how: str  # "normals" or "edges"

    @property
    def consistent(self) -> bool:
        return self.reversed <= 0.01 * self.counted

    @property
    def inside_out(self) -> bool:
        return self.counted > 0 and self.reversed >= 0.99 * self.counted

    def describe(self) -> str:
        if self.consistent:
            return ""
        if self.inside_out:
            return (f"every triangle is wound clockwise seen from outside "
                    f"({self.how}): drawn from both sides")
        return (f"mixed winding ({self.reversed:,} of {self.counted:,} triangles the other "
                f"way, by their {self.how}): drawn from both sides")


def winding(pos: np.ndarray, faces: np.ndarray, normals: np.ndarray | None) -> Winding:
    """How the triangles ``faces`` of ``pos`` are wound (see the module's text)."""
    pos = np.asarray(pos, dtype=np.float64)
    ids = weld(pos)
    tri = ids[faces]
    keep = (tri[:, 0] != tri[:, 1]) & (tri[:, 1] != tri[:, 2]) & (tri[:, 0] != tri[:, 2])
    fn = _face_normals(pos, faces)
    area = np.linalg.norm(fn, axis=1)
    extent = float(np.ptp(pos, axis=0).max()) if len(pos) else 0.0
    keep &= area > (extent * extent) * 1e-12
    if normals is not None:
        given = np.asarray(normals, dtype=np.float64)[faces].sum(axis=1)
        dots = np.einsum("ij,ij->i", fn, given)
        usable = keep & (np.linalg.norm(given, axis=1) > 1e-6)
        if usable.sum() >= 0.5 * max(int(keep.sum()), 1):
            return Winding(int(usable.sum()), int((dots[usable] < 0).sum()), "normals")
    return _by_edges(pos, tri[keep], faces[keep])


def _by_edges(pos: np.ndarray, tri: np.ndarray, faces: np.ndarray) -> Winding:
    m = len(tri)
    if m == 0:
        return Winding(0, 0, "edges")
    n = int(tri.max()) + 1
    a = tri.reshape(-1)
    b = tri[:, [1, 2, 0]].reshape(-1)
    key = np.minimum(a, b) * n + np.maximum(a, b)
    forward = (a < b).astype(np.int64)
    uniq, inverse, count = np.unique(key, return_inverse=True, return_counts=True)
    ways = np.bincount(inverse.reshape(-1), weights=forward, minlength=len(uniq))
    shared = count == 2
    same_way = shared & (ways != 1)
    # An edge run the same way by both its triangles: one of them is the other way round.
    bad_edges = int(same_way.sum())
    closed = shared.sum() >= 0.95 * len(uniq)
    if closed and bad_edges == 0:
        p = pos[faces]
        volume = float(np.einsum("ij,ij->i", p[:, 0], np.cross(p[:, 1], p[:, 2])).sum())
        if volume < 0:
            return Winding(m, m, "edges")
    # Each triangle the other way round turns about three shared edges.
    reversed_ = min(m, (bad_edges + 2) // 3) if bad_edges else 0
    if bad_edges and reversed_ <= 0.01 * m:
        reversed_ = int(0.01 * m) + 1  # any same-way edge is real: never call it consistent
    return Winding(m, reversed_, "edges")


def outward_faces(pos: np.ndarray, faces: np.ndarray, wound: Winding) -> np.ndarray:
    """``faces`` with each triangle's corners in the order that faces outward, for
    computing normals: all reversed for an inside-out model, each turned away from the
    model's centre for mixed winding (right for the course's convex shapes)."""
    if wound.consistent:
        return faces
    if wound.inside_out:
        return faces[:, ::-1]
    p = np.asarray(pos, dtype=np.float64)
    centre = (p.min(axis=0) + p.max(axis=0)) / 2 if len(p) else np.zeros(3)
    fn = _face_normals(p, faces)
    inward = np.einsum("ij,ij->i", fn, p[faces].mean(axis=1) - centre) < 0
    out = faces.copy()
    out[inward] = out[inward][:, ::-1]
    return out


def double_sided(faces: np.ndarray) -> np.ndarray:
    """Each triangle twice, the second time with its corners reversed."""
    return np.concatenate([faces, faces[:, ::-1]])


def crease_normals(pos: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """One unit normal per corner, (M, 3, 3) float64: the area-weighted sum of the normals
    of the faces at that corner's position that meet its face at under CREASE_DEGREES (for
    a corner of a face of no area: of all the faces there)."""
    p = np.asarray(pos, dtype=np.float64)
    fn = _face_normals(p, faces)
    with np.errstate(all="ignore"):
        length = np.linalg.norm(fn, axis=1, keepdims=True)
        unit = np.where(length > 0, fn / np.where(length > 0, length, 1.0), 0.0)
    corner_pos = weld(p)[faces.reshape(-1)]
    corner_face = np.repeat(np.arange(len(faces)), 3)
    order = np.argsort(corner_pos, kind="stable")
    _, start, size = np.unique(corner_pos[order], return_index=True, return_counts=True)
    smooth = np.zeros((int(corner_pos.max()) + 1, 3))
    np.add.at(smooth, corner_pos, np.repeat(fn, 3, axis=0))
    if int((size.astype(np.int64) ** 2).sum()) > _MAX_PAIRS:
        out = smooth[corner_pos]
    else:
        group = np.repeat(np.arange(len(size)), size)      # the group of each sorted corner
        rep = size[group]
        i = np.repeat(np.arange(len(order)), rep)          # sorted corner
        offset = np.arange(len(i)) - np.repeat(np.cumsum(rep) - rep, rep)
        j = np.repeat(start[group], rep) + offset                # its partner
        fi, fj = corner_face[order[i]], corner_face[order[j]]
        close = np.einsum("ij,ij->i", unit[fi], unit[fj]) >= np.cos(np.radians(CREASE_DEGREES))
        w = fn[fj] * close[:, None]
        out = np.zeros((len(order), 3))
        for k in range(3):
            out[order, k] = np.bincount(i, weights=w[:, k], minlength=len(order))
    # A corner of a triangle of no area (a pole's sliver) has no face of its own to lean
    # on: it takes the smooth normal of its position.
    flat = (np.abs(out) < 1e-300).all(axis=1)
    out[flat] = smooth[corner_pos[flat]]
    with np.errstate(all="ignore"):
        length = np.linalg.norm(out, axis=1, keepdims=True)
        out = np.where(length > 0, out / np.where(length > 0, length, 1.0), 0.0)
    out[~np.isfinite(out).all(axis=1)] = 0.0
    return out.reshape(-1, 3, 3)


__all__ = ["CREASE_DEGREES", "Winding", "crease_normals", "double_sided", "outward_faces",
           "unique_rows", "weld", "winding"]
