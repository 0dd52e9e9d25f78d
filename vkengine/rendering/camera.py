"""Camera matrices for Vulkan's clip space (y down, depth 0..1)."""

from __future__ import annotations

import functools

import numpy as np

from ..scene import Camera, Scene
from ..scene.transforms import look_at as _scene_look_at

#: The last look_at result, by its inputs' bytes (one entry).
_last_look_at: dict[bytes, np.ndarray] = {}


def look_at(eye: np.ndarray, target: np.ndarray, up: np.ndarray) -> np.ndarray:
    """(4, 4) float32 view matrix, as gluLookAt builds it (camera looks down -Z).

    Read-only; the last result is reused while the camera stands still (a window asks for
    it every frame, and numpy's small-array calls cost ~0.2 ms a frame).
    """
    eye, target, up = (np.asarray(a, dtype=np.float64) for a in (eye, target, up))
    key = eye.tobytes() + target.tobytes() + up.tobytes()
    last = _last_look_at.get(key)
    if last is not None:
        return last
    m = _scene_look_at(eye, target, up).astype(np.float32)
    m.flags.writeable = False
    _last_look_at.clear()
    _last_look_at[key] = m
    return m


@functools.lru_cache(maxsize=16)
def perspective(fov_y_deg: float, aspect: float, near: float, far: float) -> np.ndarray:
    """(4, 4) float32 projection like gluPerspective, but for Vulkan's clip space (read-only).

    Vulkan's y axis points down and depth runs 0..1, so y is negated and z remapped;
    without this everything would render upside down.
    """
    f = 1.0 / np.tan(np.radians(fov_y_deg) / 2.0)
    m = np.zeros((4, 4), dtype=np.float64)
    m[0, 0] = f / aspect
    m[1, 1] = -f
    m[2, 2] = far / (near - far)
    m[2, 3] = near * far / (near - far)
    m[3, 2] = -1.0
    m = m.astype(np.float32)
    m.flags.writeable = False
    return m


def framing_camera(scene: Scene, centres: np.ndarray, radii: np.ndarray) -> Camera:
    """A camera for a scene that has none (the course's syntax before 2020/21): looking at
    the origin from the direction (1, 1, 1), as the 2020/21 statement's (10, 10, 10) does,
    far enough for a 60-degree view to hold every model at time 0. ``centres`` (M, 3) and
    ``radii`` (M,): each model's bounding sphere in model space."""
    if not scene.instance_count:
        return scene.camera
    world = scene.evaluate(0.0).world.astype(np.float64)
    model = np.asarray(scene.instance_model)
    centre = np.einsum("nij,nj->ni", world[:, :3, :3], centres[model]) + world[:, :3, 3]
    stretch = np.linalg.norm(world[:, :3, :3], axis=1).max(axis=1)
    extent = float((np.linalg.norm(centre, axis=1) + radii[model] * stretch).max())
    distance = max(extent, 1e-3) / np.sin(np.radians(30.0)) * 1.1
    eye = np.full(3, distance / np.sqrt(3.0))
    return Camera(position=eye, look_at=np.zeros(3), up=np.array([0.0, 1.0, 0.0]), fov=60.0,
                  near=distance * 0.01, far=distance * 3.0)
