"""The window's controls without Vulkan or GLFW: the key list, the orbit and first-person
cameras, the camera rig the window switches between them with, and the scene clock."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Protocol

import numpy as np

from .modes import PolygonMode
from .rendering.camera import look_at

if TYPE_CHECKING:
    from .scene import Camera

# The [ and ] keys step the clock only within this many scene seconds of 0 (about 30,000
# years): beyond, 1/fps steps are lost in the float's precision.
MAX_CLOCK = 1e12


@dataclass
class OrbitCamera:
    """Explorer mode: the eye on a sphere around ``target``; drags rotate, zoom, pan."""

    target: np.ndarray
    up: np.ndarray
    radius: float
    azimuth: float    # radians, around ``up``
    elevation: float  # radians above the plane perpendicular to ``up``

    @classmethod
    def from_eye(cls, eye: np.ndarray, target: np.ndarray, up: np.ndarray) -> OrbitCamera:
        eye, target = np.asarray(eye, float), np.asarray(target, float)
        d = eye - target
        r = float(np.linalg.norm(d)) or 1.0
        elevation = float(np.arcsin(np.clip(d[1] / r, -1.0, 1.0)))
        azimuth = float(np.arctan2(d[0], d[2]))
        return cls(target.copy(), np.asarray(up, float), r, azimuth, elevation)

    @property
    def eye(self) -> np.ndarray:
        ce = np.cos(self.elevation)
        return self.target + self.radius * np.array(
            [ce * np.sin(self.azimuth), np.sin(self.elevation), ce * np.cos(self.azimuth)])

    def view(self) -> np.ndarray:
        return look_at(self.eye, self.target, self.up)

    def rotate(self, dx: float, dy: float) -> None:
        """Drag by (dx, dy) pixels: 0.01 rad per pixel, elevation kept off the poles."""
        self.azimuth -= 0.01 * dx
        self.elevation = float(np.clip(self.elevation + 0.01 * dy, -1.55, 1.55))

    def zoom(self, steps: float) -> None:
        """Positive steps move closer (each step 10 %)."""
        self.radius = float(np.clip(self.radius * 0.9 ** steps, 1e-3, 1e6))

    def pan(self, dx: float, dy: float) -> None:
        v = self.view()
        right, up = v[0, :3].astype(float), v[1, :3].astype(float)
        k = 0.002 * self.radius
        self.target = self.target - k * dx * right + k * dy * up


@dataclass
class FlyCamera:
    """First-person mode: WASD moves, the mouse looks around."""

    position: np.ndarray
    yaw: float     # radians, 0 looks down -Z
    pitch: float

    @classmethod
    def from_eye(cls, eye: np.ndarray, target: np.ndarray) -> FlyCamera:
        d = np.asarray(target, float) - np.asarray(eye, float)
        d /= np.linalg.norm(d) or 1.0
        return cls(np.asarray(eye, float).copy(), float(np.arctan2(d[0], -d[2])),
                   float(np.arcsin(np.clip(d[1], -1, 1))))

    @property
    def forward(self) -> np.ndarray:
        cp = np.cos(self.pitch)
        return np.array([cp * np.sin(self.yaw), np.sin(self.pitch), -cp * np.cos(self.yaw)])

    def view(self) -> np.ndarray:
        return look_at(self.position, self.position + self.forward, np.array([0.0, 1.0, 0.0]))

    def look(self, dx: float, dy: float) -> None:
        self.yaw += 0.003 * dx
        self.pitch = float(np.clip(self.pitch - 0.003 * dy, -1.55, 1.55))

    def move(self, forward: float, right: float, up: float, distance: float) -> None:
        f = self.forward
        r = np.cross(f, [0.0, 1.0, 0.0])
        r /= np.linalg.norm(r) or 1.0
        self.position = self.position + distance * (forward * f + right * r
                                                    + up * np.array([0.0, 1.0, 0.0]))


CAMERA_MODES = {"orbit": "orbit", "fly": "first person"}


class CameraRig:
    """The window's camera: the scene's own until the user moves, then orbit or fly.

    ``view(scene_camera)`` is the (4, 4) float32 view matrix to draw with.
    """

    def __init__(self, camera: Camera) -> None:
        self.mode = "orbit"
        self.reset(camera)

    def reset(self, camera: Camera) -> None:
        """Back to the scene camera ``camera`` (position, look_at, up), orbit mode."""
        self.mode = "orbit"
        self.orbit = OrbitCamera.from_eye(camera.position, camera.look_at, camera.up)
        self.fly = FlyCamera.from_eye(camera.position, camera.look_at)
        self.scene_view = True   # the scene's own matrix until the user moves

    def adopt(self, camera: Camera) -> None:
        """A reloaded scene's camera: taken if the user has not moved, else ignored."""
        if self.scene_view:
            self.reset(camera)

    def view(self, camera: Camera) -> np.ndarray:
        if self.scene_view:
            return camera.view_matrix()
        return self.orbit.view() if self.mode == "orbit" else self.fly.view()

    def toggle(self) -> str:
        """Orbit <-> first person, keeping the view where it is; the new mode's name."""
        if self.mode == "orbit":
            self.mode = "fly"
            self.fly = FlyCamera.from_eye(self.orbit.eye, self.orbit.target)
        else:   # orbit around the point straight ahead, as far as the old target was
            self.mode = "orbit"
            f = self.fly
            self.orbit = OrbitCamera.from_eye(
                f.position, f.position + self.orbit.radius * f.forward, self.orbit.up)
        self.scene_view = False
        return CAMERA_MODES[self.mode]

    def drag(self, button: str, dx: float, dy: float) -> None:
        """A mouse move of (dx, dy) pixels with ``button`` ("left", "right", "middle")
        held, or "look" for first-person mouse look without a button."""
        self.scene_view = False
        if self.mode == "fly":
            self.fly.look(dx, dy)
        elif button == "left":
            self.orbit.rotate(dx, dy)
        elif button == "right":
            self.orbit.zoom(-dy / 20.0)
        elif button == "middle":
            self.orbit.pan(dx, dy)

    def scroll(self, dy: float) -> None:
        self.scene_view = False
        if self.mode == "orbit":
            self.orbit.zoom(dy)
        else:
            self.fly.move(dy, 0, 0, 0.5)

    def walk(self, forward: int, right: int, distance: float) -> None:
        """First-person WASD: ``forward``/``right`` in -1, 0, 1."""
        if forward or right:
            self.fly.move(forward, right, 0, distance)
            self.scene_view = False


