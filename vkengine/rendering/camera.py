"""Camera matrices for Vulkan's clip space (y down, depth 0..1)."""

from __future__ import annotations

import functools

import numpy as np

from ..scene.transforms import look_at as _scene_look_at

_last_look_at: list = [None, None]


def look_at(eye: np.ndarray, target: np.ndarray, up: np.ndarray) -> np.ndarray:
    """(4, 4) float32 view matrix, as gluLookAt builds it (camera looks down -Z).

    Read-only; the last result is reused while the camera stands still (a window asks for
    it every frame, and numpy's small-array calls cost ~0.2 ms a frame).
    """
    eye, target, up = (np.asarray(a, dtype=np.float64) for a in (eye, target, up))
    key = eye.tobytes() + target.tobytes() + up.tobytes()
    if key == _last_look_at[0]:
        return _last_look_at[1]
    m = _scene_look_at(eye, target, up).astype(np.float32)
    m.flags.writeable = False
    _last_look_at[:] = [key, m]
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
