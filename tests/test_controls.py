"""The interactive cameras (CPU only: no Vulkan, no window)."""

from __future__ import annotations

import numpy as np
import pytest

from vkengine.controls import FlyCamera, OrbitCamera
from vkengine.rendering.camera import look_at

UP = np.array([0.0, 1.0, 0.0])
EYES = [(0.0, 0.0, 3.0), (3.0, 2.0, 1.0), (-0.7402, 1.182951, 1.376347), (5.0, -4.0, -2.0)]


def assert_rigid(view: np.ndarray) -> None:
    """A view matrix: orthonormal right-handed rotation, last row (0, 0, 0, 1).

    View matrices are float32 (what the GPU gets), hence the tolerances.
    """
    rot = view[:3, :3].astype(np.float64)
    np.testing.assert_allclose(rot @ rot.T, np.eye(3), atol=1e-6)
    assert np.linalg.det(rot) == pytest.approx(1.0, abs=1e-6)
    np.testing.assert_allclose(view[3], [0, 0, 0, 1], atol=1e-12)


def eye_of(view: np.ndarray) -> np.ndarray:
    v = view.astype(np.float64)
    return -v[:3, :3].T @ v[:3, 3]


@pytest.mark.parametrize("eye", EYES)
def test_orbit_from_eye_round_trip(eye: tuple) -> None:
    target = np.array([0.5, -0.25, 0.0])
    cam = OrbitCamera.from_eye(np.array(eye), target, UP)
    np.testing.assert_allclose(cam.eye, eye, atol=1e-9)
    assert cam.radius == pytest.approx(np.linalg.norm(np.subtract(eye, target)))
    # Until the user moves, the orbit camera shows exactly the scene camera's view.
    np.testing.assert_allclose(cam.view(), look_at(np.array(eye), target, UP), atol=1e-6)
    assert_rigid(cam.view())


def test_orbit_from_eye_does_not_alias_its_arguments() -> None:
    target = np.zeros(3)
    cam = OrbitCamera.from_eye(np.array([0.0, 0.0, 3.0]), target, UP)
    cam.pan(10, 0)
    assert (target == 0).all()


def test_orbit_rotate_changes_azimuth_and_elevation_only() -> None:
    cam = OrbitCamera.from_eye(np.array([0.0, 0.0, 3.0]), np.zeros(3), UP)
    az, el, r = cam.azimuth, cam.elevation, cam.radius
    cam.rotate(50, 0)
    assert cam.azimuth == pytest.approx(az - 0.5) and cam.elevation == pytest.approx(el)
    cam.rotate(0, 30)
    assert cam.elevation == pytest.approx(el + 0.3)
    assert cam.radius == r and (cam.target == 0).all()
    assert np.linalg.norm(cam.eye) == pytest.approx(3.0)
    assert_rigid(cam.view())


def test_orbit_rotate_stays_off_the_poles() -> None:
    cam = OrbitCamera.from_eye(np.array([0.0, 0.0, 3.0]), np.zeros(3), UP)
    cam.rotate(0, 10_000)
    assert cam.elevation < np.pi / 2
    assert np.isfinite(cam.view()).all()
    assert_rigid(cam.view())
    cam.rotate(0, -20_000)
    assert cam.elevation > -np.pi / 2
    assert_rigid(cam.view())


def test_orbit_zoom_changes_radius() -> None:
    cam = OrbitCamera.from_eye(np.array([0.0, 0.0, 10.0]), np.zeros(3), UP)
    cam.zoom(1)
    assert cam.radius == pytest.approx(9.0)     # positive steps move closer
    cam.zoom(-2)
    assert cam.radius == pytest.approx(10.0 / 0.9)
    np.testing.assert_allclose(cam.eye, [0, 0, 10.0 / 0.9])
    cam.zoom(10_000)
    assert cam.radius > 0                        # clamped, never through the target


def test_orbit_pan_moves_target_in_the_view_plane() -> None:
    cam = OrbitCamera.from_eye(np.array([0.0, 0.0, 5.0]), np.zeros(3), UP)
    before = cam.view()
    cam.pan(100, 0)
    # Dragging right moves the scene right: the target moves left (-X here), eye with it.
    assert cam.target[0] < 0 and cam.target[1] == pytest.approx(0)
    assert cam.target[2] == pytest.approx(0)
    np.testing.assert_allclose(cam.eye - cam.target, [0, 0, 5], atol=1e-9)
    np.testing.assert_allclose(cam.view()[:3, :3], before[:3, :3], atol=1e-6)
    cam.pan(0, 100)
    assert cam.target[1] > 0
    assert_rigid(cam.view())


@pytest.mark.parametrize("eye", EYES)
def test_fly_forward_points_at_the_target(eye: tuple) -> None:
    target = np.array([0.0, 0.5, -1.0])
    cam = FlyCamera.from_eye(np.array(eye), target)
    d = target - np.array(eye)
    np.testing.assert_allclose(cam.forward, d / np.linalg.norm(d), atol=1e-9)
    np.testing.assert_allclose(cam.view(), look_at(np.array(eye), target, UP), atol=1e-6)
    np.testing.assert_allclose(eye_of(cam.view()), eye, atol=1e-5)
    assert_rigid(cam.view())


def test_fly_move_and_look() -> None:
    cam = FlyCamera.from_eye(np.array([0.0, 0.0, 3.0]), np.zeros(3))
    cam.move(1, 0, 0, 2.0)
    np.testing.assert_allclose(cam.position, [0, 0, 1], atol=1e-9)
    cam.move(0, 1, 0, 1.0)                       # right of -Z is +X
    np.testing.assert_allclose(cam.position, [1, 0, 1], atol=1e-9)
    cam.move(0, 0, 1, 0.5)
    np.testing.assert_allclose(cam.position, [1, 0.5, 1], atol=1e-9)
    yaw, pitch = cam.yaw, cam.pitch
    cam.look(100, 0)
    assert cam.yaw > yaw and cam.pitch == pitch
    assert cam.forward[0] > 0                    # mouse right turns right
    cam.look(0, -100)
    assert cam.pitch > pitch                     # mouse up looks up
    cam.look(0, -100_000)
    assert cam.pitch < np.pi / 2
    np.testing.assert_allclose(np.linalg.norm(cam.forward), 1.0)
    np.testing.assert_allclose(eye_of(cam.view()), cam.position, atol=1e-5)
    assert_rigid(cam.view())
