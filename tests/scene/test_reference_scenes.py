"""The course's reference scenes load into the expected scene model (CPU only)."""

from __future__ import annotations

import math
import re
import shutil
from pathlib import Path

import numpy as np
import pytest
from conftest import REFERENCE

from vkengine.errors import SceneError
from vkengine.scene import Material, load_scene

# Every test here reads ../shared/reference: skipped (or failed, under
# VKENGINE_REQUIRE_REFERENCE=1) with the reason when it is missing.
pytestmark = [pytest.mark.cpu, pytest.mark.usefixtures('reference')]

# name: (instances, distinct model files, lights, distinct materials, curves)
EXPECTED = {
    "test_1_1.xml": (1, 1, 0, 1, 0),
    "test_1_3.xml": (1, 1, 0, 1, 0),
    "test_1_4.xml": (1, 1, 0, 1, 0),
    "test_1_5.xml": (2, 2, 0, 1, 0),
    "test_1_6.xml": (1, 1, 0, 1, 0),
    "test_2_1.xml": (1, 1, 0, 1, 0),
    "test_2_2.xml": (3, 3, 0, 1, 0),
    "test_2_4.xml": (7, 1, 0, 1, 0),
    "test_3_1.xml": (1, 1, 0, 1, 1),
    "test_3_2.xml": (1, 1, 0, 1, 0),
    "test_4_1.xml": (1, 1, 1, 1, 0),
    "test_4_2.xml": (1, 1, 1, 1, 0),
    "test_4_3.xml": (5, 5, 2, 2, 0),
    "test_4_4.xml": (5, 5, 1, 2, 0),
    "test_4_6.xml": (5, 5, 2, 5, 0),
}
# test_N_M.xml is in phaseN/; listed from EXPECTED so that collection needs no files.
SCENES = [REFERENCE / f"phase{name.split('_')[1]}" / name for name in sorted(EXPECTED)]


def load(name: str):
    path = next(p for p in SCENES if p.name == name)
    return load_scene(path, check_files=False)


def rot_y(deg: float) -> np.ndarray:
    c, s = math.cos(math.radians(deg)), math.sin(math.radians(deg))
    return np.array([[c, 0, s, 0], [0, 1, 0, 0], [-s, 0, c, 0], [0, 0, 0, 1]])


def rot_x(deg: float) -> np.ndarray:
    c, s = math.cos(math.radians(deg)), math.sin(math.radians(deg))
    return np.array([[1, 0, 0, 0], [0, c, -s, 0], [0, s, c, 0], [0, 0, 0, 1]])


def trans(x: float, y: float, z: float) -> np.ndarray:
    m = np.eye(4)
    m[:3, 3] = (x, y, z)
    return m


def scl(s: float) -> np.ndarray:
    return np.diag((s, s, s, 1.0))


def test_every_reference_scene_is_listed() -> None:
    assert sorted(REFERENCE.glob("phase*/*.xml")) == SCENES


@pytest.mark.parametrize("path", SCENES, ids=lambda p: p.name)
def test_reference_counts(path: Path) -> None:
    scene = load_scene(path, check_files=False)
    instances, models, lights, materials, curves = EXPECTED[path.name]
    assert scene.name == path.name
    assert scene.path == path.resolve()
    assert scene.warnings == []
    assert (scene.width, scene.height) == (512, 512)
    assert scene.instance_count == instances
    assert len(scene.model_files) == models
    assert len(scene.lights) == lights
    assert scene.has_lights == (lights > 0)
    assert len(scene.materials) == materials
    assert len(scene.paths) == curves
    assert scene.instance_model.dtype == np.int32
    assert scene.instance_material.dtype == np.int32
    assert scene.instance_model.shape == (instances,)
    assert sorted(set(scene.instance_model.tolist())) == list(range(models))
    assert sorted(set(scene.instance_material.tolist())) == list(range(materials))
    for f in scene.model_files:
        assert f.is_absolute()
        assert f.parent == path.parent.resolve()
        assert f.suffix == ".3d"
    frame = scene.evaluate(0.0)
    assert frame.world.shape == (instances, 4, 4)
    assert frame.world.dtype == np.float32
    assert frame.normal.shape == (instances, 3, 3)
    assert frame.normal.dtype == np.float32
    np.testing.assert_allclose(
        frame.normal, np.linalg.inv(frame.world[:, :3, :3]).transpose(0, 2, 1), atol=1e-5
    )


