"""Geometry, file-format and reader tests for the mesh generator (pure CPU, no Vulkan)."""

from __future__ import annotations

import math
import os
import random
from pathlib import Path

import numpy as np
import pytest

import generator as g
from generator import Mesh, ModelError, UsageError

pytestmark = pytest.mark.cpu

TEAPOT = Path(__file__).resolve().parents[2] / "scenes" / "models" / "teapot.patch"

# --- helpers ---------------------------------------------------------------------------------


def merged_indices(mesh: Mesh, decimals: int = 5) -> np.ndarray:
    """Triangles (M, 3) int64 re-indexed so vertices at equal (rounded) positions are one."""
    scale = float(np.abs(mesh.positions).max()) or 1.0
    key = np.round(mesh.positions.astype(np.float64) / scale, decimals)
    key[key == 0.0] = 0.0  # fold -0.0 into 0.0 so both round to one key
    _, inverse = np.unique(key, axis=0, return_inverse=True)
    return inverse.reshape(-1)[mesh.indices.astype(np.int64)]


def assert_watertight(mesh: Mesh) -> None:
    """Every edge of the position-merged mesh is shared by exactly two triangles, which use it
    in opposite directions (a closed, consistently oriented surface)."""
    tris = merged_indices(mesh)
    a, b, c = tris.T
    degenerate = (a == b) | (b == c) | (a == c)
    assert not degenerate.any(), f"{int(degenerate.sum())} degenerate triangles"
    directed = np.concatenate([tris[:, [0, 1]], tris[:, [1, 2]], tris[:, [2, 0]]])
    uniq, counts = np.unique(directed, axis=0, return_counts=True)
    assert (counts == 1).all(), "a directed edge is used twice (inconsistent winding)"
    forward = {tuple(e) for e in uniq.tolist()}
    missing = [e for e in forward if (e[1], e[0]) not in forward]
    assert not missing, f"{len(missing)} boundary edges, e.g. {missing[:3]}"


def signed_volume(mesh: Mesh) -> float:
    """Signed volume enclosed by the triangles (positive when wound outward)."""
    p = mesh.positions.astype(np.float64)[mesh.indices.astype(np.int64)]
    return float(np.einsum("ij,ij->i", p[:, 0], np.cross(p[:, 1], p[:, 2])).sum() / 6.0)


def face_normals(mesh: Mesh) -> np.ndarray:
    """(M, 3) float64 un-normalised face normals from the winding (CCW -> front)."""
    p = mesh.positions.astype(np.float64)[mesh.indices.astype(np.int64)]
    return np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])


def winding_agreement(mesh: Mesh) -> np.ndarray:
    """dot(face normal, mean vertex normal) per non-degenerate triangle."""
    fn = face_normals(mesh)
    keep = np.linalg.norm(fn, axis=1) > 1e-12
    vn = mesh.normals.astype(np.float64)[mesh.indices.astype(np.int64)].mean(axis=1)
    return np.einsum("ij,ij->i", fn, vn)[keep]


def winding_numbers(mesh: Mesh, points: np.ndarray) -> np.ndarray:
    """Generalised winding number of ``points`` (K, 3) w.r.t. the triangles (solid angles)."""
    tri = mesh.positions.astype(np.float64)[mesh.indices.astype(np.int64)]
    out = np.empty(len(points))
    for start in range(0, len(points), 64):
        q = points[start : start + 64, None, None, :]
        a, b, c = (tri[None, :, k, :] - q[:, :, 0, :] for k in range(3))
        la, lb, lc = (np.linalg.norm(x, axis=2) for x in (a, b, c))
        num = np.einsum("qtk,qtk->qt", a, np.cross(b, c))
        den = (
            la * lb * lc
            + np.einsum("qtk,qtk->qt", a, b) * lc
            + np.einsum("qtk,qtk->qt", a, c) * lb
            + np.einsum("qtk,qtk->qt", b, c) * la
        )
        out[start : start + 64] = (2.0 * np.arctan2(num, den)).sum(axis=1) / (4.0 * np.pi)
    return out


