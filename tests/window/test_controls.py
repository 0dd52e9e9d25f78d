"""The interactive cameras (CPU only: no Vulkan, no window)."""

from __future__ import annotations

import numpy as np
import pytest

from vkengine.controls import FlyCamera, OrbitCamera
from vkengine.rendering.camera import look_at

pytestmark = pytest.mark.cpu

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


# -- the scene clock, the camera rig and the key list ---------------------------------------

def test_clock_runs_pauses_and_steps_whole_frames() -> None:
    from vkengine.controls import SceneClock

    c = SceneClock(start=1.5, fps=30)
    c.advance(0.25)
    assert c.time == pytest.approx(1.75) and not c.paused
    c.speed = 2.0
    c.advance(0.1)
    assert c.time == pytest.approx(1.95)
    assert c.step(1) == pytest.approx(59 / 30) and c.paused   # the next boundary
    c.advance(5.0)
    assert c.time == pytest.approx(59 / 30)                  # paused: time stands
    assert c.step(1) == pytest.approx(60 / 30)
    assert c.step(-1) == pytest.approx(59 / 30)
    assert c.step(-1) == pytest.approx(58 / 30)
    c.time = 0.51                                             # between two frames
    assert c.step(-1) == pytest.approx(15 / 30)
    assert "paused" in c.status() and "x2" in c.status()
    # Stepping from a boundary many times does not drift.
    c = SceneClock(fps=60)
    for _ in range(600):
        c.step(1)
    assert c.time == 10.0


def test_camera_rig_modes_and_reloaded_cameras() -> None:
    from types import SimpleNamespace

    from vkengine.controls import CameraRig

    def cam(z: float) -> SimpleNamespace:
        eye = np.array([0.0, 0.0, z])
        return SimpleNamespace(position=eye, look_at=np.zeros(3), up=UP,
                               view_matrix=lambda: look_at(eye, np.zeros(3), UP))

    rig = CameraRig(cam(3.0))
    np.testing.assert_allclose(rig.view(cam(3.0)), look_at(np.array([0, 0, 3.0]),
                                                           np.zeros(3), UP))
    rig.adopt(cam(5.0))                     # not moved: a reloaded scene's camera is taken
    assert rig.orbit.radius == pytest.approx(5.0)
    rig.drag("left", 30, 0)
    assert not rig.scene_view
    az = rig.orbit.azimuth
    rig.adopt(cam(9.0))                     # moved: the user's camera stays
    assert rig.orbit.azimuth == az and rig.orbit.radius == pytest.approx(5.0)
    assert rig.toggle() == "first person" and rig.mode == "fly"
    yaw = rig.fly.yaw
    rig.drag("look", 10, 0)                 # first person: any motion looks
    assert rig.fly.yaw == pytest.approx(yaw + 0.03)
    rig.walk(1, 0, 0.5)
    assert rig.toggle() == "orbit"
    rig.reset(cam(2.0))
    assert rig.scene_view and rig.mode == "orbit" and rig.orbit.radius == pytest.approx(2.0)


def test_key_list_lives_with_the_controls_and_the_window_needs_no_cli() -> None:
    import subprocess
    import sys

    from vkengine import keys
    from vkengine.commands import cli

    assert cli.KEYS is keys.KEYS
    for text in ("[ / ]", "O on-screen overlay", "Esc first frees the cursor",
                 "--screenshots DIR"):
        assert text in keys.KEYS
    probe = ("import sys, inspect, vkengine.window as w; "
             "assert 'vkengine.commands.cli' not in sys.modules, 'window imports the CLI'; "
             "print(list(inspect.signature(w.run_window).parameters))")
    done = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True,
                          timeout=120)
    assert done.returncode == 0, done.stderr
    assert done.stdout.split() == ["['scene',", "'options',", "'settings']"]