def test_model_file_order_is_first_use() -> None:
    scene = load("test_2_2.xml")
    assert [f.name for f in scene.model_files] == [
        "box_2_3.3d",
        "cone_1_2_4_3.3d",
        "sphere_1_8_8.3d",
    ]
    assert scene.instance_model.tolist() == [0, 1, 2]


def test_camera_of_test_1_1() -> None:
    scene = load("test_1_1.xml")
    cam = scene.camera
    np.testing.assert_array_equal(cam.position, (5, -2, 3))
    np.testing.assert_array_equal(cam.look_at, (0, 0, 0))
    np.testing.assert_array_equal(cam.up, (0, 1, 0))
    assert (cam.fov, cam.near, cam.far) == (60.0, 1.0, 1000.0)
    v = cam.view_matrix()
    assert v.dtype == np.float32 and v.shape == (4, 4)
    # the eye goes to the origin, the target onto -Z at the eye's distance
    np.testing.assert_allclose(v @ (5, -2, 3, 1), (0, 0, 0, 1), atol=1e-5)
    np.testing.assert_allclose(v @ (0, 0, 0, 1), (0, 0, -math.sqrt(38), 1), atol=1e-5)
    np.testing.assert_allclose(v[:3, :3] @ v[:3, :3].T, np.eye(3), atol=1e-6)
    assert load("test_1_4.xml").camera.far == 3.5


def test_static_matrices_of_test_2_4() -> None:
    world = load("test_2_4.xml").evaluate(0.0).world
    for i in range(7):
        angle = 45.0 * (i + 1)
        expected = trans(0, 1, 0) @ rot_y(angle) @ trans(3.5, 0, 0)
        np.testing.assert_allclose(world[i], expected, atol=1e-6)
        # hand-computed: the box sits on a circle of radius 3.5 at height 1
        a = math.radians(angle)
        np.testing.assert_allclose(
            world[i][:3, 3], (3.5 * math.cos(a), 1, -3.5 * math.sin(a)), atol=1e-5
        )
    np.testing.assert_allclose(world[1][:3, 3], (0, 1, -3.5), atol=1e-6)  # 90 degrees


def test_nested_translations_of_test_2_2() -> None:
    world = load("test_2_2.xml").evaluate(0.0).world
    for i, y in enumerate((1, 2, 5)):
        np.testing.assert_allclose(world[i], trans(0, y, 0), atol=1e-6)


def test_test_3_2_rotation() -> None:
    world = load("test_3_2.xml").evaluate(0.0).world
    np.testing.assert_allclose(world[0], rot_x(-90), atol=1e-6)
    # rotating -90 degrees about X takes the teapot's +Z (its up) to +Y
    np.testing.assert_allclose(world[0] @ (0, 0, 1, 0), (0, 1, 0, 0), atol=1e-6)


def test_lights_and_materials_of_test_4_3() -> None:
    scene = load("test_4_3.xml")
    assert [light.kind for light in scene.lights] == ["point", "point"]
    np.testing.assert_array_equal(scene.lights[0].position, (2, 2, -2))
    np.testing.assert_array_equal(scene.lights[1].position, (-2, 2, 2))
    assert all(light.cutoff == 180.0 for light in scene.lights)
    assert scene.lights[0].position.dtype == np.float32
    plane, blue = scene.materials
    np.testing.assert_allclose(plane.diffuse, np.array([254, 221, 0]) / 255, atol=1e-7)
    np.testing.assert_array_equal(plane.ambient, (0, 0, 0))
    np.testing.assert_allclose(blue.diffuse, np.array([0, 87, 184]) / 255, atol=1e-7)
    np.testing.assert_allclose(blue.specular, (1, 1, 1))
    assert blue.shininess == 128.0
    assert blue.texture is None
    assert scene.instance_material.tolist() == [0, 1, 1, 1, 1]
    world = scene.evaluate(0.0).world
    np.testing.assert_allclose(world[1], trans(-0.5, 0, -0.5) @ scl(0.2), atol=1e-6)
    np.testing.assert_allclose(
        world[3], trans(-0.5, 0, 0.5) @ scl(0.1) @ rot_x(-90), atol=1e-6
    )
    # scale-then-translate: the translation is scaled too
    np.testing.assert_allclose(world[4], scl(0.2) @ trans(2.5, 1.0, -2.5), atol=1e-6)
    np.testing.assert_allclose(world[4][:3, 3], (0.5, 0.2, -0.5), atol=1e-6)
    np.testing.assert_allclose(scene.evaluate(0.0).normal[1], np.eye(3) * 5, atol=1e-5)


