"""Transforms, Catmull-Rom curves and the align frame (CPU only)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from vkengine.scene import CatmullRom, load_scene
from vkengine.scene.curves import align_batch
from vkengine.scene.transforms import normal_matrices

pytestmark = pytest.mark.cpu

WORLD = """<world>
  <camera><position x="0" y="0" z="10"/><lookAt x="0" y="0" z="0"/></camera>
  {body}
</world>
"""


def scene_from(tmp_path: Path, body: str, name: str = "scene.xml"):
    path = tmp_path / name
    path.write_text(WORLD.format(body=body))
    return load_scene(path, check_files=False)


def group(ops: str, model: str = "m.3d") -> str:
    return f"<group><transform>{ops}</transform><models><model file='{model}'/></models></group>"


def test_translate_then_rotate_differs_from_rotate_then_translate(tmp_path: Path) -> None:
    tr = scene_from(tmp_path, group('<translate x="1"/><rotate angle="90" z="1"/>'), "a.xml")
    rt = scene_from(tmp_path, group('<rotate angle="90" z="1"/><translate x="1"/>'), "b.xml")
    origin = np.array([0, 0, 0, 1.0])
    # like glTranslate; glRotate: the later op applies first to the model's points
    np.testing.assert_allclose(tr.evaluate(0).world[0] @ origin, (1, 0, 0, 1), atol=1e-6)
    np.testing.assert_allclose(rt.evaluate(0).world[0] @ origin, (0, 1, 0, 1), atol=1e-6)
    # a point at x=1 of the model: rotate-then-translate moves it along the rotated X
    np.testing.assert_allclose(rt.evaluate(0).world[0] @ (1, 0, 0, 1), (0, 2, 0, 1), atol=1e-6)
    np.testing.assert_allclose(tr.evaluate(0).world[0] @ (1, 0, 0, 1), (1, 1, 0, 1), atol=1e-6)


def test_rotation_is_right_handed_like_glrotate(tmp_path: Path) -> None:
    s = scene_from(tmp_path, group('<rotate angle="90" x="0" y="0" z="2"/>'))
    np.testing.assert_allclose(
        s.evaluate(0).world[0][:3, :3], [[0, -1, 0], [1, 0, 0], [0, 0, 1]], atol=1e-6
    )
    s = scene_from(tmp_path, group('<rotate angle="120" x="1" y="1" z="1"/>'), "c.xml")
    # 120 degrees about (1,1,1) cycles the axes: X -> Y -> Z
    np.testing.assert_allclose(s.evaluate(0).world[0] @ (1, 0, 0, 0), (0, 1, 0, 0), atol=1e-6)


def test_scale_and_child_inheritance(tmp_path: Path) -> None:
    body = (
        '<group><transform><scale x="2" y="3" z="4"/></transform>'
        '<group><transform><translate x="1" y="1" z="1"/></transform>'
        "<models><model file='m.3d'/></models></group></group>"
    )
    w = scene_from(tmp_path, body).evaluate(0).world[0]
    np.testing.assert_allclose(w @ (0, 0, 0, 1), (2, 3, 4, 1), atol=1e-6)
    np.testing.assert_allclose(np.diag(w)[:3], (2, 3, 4), atol=1e-6)


@pytest.mark.parametrize("period", [1.0, 4.0, 7.5])
def test_timed_rotation_quarter_period_is_90_degrees(tmp_path: Path, period: float) -> None:
    s = scene_from(tmp_path, group(f'<rotate time="{period}" x="0" y="0" z="1"/>'))
    r = s.evaluate(period / 4).world[0][:3, :3]
    np.testing.assert_allclose(r, [[0, -1, 0], [1, 0, 0], [0, 0, 1]], atol=1e-6)
    np.testing.assert_allclose(s.evaluate(period / 2).world[0][:3, :3],
                               np.diag((-1, -1, 1)), atol=1e-6)
    np.testing.assert_allclose(s.evaluate(0).world[0], np.eye(4), atol=1e-6)
    np.testing.assert_allclose(s.evaluate(3 * period).world[0], np.eye(4), atol=1e-5)
    np.testing.assert_allclose(s.evaluate(-period / 4).world[0][:3, :3],
                               [[0, 1, 0], [-1, 0, 0], [0, 0, 1]], atol=1e-6)


def random_curve(seed: int, n: int = 6) -> CatmullRom:
    rng = np.random.default_rng(seed)
    return CatmullRom(rng.uniform(-5, 5, (n, 3)), period=3.0, align=True)


@pytest.mark.parametrize("n", [4, 5, 9])
def test_curve_passes_through_control_points(n: int) -> None:
    c = random_curve(n, n)
    for i in range(n):
        np.testing.assert_allclose(c.position(i / n), c.points[i], atol=1e-12)
    np.testing.assert_allclose(c.position(np.arange(n) / n), c.points, atol=1e-12)


def test_curve_is_periodic() -> None:
    c = random_curve(1)
    gt = np.linspace(-2, 2, 101)
    np.testing.assert_allclose(c.position(gt + 1), c.position(gt), atol=1e-9)
    np.testing.assert_allclose(c.position(gt - 3), c.position(gt), atol=1e-9)
    np.testing.assert_allclose(c.derivative(gt + 1), c.derivative(gt), atol=1e-9)
    np.testing.assert_allclose(c.position(1.0), c.points[0], atol=1e-12)
    np.testing.assert_allclose(c.position(np.nextafter(1.0, 0.0)), c.points[0], atol=1e-9)


@pytest.mark.parametrize("n", [4, 6])
def test_curve_is_c1_at_the_joints(n: int) -> None:
    c = random_curve(10 + n, n)
    eps = 1e-9
    for i in range(n):
        left = c.derivative(i / n - eps)
        right = c.derivative(i / n + eps)
        np.testing.assert_allclose(left, right, atol=1e-5)
        # the Catmull-Rom tangent at P[i] is (P[i+1] - P[i-1]) / 2 per segment
        expected = (c.points[(i + 1) % n] - c.points[(i - 1) % n]) / 2 * n
        np.testing.assert_allclose(c.derivative(i / n), expected, atol=1e-9)
        # and the position is continuous
        np.testing.assert_allclose(c.position(i / n - eps), c.position(i / n + eps), atol=1e-6)


def test_curve_derivative_matches_finite_differences() -> None:
    c = random_curve(3)
    gt = np.linspace(0.01, 0.99, 37)
    h = 1e-6
    numeric = (c.position(gt + h) - c.position(gt - h)) / (2 * h)
    np.testing.assert_allclose(c.derivative(gt), numeric, atol=1e-4)


def test_curve_sample_is_a_closed_polyline() -> None:
    c = random_curve(4)
    s = c.sample(50)
    assert s.shape == (50, 3) and s.dtype == np.float32
    np.testing.assert_allclose(s[0], s[-1], atol=1e-6)
    np.testing.assert_allclose(s[0], c.points[0], atol=1e-6)
    assert c.sample().shape == (100, 3)


def check_rotations(r: np.ndarray, atol: float = 1e-12) -> None:
    np.testing.assert_allclose(r @ r.transpose(0, 2, 1), np.broadcast_to(np.eye(3), r.shape),
                               atol=atol)
    np.testing.assert_allclose(np.linalg.det(r), 1.0, atol=atol)


def test_align_frame_is_orthonormal_and_right_handed() -> None:
    rng = np.random.default_rng(7)
    d = rng.normal(size=(1000, 3)) * rng.uniform(0.01, 100, (1000, 1))
    r = align_batch(d)
    check_rotations(r)
    # X follows the tangent; Z is horizontal (perpendicular to the reference up)
    x = d / np.linalg.norm(d, axis=1, keepdims=True)
    np.testing.assert_allclose(r[:, :, 0], x, atol=1e-12)
    np.testing.assert_allclose(r[:, 1, 2], 0.0, atol=1e-12)
    assert np.all(r[:, 1, 1] >= -1e-12)  # Y leans towards +Y


def test_align_frame_fallbacks() -> None:
    vertical = np.array([[0, 1, 0], [0, -3, 0], [1e-9, 1, 0], [0, 0, 0]], dtype=float)
    r = align_batch(vertical)
    check_rotations(r)
    np.testing.assert_allclose(r[0], [[0, 1, 0], [1, 0, 0], [0, 0, -1]], atol=1e-12)
    np.testing.assert_allclose(r[1][:, 1], (1, 0, 0), atol=1e-12)  # model Y = world +X
    np.testing.assert_allclose(r[3], np.eye(3))  # zero tangent: no rotation


def test_aligned_instance_in_a_scene(tmp_path: Path) -> None:
    points = "".join(
        f'<point x="{4 * math.cos(a)}" y="{math.sin(3 * a)}" z="{4 * math.sin(a)}"/>'
        for a in np.linspace(0, 2 * math.pi, 8, endpoint=False)
    )
    s = scene_from(tmp_path, group(f'<translate time="5" align="TRUE">{points}</translate>'))
    (curve,) = s.paths
    for t in np.linspace(0, 10, 23):
        w = s.evaluate(t).world[0].astype(np.float64)
        check_rotations(w[None, :3, :3], atol=1e-6)
        np.testing.assert_allclose(w[:3, 3], curve.position(t / 5), atol=1e-5)
        tangent = curve.derivative(t / 5)
        np.testing.assert_allclose(w[:3, 0], tangent / np.linalg.norm(tangent), atol=1e-5)
        np.testing.assert_allclose(w, curve.local_matrix(t), atol=1e-5)
        np.testing.assert_allclose(curve.parent_matrix(t), np.eye(4))


def test_unaligned_curve_only_translates(tmp_path: Path) -> None:
    pts = '<point x="1"/><point y="1"/><point x="-1"/><point y="-1"/>'
    s = scene_from(tmp_path, group(f'<translate time="4" align="false">{pts}</translate>'))
    for t in (0.0, 0.3, 1.0, 2.7):
        w = s.evaluate(t).world[0]
        np.testing.assert_allclose(w[:3, :3], np.eye(3), atol=1e-7)
        np.testing.assert_allclose(w[:3, 3], s.paths[0].position(t / 4), atol=1e-6)
    np.testing.assert_allclose(s.evaluate(1.0).world[0][:3, 3], (0, 1, 0), atol=1e-6)


def test_parent_matrix_includes_ops_before_the_translate(tmp_path: Path) -> None:
    pts = '<point x="1"/><point y="1"/><point x="-1"/><point y="-1"/>'
    body = (
        '<group><transform><translate x="5"/></transform>'
        '<group><transform><rotate angle="90" x="1"/>'
        f'<translate time="2">{pts}</translate></transform>'
        "<models><model file='m.3d'/></models></group></group>"
    )
    s = scene_from(tmp_path, body)
    expected = np.array([[1, 0, 0, 5], [0, 0, -1, 0], [0, 1, 0, 0], [0, 0, 0, 1]])
    np.testing.assert_allclose(s.paths[0].parent_matrix(0.3), expected, atol=1e-6)
    w = s.evaluate(0.3).world[0]
    local = np.append(s.paths[0].position(0.15), 1.0)
    np.testing.assert_allclose(w @ (0, 0, 0, 1), expected @ local, atol=1e-5)


def test_normal_matrices_of_singular_and_regular_matrices() -> None:
    rng = np.random.default_rng(0)
    m = np.tile(np.eye(4), (20, 1, 1))
    m[:, :3, :] = rng.normal(size=(20, 3, 4))
    np.testing.assert_allclose(
        normal_matrices(m), np.linalg.inv(m[:, :3, :3]).transpose(0, 2, 1), atol=1e-9
    )
    flat = np.diag((1.0, 0.0, 1.0, 1.0))[None]
    assert np.all(np.isfinite(normal_matrices(flat)))


def test_view_matrix_default_camera() -> None:
    from vkengine.scene import Camera

    v = Camera().view_matrix()
    np.testing.assert_allclose(v, [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, -5], [0, 0, 0, 1]])
