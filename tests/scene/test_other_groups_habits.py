"""Scene habits found in other groups' course scenes (issue 30, engineer g's survey, items
2, 3, 6, 8, 9, 10, 11): each rule has a small scene of the same shape as theirs, loaded and,
where the picture changes, rendered under the validation layer and compared with the same
scene written in today's syntax (the pictures are saved in
tests/_artifacts/other_groups_habits/)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from conftest import ARTIFACTS
from helpers.scenes import CAMERA, render_saved, scene_file

from vkengine.errors import SceneError
from vkengine.scene import load_scene

pytestmark = pytest.mark.cpu

SHOTS = ARTIFACTS / "other_groups_habits"
FRONT = '<light type="directional" dirx="0" diry="0" dirz="1"/>'
BOX = '<models><model file="box.3d"/></models>'


def render(path: Path, shot: str) -> np.ndarray:
    return render_saved(path, SHOTS, shot)[..., :3].astype(int)


def warned(path: Path, text: str) -> bool:
    return any(text in w for w in load_scene(path).warnings)


def write(tmp: Path, xml: str, name: str) -> Path:
    """``xml`` as ``tmp/name``, next to scene_file's models (written by a first call)."""
    scene_file(tmp, BOX)
    path = tmp / name
    path.write_text(xml)
    return path


