"""Models and textures in the group's own asset folder (issue 30, the survey of other groups'
repositories, engineer g item 12): a scene names ``sphere.3d`` and the file lies in ``../3d/``
(or ``../textures/``, ...); it is found there by its base name, nearest first, with a
warning; equally near candidates, a folder too far up or above a ``.git`` are not used; and
a batch still refuses a file so found outside the group's folder. Pictures are saved in
tests/_artifacts/asset_folders/."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from conftest import ARTIFACTS
from helpers.scenes import CAMERA, render_saved
from PIL import Image

from generator import box, sphere, write_model
from vkengine.commands.cli import main
from vkengine.errors import SceneError
from vkengine.scene import load_scene

pytestmark = pytest.mark.vulkan

SHOTS = ARTIFACTS / "asset_folders"
LIGHT = '<lights><light type="directional" dirx="0" diry="0" dirz="1"/></lights>'


def scene(folder: Path, body: str, name: str = "scene.xml") -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / name
    path.write_text(f'<world><window width="64" height="64"/>{CAMERA}{LIGHT}'
                    f"<group><models>{body}</models></group></world>")
    return path


def model_at(path: Path) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    write_model(path, sphere(1, 32, 16))
    return path


def render(path: Path, shot: str) -> np.ndarray:
    return render_saved(path, SHOTS, shot)[..., :3].astype(int)


def test_a_model_in_the_groups_3d_folder_is_found_and_drawn(tmp_path: Path) -> None:
    group = tmp_path / "grupo7"
    found = model_at(group / "3d" / "sphere.3d")
    path = scene(group / "scenes", '<model file="sphere.3d"/>')
    loaded = load_scene(path)
    assert found.resolve() in loaded.file_lines
    used = [w for w in loaded.warnings if "asset folder" in w]
    assert len(used) == 1, loaded.warnings
    assert ('model file "sphere.3d" not found beside the scene; using "../3d/sphere.3d" '
            "(its group's asset folder)") in used[0]
    img = render(path, "sphere_from_3d")
    model_at(group / "scenes" / "sphere.3d")           # the same sphere beside the scene
    beside = render(path, "sphere_beside")
    assert (img.sum(axis=2) > 30).sum() > 500          # the sphere is drawn, lit
    assert np.array_equal(img, beside)


def test_a_texture_in_textures_above_and_a_case_difference(tmp_path: Path) -> None:
    group = tmp_path / "g"
    model_at(group / "scenes" / "sphere.3d")
    tex = group / "Textures" / "earth.png"
    tex.parent.mkdir(parents=True)
    Image.fromarray(np.full((4, 4, 3), (0, 200, 0), dtype=np.uint8)).save(tex)
    path = scene(group / "scenes",
                 '<model file="sphere.3d"><texture file="textures/Earth.png"/></model>')
    loaded = load_scene(path)
    assert tex.resolve() in loaded.file_lines
    assert any('using "../Textures/earth.png"' in w for w in loaded.warnings), loaded.warnings
    img = render(path, "texture_from_textures")
    r, g, b = img[32, 32]
    assert g > 100 and r < 40 and b < 40               # the green texture at the centre


def test_the_nearest_folder_wins_and_equal_candidates_are_refused(tmp_path: Path) -> None:
    group = tmp_path / "g"
    near = model_at(group / "scenes" / "models" / "sphere.3d")
    model_at(group / "3d" / "sphere.3d")                 # one level further: not used
    path = scene(group / "scenes", '<model file="sphere.3d"/>')
    assert near.resolve() in load_scene(path).file_lines
    model_at(group / "scenes" / "shapes" / "sphere.3d")  # now two equally near
    with pytest.raises(SceneError) as err:
        load_scene(path)
    text = str(err.value)
    assert "model file not found" in text and "2 equally near files" in text
    assert "models/sphere.3d" in text and "shapes/sphere.3d" in text
    assert "\n" not in text


def test_no_further_than_three_folders_up(tmp_path: Path) -> None:
    root = tmp_path / "a"
    model_at(root / "3d" / "sphere.3d")
    three = scene(root / "b" / "c" / "d", '<model file="sphere.3d"/>')
    assert (root / "3d" / "sphere.3d").resolve() in load_scene(three).file_lines
    four = scene(root / "b" / "c" / "d" / "e", '<model file="sphere.3d"/>')
    with pytest.raises(SceneError, match="model file not found"):
        load_scene(four)


def test_a_repository_root_is_the_last_folder_looked_in(tmp_path: Path) -> None:
    model_at(tmp_path / "models" / "sphere.3d")          # above the repository: not used
    repo = tmp_path / "repo"
    (repo / ".git").mkdir(parents=True)
    path = scene(repo / "scenes", '<model file="sphere.3d"/>')
    with pytest.raises(SceneError, match="model file not found"):
        load_scene(path)
    inside = model_at(repo / "gerador" / "sphere.3d")    # in the repository root: used
    assert inside.resolve() in load_scene(path).file_lines


def test_a_batch_refuses_a_match_outside_the_group(tmp_path: Path, capsys) -> None:
    subs = tmp_path / "subs"
    model_at(subs / "models" / "sphere.3d")              # beside the groups, not in one
    (subs / "g2").mkdir(parents=True)
    write_model(subs / "g2" / "box.3d", box(1, 1))
    scene(subs / "g1" / "scenes", '<model file="sphere.3d"/>')
    scene(subs / "g2", '<model file="box.3d"/>')
    out = tmp_path / "out"
    code = main(["batch", str(subs), "--out", str(out)])
    done = capsys.readouterr()
    err = done.out + done.err
    assert code != 0
    assert "is outside the scene's tree" in err and "not read" in err, err
    assert "models/sphere.3d" in err
    assert (out / "g2" / "scene.png").exists() or any(out.rglob("*.png"))
    assert not any("g1" in str(p) for p in out.rglob("*.png"))