def test_directional_light_of_test_4_1() -> None:
    scene = load("test_4_1.xml")
    (light,) = scene.lights
    assert light.kind == "directional"
    d = np.array([1, 0.7, 0.5])
    np.testing.assert_allclose(light.direction, d / np.linalg.norm(d), rtol=1e-6)
    (mat,) = scene.materials
    np.testing.assert_allclose(mat.diffuse, np.array([200, 200, 0]) / 255, atol=1e-7)
    np.testing.assert_allclose(mat.ambient, np.array([50, 50, 0]) / 255, atol=1e-7)
    assert load("test_4_2.xml").materials[0].emissive.tolist() == [1.0, 0.0, 0.0]


def test_default_material_without_color() -> None:
    (mat,) = load("test_1_1.xml").materials
    assert mat == Material()
    np.testing.assert_allclose(mat.diffuse, np.full(3, 200 / 255), atol=1e-7)
    np.testing.assert_allclose(mat.ambient, np.full(3, 50 / 255), atol=1e-7)
    assert mat.specular.tolist() == [0, 0, 0] and mat.emissive.tolist() == [0, 0, 0]
    assert mat.shininess == 0.0 and mat.texture is None
    assert mat.diffuse.dtype == np.float32
    hash(mat)


def test_textures_of_test_4_6() -> None:
    scene = load("test_4_6.xml")
    textures = [m.texture for m in scene.materials]
    assert [t.name for t in textures] == [
        "relva.jpg",
        "cone.jpg",
        "earth.jpg",
        "teapot.jpg",
        "box.jpg",
    ]
    for t in textures:
        assert t.is_absolute() and t.is_file()  # the course ships the textures


def test_test_3_1_curve_and_rotation() -> None:
    scene = load("test_3_1.xml")
    (curve,) = scene.paths
    assert curve.align and curve.period == 10.0 and curve.count == 4
    np.testing.assert_array_equal(curve.points[3], (-4, 10, 0))
    world0 = scene.evaluate(0.0).world[0]
    np.testing.assert_allclose(world0[:3, 3], (0, 0, 4), atol=1e-6)  # first control point
    # after 0.75 s the root group has turned a quarter (period 3 s) about Y
    np.testing.assert_allclose(curve.parent_matrix(0.75), rot_y(90), atol=1e-6)
    w = scene.evaluate(0.75).world[0]
    p = curve.position(0.075)
    np.testing.assert_allclose(w[:3, 3], (rot_y(90)[:3, :3] @ p), atol=1e-5)
    # the teapot's 3x3 is an orthonormal frame times the 0.5 scale
    m = w[:3, :3] / 0.5
    np.testing.assert_allclose(m @ m.T, np.eye(3), atol=1e-5)
    assert np.linalg.det(m) == pytest.approx(1.0, abs=1e-5)
    # one full period of both animations later the frame repeats (lcm(3, 10) = 30 s)
    np.testing.assert_allclose(scene.evaluate(30.75).world, scene.evaluate(0.75).world,
                               atol=1e-4)


def test_check_files_reports_missing_model() -> None:
    path = REFERENCE / "phase2" / "test_2_1.xml"
    with pytest.raises(SceneError) as info:
        load_scene(path)
    message = str(info.value)
    assert re.match(rf"^{re.escape(str(path))}:15: model file not found: ", message)
    assert str(path.parent.resolve() / "box_2_3.3d") in message


def test_check_files_passes_with_the_files_present(tmp_path: Path) -> None:
    for scene_path in SCENES:
        dest = tmp_path / scene_path.parent.name
        dest.mkdir(exist_ok=True)
        shutil.copy(scene_path, dest)
        for f in load_scene(scene_path, check_files=False).model_files:
            (dest / f.name).write_text("")
        for jpg in scene_path.parent.glob("*.jpg"):
            shutil.copy(jpg, dest)
        scene = load_scene(dest / scene_path.name)  # check_files=True
        assert scene.instance_count == EXPECTED[scene_path.name][0]
        assert all(f.is_file() for f in scene.model_files)
