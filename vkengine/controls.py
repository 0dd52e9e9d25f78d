"""Interactive cameras (no Vulkan, no GLFW): orbit around the look-at point, first person."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .rendering.camera import look_at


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