def centre(img: np.ndarray) -> np.ndarray:
    h, w = img.shape[:2]
    return img[h // 2, w // 2]


# (2) <model> directly inside <group> (JoseFilipeFerreira 2019/20)

@pytest.mark.vulkan
def test_a_model_directly_in_a_group_is_drawn_as_if_in_models(tmp_path: Path) -> None:
    meant = render(scene_file(tmp_path, BOX, FRONT), "models_meant")
    path = scene_file(tmp_path, '<model file="box.3d"/><model file="sphere.3d"/>', FRONT)
    bare = render(path, "models_bare")
    assert centre(meant).sum() > 100        # the box is drawn, lit
    assert warned(path, "directly in <group>, without <models>: read as if inside <models>")
    assert len(load_scene(path).model_files) == 2    # both of the run, in one <models>
    # the sphere (radius 1) is drawn too: wider than the box alone
    assert (bare.sum(axis=2) > 30).sum() > (meant.sum(axis=2) > 30).sum()
    assert np.array_equal(render(scene_file(tmp_path, '<model file="box.3d"/>', FRONT),
                                 "models_bare_box"), meant)


@pytest.mark.vulkan
def test_a_scene_whose_every_model_is_ignored_says_so(tmp_path: Path) -> None:
    path = scene_file(tmp_path, '<modles><model file="box.3d"/></modles>', FRONT)
    img = render(path, "nothing_drawn")
    assert img.max() == 0
    assert warned(path, "none of the scene's 1 <model>s is drawn")
    drawn = scene_file(tmp_path, BOX, FRONT)
    assert not warned(drawn, "is drawn")


# (3) <models> directly in the root (Seriyin 2016/17)

@pytest.mark.vulkan
def test_models_directly_in_the_root_are_a_group(tmp_path: Path) -> None:
    meant = render(scene_file(tmp_path, BOX, FRONT), "root_meant")
    root = write(tmp_path, f'<world><window width="128" height="128"/>{CAMERA}<lights>{FRONT}'
                 f"</lights>{BOX}</world>", "root.xml")
    assert np.array_equal(render(root, "root_models"), meant)
    assert warned(root, "<models> directly in <world>, outside any <group>")
    old = write(tmp_path, f"<scene>{BOX}</scene>", "old.xml")
    assert len(load_scene(old).instance_model) == 1   # Seriyin's box.xml


# (6) <lights> inside a <group> (TiagoFraga 2016/17, lxpnh98 2018/19)

@pytest.mark.vulkan
def test_lights_in_a_group_are_placed_by_its_transform(tmp_path: Path) -> None:
    group = ('<group><transform><translate x="0" y="0" z="3"/><rotate angle="180" y="1"/>'
             '</transform><lights><light type="point" posx="0" posy="0" posz="0"/>'
             '<light type="directional" dirx="0" diry="0" dirz="-1"/>'
             '<light type="spot" posx="0" posy="0" posz="1" dirx="0" diry="0" dirz="1" '
             'cutoff="30"/></lights></group>')
    path = scene_file(tmp_path, f'<models><model file="sphere.3d"/></models>{group}')
    point, sun, spot = load_scene(path).lights
    assert np.allclose(point.position, [0, 0, 3])
    assert np.allclose(sun.direction, [0, 0, 1], atol=1e-6)
    assert np.allclose(spot.position, [0, 0, 2], atol=1e-6)
    assert np.allclose(spot.direction, [0, 0, -1], atol=1e-6)
    assert warned(path, "its lights are placed by the group's transform")
    # only the point light, at the origin (inside the sphere) or moved in front of it
    inside = scene_file(tmp_path, '<models><model file="sphere.3d"/></models><group><lights>'
                        '<light type="point" posx="0" posy="0" posz="0"/></lights></group>')
    assert centre(render(inside, "group_light_inside")).sum() <= 150   # ambient only
    moved = scene_file(tmp_path, '<models><model file="sphere.3d"/></models><group>'
                       '<transform><translate z="3"/></transform><lights><light type="point" '
                       'posx="0" posy="0" posz="0"/></lights></group>')
    assert centre(render(moved, "group_light_moved")).sum() > 300


def test_a_bare_light_in_a_group_is_one_of_its_lights(tmp_path: Path) -> None:
    path = scene_file(tmp_path, BOX + '<group><transform><translate y="2"/></transform>'
                      '<light type="POINT" posX="1" posY="0" posZ="0"/></group>')
    assert np.allclose(load_scene(path).lights[0].position, [1, 2, 0])


def test_a_light_in_an_animated_group_is_placed_at_time_zero(tmp_path: Path) -> None:
    path = scene_file(tmp_path, BOX + '<group><transform><rotate time="10" y="1"/><translate '
                      'x="2"/></transform><lights><light type="point" posx="0" posy="0" '
                      'posz="0"/></lights></group>')
    assert np.allclose(load_scene(path).lights[0].position, [2, 0, 0])
    assert warned(path, "at time 0 (they do not follow its animation)")


# (8) light spellings of 2016/17 (MiguelSilva, Seriyin)

@pytest.mark.vulkan
def test_dir_lights_spot_dx_and_global_lights(tmp_path: Path) -> None:
    path = write(tmp_path, '<scene><global_lights><light type="DIR" posX="0" posY="0" '
                 'posZ="1"/><light type="SpotLight" posX="0" posY="10" posZ="0" dX="0" '
                 'dY="-1" dZ="0" cutOff="45"/></global_lights><group><models>'
                 '<model file="box.3d"/></models></group></scene>', "lights.xml")
    sun, spot = load_scene(path).lights
    assert sun.kind == "directional" and np.allclose(sun.direction, [0, 0, 1])
    assert spot.kind == "spot" and np.allclose(spot.direction, [0, -1, 0])
    assert spot.cutoff == 45
    today = write(tmp_path, f'<world><window width="128" height="128"/>{CAMERA}<lights>'
                  f"{FRONT}</lights><group>{BOX}</group></world>", "today.xml")
    old = write(tmp_path, f'<scene><window width="128" height="128"/>{CAMERA}<lights>'
                '<light type="dir" posX="0" posY="0" posZ="1"/></lights>'
                f"<group>{BOX}</group></scene>", "dir.xml")
    assert np.array_equal(render(old, "dir_light"), render(today, "dir_today"))


# (9) hexadecimal colours on <model> (1Plus0NE 2025/26, JoseFilipeFerreira 2019/20)

@pytest.mark.vulkan
def test_hex_colour_attributes_are_the_models_colours(tmp_path: Path) -> None:
    meant = render(scene_file(tmp_path, '<models><model file="box.3d"><color><diffuse R="253" '
                              'G="184" B="19"/><emissive R="34" G="34" B="34"/></color>'
                              "</model></models>", FRONT), "hex_meant")
    hexed = scene_file(tmp_path, '<models><model file="box.3d" color="#FDB813" emis="#222"/>'
                       "</models>", FRONT)
    img = render(hexed, "hex")
    assert np.array_equal(img, meant)
    r, g, b = centre(img)
    assert r >= g > b + 100               # #FDB813, a yellow, not the default grey
    diff = scene_file(tmp_path, '<models><model file="box.3d" diff="#0000FF"/></models>', FRONT)
    r, g, b = centre(render(diff, "hex_diff"))
    assert b > 200 and r == g <= 60      # blue, over the default ambient 50


@pytest.mark.vulkan
def test_diff_wins_over_colour_and_the_alpha_is_not_drawn(tmp_path: Path) -> None:
    meant = render(scene_file(tmp_path, '<models><model file="box.3d"><color><diffuse R="0" '
                              'G="255" B="0"/></color></model></models>', FRONT), "hex_green")
    path = scene_file(tmp_path, '<models><model file="box.3d" colour="#FF0000" '
                      'diff="#00FF00AA"/></models>', FRONT)
    assert np.array_equal(render(path, "hex_diff_alpha"), meant)
    assert warned(path, 'unknown attribute "colour" on <model>')   # said, not drawn


# (10) <rotate time="0"> (JoseFilipeFerreira 2019/20)

@pytest.mark.vulkan
def test_rotate_time_zero_is_a_static_rotate(tmp_path: Path) -> None:
    static = render(scene_file(tmp_path, '<transform><rotate angle="45" y="1"/></transform>'
                               + BOX, FRONT), "rotate_static")
    path = scene_file(tmp_path, '<transform><rotate angle="45" time="0" y="1"/></transform>'
                      + BOX, FRONT)
    assert np.array_equal(render(path, "rotate_time0"), static)
    assert warned(path, 'time="0": a static rotate by angle 45')
    assert not load_scene(path).animated


# (11) absolute paths from the author's machine (PauloPinto2146, Qu4tro)

@pytest.mark.vulkan
def test_a_missing_absolute_path_is_found_by_its_trailing_names(tmp_path: Path) -> None:
    meant = render(scene_file(tmp_path, BOX, FRONT), "author_meant")
    (tmp_path / "gerador").mkdir()
    (tmp_path / "gerador" / "box.3d").write_bytes((tmp_path / "box.3d").read_bytes())
    for raw in (r"C:\Users\paapm\OneDrive\GitHub\gerador\box.3d",
                "/home/quatro/OCurso/CG/gerador/box.3d"):
        path = scene_file(tmp_path, f'<models><model file="{raw}"/></models>', FRONT)
        scene = load_scene(path)
        # the longest suffix first: gerador/box.3d, not the box.3d beside the scene
        assert scene.model_files == [tmp_path / "gerador" / "box.3d"]
        assert warned(path, 'using "gerador/box.3d" in the scene\'s folder')
        assert np.array_equal(render(path, "author_path"), meant)
    missing = scene_file(tmp_path, '<models><model file="/home/x/models/cone.3d"/></models>')
    try:
        load_scene(missing)
    except SceneError as err:
        assert "model file not found: /home/x/models/cone.3d" in str(err)
    else:
        raise AssertionError("a missing file was not refused")