def parse_obj(path: str) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Minimal OBJ reader for v/vn/vt/f a/a/a files: (positions, normals, uvs, 0-based faces)."""
    v, vn, vt, f = [], [], [], []
    with open(path) as fh:
        for line in fh:
            w = line.split()
            if not w or w[0].startswith("#"):
                continue
            if w[0] == "v":
                v.append([float(x) for x in w[1:4]])
            elif w[0] == "vn":
                vn.append([float(x) for x in w[1:4]])
            elif w[0] == "vt":
                vt.append([float(x) for x in w[1:3]])
            elif w[0] == "f":
                corners = [c.split("/") for c in w[1:]]
                assert len(corners) == 3 and all(len(c) == 3 and len(set(c)) == 1 for c in corners)
                f.append([int(c[0]) - 1 for c in corners])
            else:
                raise AssertionError(f"unexpected OBJ line {line!r}")
    return np.array(v), np.array(vn), np.array(vt), np.array(f, dtype=np.int64)


def assert_mesh_sane(mesh: Mesh) -> None:
    """dtypes/shapes, finite unit normals, texture in [0, 1], indices in range, all used."""
    n = mesh.vertex_count
    assert mesh.positions.dtype == np.float32 and mesh.positions.shape == (n, 3)
    assert mesh.normals.dtype == np.float32 and mesh.normals.shape == (n, 3)
    assert mesh.uvs.dtype == np.float32 and mesh.uvs.shape == (n, 2)
    assert mesh.indices.dtype == np.uint32 and mesh.indices.shape == (mesh.triangle_count, 3)
    for a in (mesh.positions, mesh.normals, mesh.uvs):
        # Views into the one interleaved array that is uploaded as it is.
        assert np.shares_memory(a, mesh.interleaved()) and np.isfinite(a).all()
    np.testing.assert_allclose(np.linalg.norm(mesh.normals, axis=1), 1.0, atol=1e-5)
    assert mesh.uvs.min() >= 0.0 and mesh.uvs.max() <= 1.0
    assert int(mesh.indices.max()) < n
    assert np.unique(mesh.indices).size == n, "every vertex is used by some triangle"
    inter = mesh.interleaved()
    assert inter.shape == (n, 8) and inter.dtype == np.float32 and inter.flags.c_contiguous
    np.testing.assert_array_equal(inter[:, 3:6], mesh.normals)


# --- counts ----------------------------------------------------------------------------------

COUNT_CASES = [
    # (builder, args, vertices, triangles)
    *[(g.plane, (2.0, d), (d + 1) ** 2, 2 * d * d) for d in (1, 3, 10)],
    *[(g.box, (2.0, d), 6 * (d + 1) ** 2, 12 * d * d) for d in (1, 3, 7)],
    *[
        (g.sphere, (1.5, n, m), (m - 1) * (n + 1) + 2 * n, 2 * n * (m - 1))
        for n, m in ((3, 2), (10, 10), (32, 16), (7, 3))
    ],
    *[
        (g.cone, (1.0, 2.0, n, m), m * (n + 1) + n + n + 1, 2 * n * m)
        for n, m in ((3, 1), (4, 3), (16, 8), (30, 1))
    ],
    *[
        (g.cylinder, (1.0, 2.0, n, m), (m + 1) * (n + 1) + 2 * (n + 1), 2 * n * m + 2 * n)
        for n, m in ((3, 1), (8, 2), (24, 5))
    ],
    *[
        (g.torus, (2.0, 0.5, n, m), (m + 1) * (n + 1), 2 * n * m)
        for n, m in ((3, 3), (8, 6), (40, 20))
    ],
    *[(g.ring, (1.0, 2.0, n), 4 * (n + 1), 4 * n) for n in (3, 16, 100)],
]


@pytest.mark.parametrize(("build", "args", "nv", "nt"), COUNT_CASES)
def test_counts_and_attributes(build, args, nv: int, nt: int) -> None:
    mesh = build(*args)
    assert (mesh.vertex_count, mesh.triangle_count) == (nv, nt)
    assert_mesh_sane(mesh)
    # Vertex normals agree with the winding on every triangle.
    assert (winding_agreement(mesh) > 0).all()


# --- closed shapes: watertight, outward, right volume -----------------------------------------


def _prism_area(r: float, n: int) -> float:
    """Area of the regular n-gon inscribed in a circle of radius r."""
    return 0.5 * n * r * r * math.sin(2 * math.pi / n)


CLOSED_CASES = [
    *[(g.box, (L, d), L**3, 1e-5) for L, d in ((2.0, 1), (1.5, 4), (3.0, 9))],
    *[
        (g.cylinder, (r, h, n, m), _prism_area(r, n) * h, 1e-5)
        for r, h, n, m in ((1.0, 2.0, 3, 1), (0.5, 3.0, 12, 4), (2.0, 1.0, 40, 2))
    ],
    *[
        (g.cone, (r, h, n, m), _prism_area(r, n) * h / 3, 1e-5)
        for r, h, n, m in ((1.0, 2.0, 4, 3), (1.0, 2.0, 3, 1), (2.0, 0.5, 32, 7))
    ],
    # Sphere and torus polyhedra approach the smooth volume as O(1/n^2).
    (g.sphere, (1.0, 64, 32), 4 / 3 * math.pi, 0.01),
    (g.sphere, (2.5, 100, 60), 4 / 3 * math.pi * 2.5**3, 0.004),
    (g.torus, (2.0, 0.5, 64, 32), 2 * math.pi**2 * 2.0 * 0.25, 0.01),
    (g.torus, (1.0, 0.3, 100, 50), 2 * math.pi**2 * 1.0 * 0.09, 0.004),
]


@pytest.mark.parametrize(("build", "args", "volume", "rtol"), CLOSED_CASES)
def test_closed_shapes_watertight_and_outward(build, args, volume: float, rtol: float) -> None:
    mesh = build(*args)
    assert_watertight(mesh)
    assert signed_volume(mesh) == pytest.approx(volume, rel=rtol)


@pytest.mark.parametrize(
    ("build", "args"),
    [(g.sphere, (1.0, 3, 2)), (g.sphere, (1.0, 10, 10)), (g.sphere, (1.0, 7, 3)),
     (g.torus, (2.0, 1.0, 3, 3)), (g.torus, (3.0, 1.0, 12, 5))],
)  # fmt: skip
def test_coarse_round_shapes_watertight(build, args) -> None:
    mesh = build(*args)
    assert_watertight(mesh)
    assert signed_volume(mesh) > 0
    # Inscribed in the smooth surface, so never larger than it.
    if build is g.sphere:
        assert signed_volume(mesh) < 4 / 3 * math.pi * args[0] ** 3


# --- conventions -----------------------------------------------------------------------------


def test_plane_layout_and_texture() -> None:
    m = g.plane(4.0, 2)
    np.testing.assert_array_equal(m.normals, np.tile([0, 1, 0], (9, 1)))
    assert np.allclose(m.positions[:, 1], 0)
    # (0, 0) at (-size/2, 0, size/2); s grows with +X, t with -Z.
    np.testing.assert_allclose(m.positions[0], [-2, 0, 2])
    np.testing.assert_allclose(m.uvs[0], [0, 0])
    np.testing.assert_allclose(m.uvs[:, 0], (m.positions[:, 0] + 2) / 4, atol=1e-6)
    np.testing.assert_allclose(m.uvs[:, 1], (2 - m.positions[:, 2]) / 4, atol=1e-6)
    assert (face_normals(m)[:, 1] > 0).all()


def test_box_faces() -> None:
    m = g.box(2.0, 3)
    per_face = 16
    normals = m.normals.reshape(6, per_face, 3)
    assert (normals == normals[:, :1]).all()
    expected = {(0, 1, 0), (0, -1, 0), (0, 0, 1), (0, 0, -1), (1, 0, 0), (-1, 0, 0)}
    assert {tuple(int(x) for x in n[0]) for n in normals} == expected
    pos = m.positions.reshape(6, per_face, 3)
    for f in range(6):
        n = normals[f, 0]
        np.testing.assert_allclose(pos[f] @ n, 1.0)  # every face vertex on its face plane
        uv = m.uvs.reshape(6, per_face, 2)[f]
        assert uv.min() == 0 and uv.max() == 1
    assert np.abs(m.positions).max() == pytest.approx(1.0)


def test_sphere_conventions() -> None:
    n, m, r = 8, 4, 2.0
    mesh = g.sphere(r, n, m)
    np.testing.assert_allclose(mesh.normals * r, mesh.positions, atol=1e-6)
    # Bottom poles first, s at the slice centres, t = 0; top poles last with t = 1.
    np.testing.assert_allclose(mesh.positions[:n], np.tile([0, -r, 0], (n, 1)), atol=1e-6)
    np.testing.assert_allclose(mesh.uvs[:n, 0], (np.arange(n) + 0.5) / n)
    assert (mesh.uvs[:n, 1] == 0).all() and (mesh.uvs[-n:, 1] == 1).all()
    np.testing.assert_allclose(mesh.positions[-n:], np.tile([0, r, 0], (n, 1)), atol=1e-6)
    # t grows from south to north, so with y.
    body = slice(n, n + (m - 1) * (n + 1))
    np.testing.assert_allclose(mesh.uvs[body, 1], np.repeat(np.arange(1, m) / m, n + 1), atol=1e-6)
    # Course angle convention: slice 0 on +Z, x = r sin(a), so slice 1 has x > 0.
    equator = mesh.positions[n + (m // 2 - 1) * (n + 1) : n + (m // 2) * (n + 1)]
    np.testing.assert_allclose(equator[0], [0, 0, r], atol=1e-6)
    np.testing.assert_allclose(equator[1], [r * math.sin(2 * math.pi / n), 0,
                                            r * math.cos(2 * math.pi / n)], atol=1e-6)  # fmt: skip
    np.testing.assert_array_equal(equator[0], equator[-1])  # seam duplicated exactly
    # One fan triangle per slice at each pole.
    uses_pole = np.isin(mesh.indices, np.r_[0:n, mesh.vertex_count - n : mesh.vertex_count])
    assert int(uses_pole.any(axis=1).sum()) == 2 * n


def test_cone_conventions() -> None:
    r, h, n, m = 1.0, 2.0, 6, 3
    mesh = g.cone(r, h, n, m)
    pos, nrm = mesh.positions, mesh.normals
    assert pos[:, 1].min() == 0 and pos[:, 1].max() == pytest.approx(h)
    base = np.isclose(nrm[:, 1], -1.0)
    assert base.sum() == n + 1 and np.allclose(pos[base, 1], 0)
    side = ~base
    # Side normal is perpendicular to the slant and tilted up by atan(r/h).
    horiz = np.linalg.norm(nrm[side][:, [0, 2]], axis=1)
    np.testing.assert_allclose(np.arctan2(nrm[side, 1], horiz), math.atan(r / h), atol=1e-6)
    apex = np.isclose(pos[:, 1], h)
    assert apex.sum() == n
    np.testing.assert_allclose(np.sort(mesh.uvs[apex, 0]), (np.arange(n) + 0.5) / n)
    # Base fan: slices triangles around one centre vertex, facing down.
    base_tris = base[mesh.indices].all(axis=1)
    assert base_tris.sum() == n and (face_normals(mesh)[base_tris][:, 1] < 0).all()
    # Side texture: t = i/stacks along the side.
    np.testing.assert_allclose(mesh.uvs[side & ~apex, 1], pos[side & ~apex, 1] / h, atol=1e-6)


def test_cylinder_and_torus_and_ring_conventions() -> None:
    c = g.cylinder(1.0, 3.0, 8, 2)
    assert c.positions[:, 1].min() == 0 and c.positions[:, 1].max() == pytest.approx(3)
    assert np.isclose(c.normals[:, 1], 1).sum() == 9 and np.isclose(c.normals[:, 1], -1).sum() == 9

    t = g.torus(2.0, 0.5, 12, 8)
    ring_dist = np.hypot(t.positions[:, 0], t.positions[:, 2])
    np.testing.assert_allclose(np.hypot(ring_dist - 2.0, t.positions[:, 1]), 0.5, atol=1e-6)

    r = g.ring(1.0, 2.0, 16)
    assert np.allclose(r.positions[:, 1], 0)
    radial = np.hypot(r.positions[:, 0], r.positions[:, 2])
    np.testing.assert_allclose(r.uvs[:, 0], radial - 1.0, atol=1e-6)  # s: inner 0 -> outer 1
    up = r.normals[:, 1] > 0
    assert up.sum() == down_count(r) == 2 * 17
    fn = face_normals(r)
    top_tris = up[r.indices].all(axis=1)
    assert (fn[top_tris][:, 1] > 0).all() and (fn[~top_tris][:, 1] < 0).all()
    assert top_tris.sum() == 32


def down_count(mesh: Mesh) -> int:
    return int((mesh.normals[:, 1] < 0).sum())


@pytest.mark.parametrize(
    ("build", "args", "message"),
    [
        (g.plane, (0, 3), "LENGTH"),
        (g.plane, (1, 0), "DIVISIONS"),
        (g.box, (-1, 3), "LENGTH"),
        (g.sphere, (1, 2, 5), "SLICES"),
        (g.sphere, (1, 5, 1), "STACKS"),
        (g.sphere, (float("nan"), 5, 5), "RADIUS"),
        (g.cone, (1, 0, 5, 5), "HEIGHT"),
        (g.cone, (1, 1, 5, 0), "STACKS"),
        (g.cylinder, (1, 1, 5, 2.5), "STACKS"),
        (g.torus, (1, 2, 5, 5), "MINOR_RADIUS"),
        (g.ring, (2, 1, 8), "INNER_RADIUS"),
        (g.sphere, (1, 10_000, 10_000), "vertices"),
    ],
)
def test_primitive_argument_errors(build, args, message: str) -> None:
    with pytest.raises(UsageError, match=message):
        build(*args)


# --- Bezier patches ----------------------------------------------------------------------------


@pytest.mark.parametrize("tess", [1, 3, 10])
def test_teapot_counts_and_normals(tess: int) -> None:
    mesh = g.patch(TEAPOT, tess)
    assert mesh.vertex_count == 32 * (tess + 1) ** 2
    assert mesh.triangle_count == 32 * 2 * tess * tess
    assert np.isfinite(mesh.normals).all()
    np.testing.assert_allclose(np.linalg.norm(mesh.normals, axis=1), 1.0, atol=1e-5)
    # Texture (1-u, 1-v) on each patch grid.
    grid = mesh.uvs.reshape(32, tess + 1, tess + 1, 2)
    np.testing.assert_allclose(grid[:, 0, 0], 1.0)
    np.testing.assert_allclose(grid[:, -1, -1], 0.0)
    # Winding agrees with the normals on (almost) every non-degenerate triangle; at T = 1
    # the flat rim's quads are too coarse for the smooth normals to say anything.
    if tess >= 3:
        assert (winding_agreement(mesh) > 0).mean() > 0.99


@pytest.mark.parametrize("tess", [3, 6])
def test_teapot_normals_point_outward(tess: int) -> None:
    """The teapot is not closed (patches overlap at the lid, the spout is open), so use the
    generalised winding number: stepping along the normal must leave the solid (the
    winding number drops) at nearly every vertex."""
    mesh = g.patch(TEAPOT, tess)
    p = mesh.positions.astype(np.float64)
    n = mesh.normals.astype(np.float64)
    eps = 0.02
    w_out = winding_numbers(mesh, p + eps * n)
    w_in = winding_numbers(mesh, p - eps * n)
    assert (w_in > w_out).mean() > 0.95
    assert w_out.mean() < 0.25 and w_in.mean() > 0.75
    assert signed_volume(mesh) > 0


def test_teapot_degenerate_points_have_right_normals() -> None:
    # The lid knob top and the bottom centre are patch edges collapsed to a point on the
    # axis (z is up in the course's teapot): normals there must be finite and along the axis.
    mesh = g.patch(TEAPOT, 8)
    on_axis = np.hypot(mesh.positions[:, 0], mesh.positions[:, 1]) < 1e-6
    assert on_axis.sum() > 0
    top = on_axis & (mesh.positions[:, 2] > 3.0)
    bottom = on_axis & (mesh.positions[:, 2] < 0.01)
    assert top.any() and bottom.any()
    assert (mesh.normals[top, 2] > 0.99).all()
    assert (mesh.normals[bottom, 2] < -0.99).all()


def test_patch_accepts_parsed_control_points() -> None:
    control = g.read_patch_file(TEAPOT)
    assert control.shape == (32, 4, 4, 3) and control.dtype == np.float64
    a = g.bezier_patches(control, 4)
    b = g.patch(control, 4)
    np.testing.assert_array_equal(a.positions, b.positions)


def test_flat_patch_exact() -> None:
    # A bilinear-like flat patch over [0,3]x[0,3] in z = 0: positions interpolate linearly,
    # the normal is the cross of dp/dv and dp/du.
    grid = np.stack(np.meshgrid(np.arange(4.0), np.arange(4.0), indexing="ij"), axis=-1)
    control = np.concatenate([grid, np.zeros((4, 4, 1))], axis=-1)[None]
    mesh = g.bezier_patches(control, 3)
    np.testing.assert_allclose(mesh.positions[:, :2], grid.reshape(-1, 2), atol=1e-6)
    np.testing.assert_allclose(mesh.normals, np.tile([0, 0, -1], (16, 1)), atol=1e-6)
    assert (face_normals(mesh)[:, 2] < 0).all()


def test_fully_degenerate_patch_stays_finite() -> None:
    control = np.ones((1, 4, 4, 3))
    mesh = g.bezier_patches(control, 2)
    assert np.isfinite(mesh.normals).all()
    np.testing.assert_allclose(np.linalg.norm(mesh.normals, axis=1), 1.0)


BAD_PATCHES = [
    ("", "number of patches"),
    ("x\n", "number of patches"),
    ("1\n0, 1, 2\n", "16 control point indices"),
    ("1\n" + ", ".join(["a"] * 16) + "\n", "integers"),
    ("1\n" + ", ".join(["0"] * 16) + "\n", "end of file"),
    ("1\n" + ", ".join(["0"] * 16) + "\n1\n1, 2\n", "3 coordinates"),
    ("1\n" + ", ".join(["0"] * 16) + "\n1\n1, x, 2\n", "numbers"),
    ("1\n" + ", ".join(["0"] * 15 + ["5"]) + "\n1\n1, 2, 3\n", "out of range"),
    # One point more than declared is read as the students' readers read it (issue 30,
    # tests/scene/test_student_habits.py); two more are still an error.
    ("1\n" + ", ".join(["0"] * 16) + "\n1\n1, 2, 3\n4, 5, 6\n7, 8, 9\n", "unexpected data"),
    ("1\n" + ", ".join(["0"] * 16) + "\n1\nnan, 2, 3\n", "finite"),
    ("1\n" + ", ".join(["0"] * 16) + "\n1\n1e39, 2, 3\n", "float32 range"),
    ("1\n" + ", ".join(["0"] * 15 + ["9" * 40]) + "\n1\n1, 2, 3\n", "index 9999"),
    ("1\n" + ", ".join(["0"] * 15 + ["9" * 5000]) + "\n1\n1, 2, 3\n", "5,000 characters"),
    ("10000000000000\n" + ", ".join(["0"] * 16) + "\n1\n1, 2, 3\n", "file has only 3 more"),
    ("1\n" + ", ".join(["0"] * 16) + "\n" + "7" * 30 + "\n1, 2, 3\n", "only 1 more"),
    # A first line that is no count: no patch file, and its text is never quoted (issue 32
    # section 3: a password file named as a patch must not be printed).
    ("x" * 1_000_000 + "\n", r"bad.patch:1: not a patch file \(its first line is not the "
     r"number of patches\)$"),
    ("root:x:0:0:secret\n", r"not a patch file \(its first line is not the number of "
     r"patches\)$"),
]


@pytest.mark.parametrize(("text", "message"), BAD_PATCHES)
def test_malformed_patch_file(tmp_path: Path, text: str, message: str) -> None:
    path = tmp_path / "bad.patch"
    path.write_text(text)
    with pytest.raises(ModelError, match=message) as info:
        g.read_patch_file(path)
    text_msg = str(info.value)
    assert text_msg.startswith(f"{path}:") and "\n" not in text_msg
    assert len(text_msg) < len(str(path)) + 300, "long lines are quoted cut short"
    assert text_msg[len(str(path)) + 1 :].split(":")[0].isdigit()  # file:line: ...


def test_missing_patch_file(tmp_path: Path) -> None:
    with pytest.raises(ModelError, match="cannot read"):
        g.read_patch_file(tmp_path / "nope.patch")


# --- PLY writer / reader ------------------------------------------------------------------------

EXPECTED_HEADER = [
    "ply",
    "format {fmt} 1.0",
    "comment generator test",
    "element vertex {n}",
    *[f"property float {p}" for p in ("x", "y", "z", "nx", "ny", "nz", "s", "t")],
    "element face {m}",
    "property list uchar uint vertex_indices",
    "end_header",
]


@pytest.mark.parametrize("ascii_", [False, True])
@pytest.mark.parametrize(
    "mesh",
    [g.sphere(1.0, 12, 7), g.patch(TEAPOT, 2), g.box(1.0, 2)],
    ids=["sphere", "teapot", "box"],
)
def test_ply_round_trip_and_header(tmp_path: Path, mesh: Mesh, ascii_: bool) -> None:
    path = tmp_path / "m.3d"
    g.write_ply(path, mesh, comment="generator test", ascii=ascii_)
    data = path.read_bytes()
    head = data[: data.index(b"end_header\n") + len(b"end_header\n")].decode("ascii")
    fmt = "ascii" if ascii_ else "binary_little_endian"
    expected = [
        ln.format(fmt=fmt, n=mesh.vertex_count, m=mesh.triangle_count) for ln in EXPECTED_HEADER
    ]
    assert head.split("\n")[:-1] == expected
    if not ascii_:
        assert len(data) == len(head) + 32 * mesh.vertex_count + 13 * mesh.triangle_count
    back = g.read_model(path)
    np.testing.assert_array_equal(back.indices, mesh.indices)
    for a, b in ((back.positions, mesh.positions), (back.normals, mesh.normals),
                 (back.uvs, mesh.uvs)):  # fmt: skip
        if ascii_:
            np.testing.assert_allclose(a, b, atol=1e-6)
        else:
            np.testing.assert_array_equal(a, b)


def test_write_model_dispatch_and_obj(tmp_path: Path) -> None:
    mesh = g.cone(1.0, 2.0, 8, 2)
    g.write_model(tmp_path / "c.ply", mesh)
    assert g.read_model(tmp_path / "c.ply").vertex_count == mesh.vertex_count
    g.write_model(tmp_path / "c.obj", mesh, comment="generator cone")
    v, vn, vt, f = parse_obj(str(tmp_path / "c.obj"))
    np.testing.assert_allclose(v, mesh.positions, atol=1e-6)
    np.testing.assert_allclose(vn, mesh.normals, atol=1e-6)
    np.testing.assert_allclose(vt, mesh.uvs, atol=1e-6)
    np.testing.assert_array_equal(f, mesh.indices)
    with pytest.raises(UsageError, match="OUT"):
        g.write_model(tmp_path / "c.stl", mesh)
    assert sorted(os.listdir(tmp_path)) == ["c.obj", "c.ply"]


def test_write_is_atomic(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    path = tmp_path / "m.3d"
    g.write_ply(path, g.plane(1.0, 1))
    before = path.read_bytes()

    def boom(self: Mesh) -> np.ndarray:
        raise RuntimeError("disk on fire")

    monkeypatch.setattr(Mesh, "interleaved", boom)
    with pytest.raises(RuntimeError):
        g.write_ply(path, g.plane(1.0, 5))
    assert path.read_bytes() == before
    assert os.listdir(tmp_path) == ["m.3d"]  # no temporary file left behind


def test_mesh_validates_shapes() -> None:
    with pytest.raises(ValueError, match="positions"):
        Mesh(np.zeros((3, 2)), np.zeros((3, 3)), np.zeros((3, 2)), np.zeros((1, 3)))
    with pytest.raises(ValueError, match="same length"):
        Mesh(np.zeros((3, 3)), np.zeros((2, 3)), np.zeros((3, 2)), np.zeros((1, 3)))


# --- reader errors ------------------------------------------------------------------------------


def _good_binary(tmp_path: Path) -> tuple[Path, bytes, int]:
    path = tmp_path / "good.3d"
    g.write_ply(path, g.plane(1.0, 1), comment="generator plane 1 1 good.3d")
    data = path.read_bytes()
    return path, data, data.index(b"end_header\n") + len(b"end_header\n")


def _expect_error(path: Path, message: str) -> None:
    with pytest.raises(ModelError, match=message) as info:
        g.read_model(path)
    text = str(info.value)
    assert text.startswith(f"{path}: ") and "\n" not in text


def test_reader_missing_file(tmp_path: Path) -> None:
    _expect_error(tmp_path / "missing.3d", "cannot read")


def test_reader_truncated_binary(tmp_path: Path) -> None:
    path, data, body = _good_binary(tmp_path)
    for cut in (body + 10, len(data) - 5, body):
        path.write_bytes(data[:cut])
        _expect_error(path, "truncated")


def test_reader_trailing_bytes(tmp_path: Path) -> None:
    path, data, _ = _good_binary(tmp_path)
    path.write_bytes(data + b"\0\0")
    _expect_error(path, "unexpected bytes")


def _garbage(seed: int) -> bytes:
    """64 seeded random bytes that do not spell the PLY magic."""
    return random.Random(seed).randbytes(64).replace(b"ply", b"xxx")


def test_reader_garbage_is_always_one_clear_line(tmp_path: Path) -> None:
    # 400 seeded 64-byte files: each is refused with one line naming the file, whatever
    # layout its first bytes suggest (most: not this format; some: XML or a text layout).
    path = tmp_path / "x.3d"
    kinds = set()
    for seed in range(400):
        path.write_bytes(_garbage(seed))
        with pytest.raises(ModelError) as info:
            g.read_model(path)
        text = str(info.value)
        assert text.startswith(f"{path}: ") and "\n" not in text, (seed, text)
        kinds.add("bad magic" in text)
    assert kinds == {True, False}   # both kinds of refusal occur among these seeds


def test_reader_bad_magic_and_garbage(tmp_path: Path) -> None:
    path = tmp_path / "x.3d"
    path.write_bytes(b"PLY\nformat ascii 1.0\nend_header\n")
    _expect_error(path, "bad magic")
    # Seeded, not os.urandom: about 1 random file in 200 begins with "<" or reads as a
    # text layout, and rightly gets another clear error (the sweep below): a matrix lane
    # failed on it once.
    path.write_bytes(_garbage(0))
    _expect_error(path, "bad magic")
    path.write_bytes(b"ply\nformat ascii 1.0\nelement vertex 3\nbanana\nend_header\n")
    _expect_error(path, "unexpected 'banana'")
    path.write_bytes(b"ply\nformat ascii 2.0\nend_header\n")
    _expect_error(path, "bad format")
    path.write_bytes(b"ply\nformat ascii 1.0\nelement vertex x\nend_header\n")
    _expect_error(path, "bad element")
    path.write_bytes(b"ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\n")
    _expect_error(path, "end_header")
    path.write_bytes(b"ply\nformat ascii 1.0\nelement vertex 0\nproperty float x\n"
                     b"property float y\nproperty float z\nend_header\n")  # fmt: skip
    _expect_error(path, "'vertex' then 'face'")


def test_reader_index_out_of_range(tmp_path: Path) -> None:
    path, data, body = _good_binary(tmp_path)
    raw = bytearray(data)
    face0 = body + 4 * 32
    raw[face0 + 1 : face0 + 5] = (99).to_bytes(4, "little")
    path.write_bytes(bytes(raw))
    _expect_error(path, "face 0 refers to vertex 99, out of range")


def test_reader_nan(tmp_path: Path) -> None:
    path, data, body = _good_binary(tmp_path)
    raw = bytearray(data)
    raw[body + 32 + 4 : body + 32 + 8] = np.float32("nan").tobytes()
    path.write_bytes(bytes(raw))
    _expect_error(path, "vertex 1 has a non-finite position")


def test_reader_non_triangle(tmp_path: Path) -> None:
    path, data, body = _good_binary(tmp_path)
    raw = bytearray(data)
    raw[body + 4 * 32] = 4
    path.write_bytes(bytes(raw))
    _expect_error(path, "face 0 has 4 vertices")


def test_reader_ascii_errors(tmp_path: Path) -> None:
    path = tmp_path / "a.3d"
    g.write_ply(path, g.plane(1.0, 1), ascii=True)
    text = path.read_text()
    head, body = text.split("end_header\n")
    lines = body.splitlines()   # 4 vertex lines, then the faces
    for data, message in (
        ([*lines[:4], "4 0 1 2 3", *lines[5:]], "face 0 has 4 vertices"),
        (["1 2 x 0 1 0 0 0", *lines[1:]], "vertex 0"),
        (lines[:3], "truncated"),
        ([*lines[:4], "3 0 1 7", *lines[5:]], "out of range"),
        (["nan 0 0 0 1 0 0 0", *lines[1:]], "non-finite"),
    ):
        path.write_text(head + "end_header\n" + "\n".join(data) + "\n")
        _expect_error(path, message)


def test_reader_accepts_foreign_layouts(tmp_path: Path) -> None:
    # Positions only, double precision, int indices, big endian: what other tools write.
    path = tmp_path / "f.ply"
    pts = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], dtype=">f8")
    face = np.array([(3, [0, 1, 2])], dtype=[("n", "u1"), ("i", ">i4", (3,))])
    path.write_bytes(
        b"ply\nformat binary_big_endian 1.0\nelement vertex 3\nproperty double x\n"
        b"property double y\nproperty double z\nelement face 1\n"
        b"property list uchar int vertex_indices\nend_header\n" + pts.tobytes() + face.tobytes()
    )
    mesh = g.read_model(path)
    np.testing.assert_array_equal(mesh.positions, pts.astype(np.float32))
    np.testing.assert_array_equal(mesh.indices, [[0, 1, 2]])
    # Normals the file lacks are computed (the triangle faces +Z); texture coordinates
    # it lacks are zero, and the mesh says so.
    np.testing.assert_allclose(mesh.normals, [[0, 0, 1]] * 3)
    assert (mesh.uvs == 0).all() and not mesh.has_uvs


@pytest.mark.parametrize("count, radius", [(1, 1.0), (7, 10.0), (500, 1400.0)])
def test_stars(count: int, radius: float) -> None:
    from generator import stars

    mesh = stars(count, radius)
    assert mesh.vertex_count == 3 * count and mesh.triangle_count == count
    assert_mesh_sane(mesh)
    # Every star sits on the sky sphere, a hair across.
    p = mesh.positions.astype(np.float64)
    d = np.linalg.norm(p, axis=1)
    assert np.all(np.abs(d - radius) <= radius * 0.003)
    # One triangle a star, facing the centre: counter-clockwise seen from there, normals
    # pointing at it.
    tri = p[mesh.indices]
    centre = tri.mean(axis=1)
    face = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    assert np.all(np.einsum("ij,ij->i", face, centre) < 0)
    np.testing.assert_allclose(mesh.normals.reshape(count, 3, 3),
                               np.repeat(-centre / np.linalg.norm(centre, axis=1,
                                                                  keepdims=True), 3,
                                         axis=0).reshape(count, 3, 3), atol=1e-5)
    # Brightness (s) and temperature (t) are the same on all corners of a star.
    uv = mesh.uvs.reshape(count, 3, 2)
    assert np.all(uv == uv[:, :1])
    assert uv[:, 0, 0].min() >= 0.12 and uv[:, 0, 0].max() <= 1.0


def test_stars_are_deterministic_and_mostly_faint() -> None:
    from generator import stars

    a, b = stars(2000, 100.0), stars(2000, 100.0)
    assert np.array_equal(a.positions, b.positions)
    bright = a.uvs[::3, 0]
    assert np.mean(bright < 0.5) > 0.6        # most stars are faint
    assert np.any(bright > 0.9)              # a few are bright


# --- extreme values: the float32 range of model files, no numpy warnings ------------------


@pytest.mark.filterwarnings("error")
@pytest.mark.parametrize(
    ("build", "args", "names"),
    [
        (g.plane, (1e39, 2), "LENGTH"),
        (g.box, (math.inf, 2), "LENGTH"),
        (g.sphere, (10**400, 8, 4), "RADIUS"),
        (g.cone, (1.0, 3.5e38, 8, 1), "HEIGHT"),
        (g.cylinder, (3.5e38, 1.0, 8, 1), "RADIUS"),
        (g.torus, (3e38, 2e38, 8, 8), "MAJOR_RADIUS and MINOR_RADIUS too large"),
        (g.ring, (1.0, 1e39, 8), "OUTER_RADIUS"),
        (g.stars, (10, 1e39), "RADIUS"),
        (g.sphere, (1.0, 10**5000, 4), r"about 10\^5000 vertices"),
    ],
)
def test_float32_overflow_is_a_usage_error(build, args, names: str) -> None:
    with pytest.raises(UsageError, match=names) as info:
        build(*args)
    assert "\n" not in str(info.value) and len(str(info.value)) < 300


@pytest.mark.filterwarnings("error")
@pytest.mark.parametrize("scale", [1e-300, 1e-40, 1e37, "largest"])
def test_patch_normals_do_not_depend_on_scale(scale: float | str) -> None:
    control = g.read_patch_file(TEAPOT)
    if scale == "largest":  # the teapot's largest coordinate becomes float32's largest
        scale = 0.9999 * float(np.finfo(np.float32).max) / float(np.abs(control).max())
    reference = g.bezier_patches(control, 6)
    mesh = g.bezier_patches(control * scale, 6)
    assert np.isfinite(mesh.interleaved()).all()
    np.testing.assert_allclose(mesh.normals, reference.normals, atol=1e-6)


@pytest.mark.parametrize("bad", [math.inf, math.nan, 1e39])
def test_patch_control_points_must_fit_float32(bad: float) -> None:
    control = g.read_patch_file(TEAPOT)
    control[3, 1, 2, 0] = bad
    with pytest.raises(UsageError, match="control points must be finite"):
        g.bezier_patches(control, 2)


def test_length_and_count_checks_take_the_command_line_text() -> None:
    from generator._grid import check_count, check_length

    assert check_length("LENGTH", "2.5") == 2.5
    assert check_count("DIVISIONS", "10.0", 1) == 10
    for text in ("10.5", "x", "inf", "0"):
        with pytest.raises(UsageError, match=f"DIVISIONS must be an integer >= 1 \\(got '{text}'"):
            check_count("DIVISIONS", text, 1)
    with pytest.raises(UsageError, match=r"LENGTH must be a positive number below 3\.4028235e"):
        check_length("LENGTH", "3.5e38")
