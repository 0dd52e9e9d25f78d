"""4x4 matrix helpers, OpenGL conventions (column vectors: ``v' = M @ v``, row-major numpy).

Single-matrix builders are used at load time; the batched ones (``*_batch``) at every frame.
Everything is float64: the composition of deep hierarchies stays accurate, and the scene casts
to float32 only when it hands a frame out.
"""

from __future__ import annotations

import math

import numpy as np

IDENTITY = np.eye(4)
IDENTITY.flags.writeable = False


def translate(x: float, y: float, z: float) -> np.ndarray:
    """glTranslate's matrix, (4, 4) float64."""
    m = np.eye(4)
    m[:3, 3] = (x, y, z)
    return m


def scale(x: float, y: float, z: float) -> np.ndarray:
    """glScale's matrix, (4, 4) float64."""
    return np.diag((x, y, z, 1.0))


def rotate(angle_deg: float, axis: np.ndarray) -> np.ndarray:
    """glRotate's matrix: ``angle_deg`` degrees about the unit ``axis`` (3,), right-handed."""
    m = np.eye(4)
    m[:3, :3] = rotation_batch(np.array([math.radians(angle_deg)]), axis[None, :])[0]
    return m


def rotation_batch(angle_rad: np.ndarray, axis: np.ndarray) -> np.ndarray:
    """Rodrigues rotations, (K,) angles in radians about (K, 3) unit axes -> (K, 3, 3)."""
    c = np.cos(angle_rad)
    s = np.sin(angle_rad)
    k = 1.0 - c
    x, y, z = axis[:, 0], axis[:, 1], axis[:, 2]
    xk, yk, zk = x * k, y * k, z * k
    xs, ys, zs = x * s, y * s, z * s
    r = np.empty((angle_rad.shape[0], 3, 3))
    r[:, 0, 0] = x * xk + c
    r[:, 0, 1] = x * yk - zs
    r[:, 0, 2] = x * zk + ys
    r[:, 1, 0] = y * xk + zs
    r[:, 1, 1] = y * yk + c
    r[:, 1, 2] = y * zk - xs
    r[:, 2, 0] = z * xk - ys
    r[:, 2, 1] = z * yk + xs
    r[:, 2, 2] = z * zk + c
    return r


def look_at(eye: np.ndarray, center: np.ndarray, up: np.ndarray) -> np.ndarray:
    """gluLookAt's view matrix, (4, 4) float64; eye and center must differ.

    Where ``up`` is parallel to the view direction any perpendicular serves as up.
    """
    f = center - eye
    f = f / np.linalg.norm(f)
    s = np.cross(f, up)
    ns = np.linalg.norm(s)
    if ns < 1e-12:
        s = np.cross(f, [1.0, 0.0, 0.0] if abs(f[0]) < 0.9 else [0.0, 0.0, 1.0])
        ns = np.linalg.norm(s)
    s = s / ns
    u = np.cross(s, f)
    m = np.eye(4)
    m[0, :3] = s
    m[1, :3] = u
    m[2, :3] = -f
    m[:3, 3] = -m[:3, :3] @ eye
    return m


def normal_matrices(world: np.ndarray) -> np.ndarray:
    """Inverse-transpose of the upper 3x3 of (N, 4, 4) matrices -> (N, 3, 3), same dtype.

    Computed from cofactors (columns b x c, c x a, a x b over det) rather than
    ``np.linalg.inv``, which is an order of magnitude slower on stacks of tiny matrices.
    A singular matrix (a zero scale) has no inverse; its cofactor matrix is returned instead
    (det taken as 1), which is what a shader that renormalises normals needs and never NaN.
    """
    a0, a1, a2 = world[:, 0, 0], world[:, 1, 0], world[:, 2, 0]
    b0, b1, b2 = world[:, 0, 1], world[:, 1, 1], world[:, 2, 1]
    c0, c1, c2 = world[:, 0, 2], world[:, 1, 2], world[:, 2, 2]
    out = np.empty((world.shape[0], 3, 3), dtype=world.dtype)
    # column 0 = b x c, column 1 = c x a, column 2 = a x b
    out[:, 0, 0] = b1 * c2 - b2 * c1
    out[:, 1, 0] = b2 * c0 - b0 * c2
    out[:, 2, 0] = b0 * c1 - b1 * c0
    out[:, 0, 1] = c1 * a2 - c2 * a1
    out[:, 1, 1] = c2 * a0 - c0 * a2
    out[:, 2, 1] = c0 * a1 - c1 * a0
    out[:, 0, 2] = a1 * b2 - a2 * b1
    out[:, 1, 2] = a2 * b0 - a0 * b2
    out[:, 2, 2] = a0 * b1 - a1 * b0
    det = a0 * out[:, 0, 0] + a1 * out[:, 1, 0] + a2 * out[:, 2, 0]
    tiny = np.abs(det) < np.finfo(out.dtype).tiny
    det = np.where(tiny, 1.0, det)
    out /= det[:, None, None]
    return out
