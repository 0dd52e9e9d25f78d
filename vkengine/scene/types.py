"""The plain records a scene is made of: camera, lights, materials and evaluated frames."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal

import numpy as np

from vkengine.scene.transforms import look_at, normal_matrices

LightKind = Literal["point", "directional", "spot"]


def _frozen_vec(value: object, dtype: type) -> np.ndarray:
    arr: np.ndarray = np.array(value, dtype=dtype).reshape(3)
    arr.flags.writeable = False
    return arr


@dataclass(frozen=True, eq=False)
class Camera:
    """The ``<camera>``: position, look_at, up (3,) float64; fov (degrees, vertical), near, far.

    Defaults (elements or attributes absent): position (0, 0, 5), look_at (0, 0, 0),
    up (0, 1, 0), fov 60, near 1, far 1000.
    """

    position: np.ndarray = field(default_factory=lambda: np.array([0.0, 0.0, 5.0]))
    look_at: np.ndarray = field(default_factory=lambda: np.zeros(3))
    up: np.ndarray = field(default_factory=lambda: np.array([0.0, 1.0, 0.0]))
    fov: float = 60.0
    near: float = 1.0
    far: float = 1000.0

    def __post_init__(self) -> None:
        for name in ("position", "look_at", "up"):
            object.__setattr__(self, name, _frozen_vec(getattr(self, name), np.float64))

    def view_matrix(self) -> np.ndarray:
        """gluLookAt view matrix, (4, 4) float32: ``v_eye = V @ v_world`` (OpenGL eye space).

        Computed once (the camera is immutable) and read-only."""
        view = self.__dict__.get("_view")
        if view is None:
            view = look_at(self.position, self.look_at, self.up).astype(np.float32)
            view.flags.writeable = False
            object.__setattr__(self, "_view", view)
        return view


@dataclass(frozen=True, eq=False)
class Light:
    """One ``<light>``.

    kind: 'point', 'directional' or 'spot'. position: (3,) float32 (zeros for directional).
    direction: (3,) float32, unit length; for 'directional' it points from the scene towards
    the light, for 'spot' it is the spot's axis; zeros for 'point'. cutoff: degrees, the
    spot's half-angle; 180 for point and directional lights (OpenGL's "not a spot").
    diffuse, specular, ambient: (3,) float32, the XML's 0..255 / 255; defaults white,
    white and black (OpenGL's GL_LIGHT0), so a light without colours lights as before.
    attenuation: (3,) float32, OpenGL's constant, linear and quadratic attenuation of a
    point or spot light (default 1, 0, 0: none); exponent: GL_SPOT_EXPONENT (default 0).
    """

    kind: LightKind
    position: np.ndarray
    direction: np.ndarray
    cutoff: float = 180.0
    diffuse: np.ndarray = field(default_factory=lambda: np.ones(3))
    specular: np.ndarray = field(default_factory=lambda: np.ones(3))
    ambient: np.ndarray = field(default_factory=lambda: np.zeros(3))
    attenuation: np.ndarray = field(default_factory=lambda: np.array([1.0, 0.0, 0.0]))
    exponent: float = 0.0

    def __post_init__(self) -> None:
        for name in ("position", "direction", "diffuse", "specular", "ambient", "attenuation"):
            object.__setattr__(self, name, _frozen_vec(getattr(self, name), np.float32))
        object.__setattr__(self, "exponent", float(self.exponent))

    @property
    def attenuated(self) -> bool:
        """Whether the light fades with distance or has a spot exponent (OpenGL's
        defaults, 1 0 0 and 0, are neither)."""
        return (self.kind != "directional"
                and (self.attenuation.tolist() != [1.0, 0.0, 0.0] or self.exponent != 0.0))


def _rgb(value: object) -> np.ndarray:
    return _frozen_vec(value, np.float32)


@dataclass(frozen=True, eq=False)
class Material:
    """A model's ``<color>`` and ``<texture>``; hashable and compared by value.

    diffuse, ambient, specular, emissive: (3,) float32 in 0..1 (the XML's 0..255 / 255).
    shininess: the XML value, 0..128. texture: absolute path or None. flat: drawn in its
    emissive colour alone also in a scene without lights (which draws other materials
    white): the glColor of a ``<color r g b/>`` or a ``<color>`` outside a ``<model>``.
    Defaults: diffuse (200, 200, 200), ambient (50, 50, 50), specular and emissive black,
    shininess 0, no texture, not flat.
    """

    diffuse: np.ndarray = field(default_factory=lambda: np.full(3, 200 / 255))
    ambient: np.ndarray = field(default_factory=lambda: np.full(3, 50 / 255))
    specular: np.ndarray = field(default_factory=lambda: np.zeros(3))
    emissive: np.ndarray = field(default_factory=lambda: np.zeros(3))
    shininess: float = 0.0
    texture: Path | None = None
    flat: bool = False

    def __post_init__(self) -> None:
        for name in ("diffuse", "ambient", "specular", "emissive"):
            object.__setattr__(self, name, _rgb(getattr(self, name)))
        object.__setattr__(self, "shininess", float(self.shininess))
        object.__setattr__(self, "flat", bool(self.flat))

    def _key(self) -> tuple[object, ...]:
        return (
            self.diffuse.tobytes(),
            self.ambient.tobytes(),
            self.specular.tobytes(),
            self.emissive.tobytes(),
            self.shininess,
            self.texture,
            self.flat,
        )

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Material):
            return NotImplemented
        return self._key() == other._key()

    def __hash__(self) -> int:
        return hash(self._key())


class Frame:
    """The scene evaluated at one time.

    world: (N, 4, 4) float32 world matrix per instance (column vectors, row-major numpy).
    normal: (N, 3, 3) float32 inverse-transpose of ``world[:, :3, :3]``, computed on first
        access (the renderer derives it per vertex on the GPU and never asks).
    time: seconds.
    """

    __slots__ = ("_normal", "time", "world")

    def __init__(self, world: np.ndarray, time: float) -> None:
        self.world = world
        self.time = time
        self._normal: np.ndarray | None = None

    @property
    def normal(self) -> np.ndarray:
        if self._normal is None:
            self._normal = normal_matrices(self.world)
        return self._normal