class SceneClock:
    """Scene time: runs at ``speed`` unless paused; steps by whole frames of ``fps``."""

    def __init__(self, start: float = 0.0, fps: float = 30.0) -> None:
        self.time = float(start)
        self.fps = float(fps)
        self.speed = 1.0
        self.paused = False

    def advance(self, dt: float) -> None:
        """``dt`` seconds of wall time went by."""
        if not self.paused:
            self.time += dt * self.speed

    def step(self, frames: int) -> float:
        """Pause, then move to the ``frames``-th frame boundary (k / fps) from now.

        From a time between frames, one step forward lands on the next boundary, one step
        back on the previous one, so ``]`` walks the frames an ``--output --frames``
        sequence at the same ``--fps`` renders.
        """
        self.paused = True
        k = self.time * self.fps
        eps = 1e-6
        base = np.floor(k + eps) if frames > 0 else np.ceil(k - eps)
        self.time = float(base + frames) / self.fps
        return self.time

    def status(self) -> str:
        state = "paused" if self.paused else "running"
        return f"time {self.time:.3f} s  speed x{self.speed:g}  {state}"


# -- what the keys do, shared by the window (window/input.py) and the notebook view -------

def step_clock(clock: SceneClock, frames: int) -> str:
    """``[`` / ``]``: the clock ``frames`` frames on (paused); the line to tell the user.

    Near the largest floats a step is no time at all, or infinite (then no frame could be
    drawn): the clock then stays where it was."""
    before = clock.time
    t = clock.step(frames)
    if not math.isfinite(t) or t == before or abs(t) > MAX_CLOCK:
        clock.time = before
        return f"time {before:.4g} s (paused): no frame step of 1/{clock.fps:g} s from here"
    return f"time {t:.4f} s (paused)"


class PolygonOptions(Protocol):
    polygon: PolygonMode | None


def cycle_polygon(options: PolygonOptions, current: PolygonMode,
                  modes: Sequence[PolygonMode],
                  device_name: str) -> str:
    """``F``: the polygon mode after ``current`` among ``modes`` (those the device draws)
    set in ``options``; the line to tell the user."""
    if len(modes) == 1:
        return f"polygon mode: fill only ({device_name} lacks fillModeNonSolid)"
    i = modes.index(current) if current in modes else -1
    options.polygon = modes[(i + 1) % len(modes)]
    return f"polygon mode: {options.polygon}"
