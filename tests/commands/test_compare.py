"""``vkengine compare``: the measures, the window-frame crop, the side-by-side picture, and
the command as a user runs it (subprocess), on synthetic images and the course's scenes."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from helpers.reference import SCENES, prepare_scene
from helpers.scenes import colour, model, scene_file
from PIL import Image

import vkengine
from vkengine.commands.compare import client_area, compare, heat_map, side_by_side_image
from vkengine.errors import EngineError

pytestmark = pytest.mark.vulkan

LIGHT = '<light type="directional" dirx="0" diry="0" dirz="1"/>'


def run_compare(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-W", "error::RuntimeWarning", "-m", "vkengine",
                           "compare", *args], capture_output=True, text=True, timeout=180)


def framed(client: np.ndarray, left: int = 1) -> np.ndarray:
    """A window screenshot around ``client`` (H, W, 3): title bar 31 rows, 1-px border."""
    h, w = client.shape[:2]
    shot = np.full((h + 32, w + left + 1, 3), 47, dtype=np.uint8)
    shot[:31] = (255, 222, 188)
    shot[31:31 + h, left:left + w] = client
    return shot


def save(path: Path, rgb: np.ndarray) -> Path:
    Image.fromarray(rgb).save(path)
    return path


def two_objects(tmp: Path, box_x: float = 0.9) -> Path:
    """A sphere on the left and a box on the right, in two top-level groups."""
    body = ('<group><transform><translate x="-0.9" y="0" z="0"/><scale x="0.6" y="0.6" '
            f'z="0.6"/></transform>{model("sphere.3d", colour(diffuse="255 255 255"))}</group>'
            f'<group><transform><translate x="{box_x}" y="0" z="0"/></transform>'
            f'{model("box.3d", colour(diffuse="255 255 255"))}</group>')
    path = scene_file(tmp, body, LIGHT)
    return path.rename(tmp / f"two_{box_x}.xml")


# -- the measures ---------------------------------------------------------------------------------

def test_identical_images_compare_perfectly() -> None:
    img = np.zeros((40, 50, 3), np.uint8)
    img[10:30, 10:20] = 200
    assert compare(img, img) == (0.0, 1.0)


def test_mae_and_iou_see_a_moved_square() -> None:
    a = np.zeros((60, 60, 3), np.uint8)
    b = a.copy()
    a[10:30, 10:30] = 255
    b[10:30, 30:50] = 255
    mae, iou = compare(a, b)
    assert mae > 20 and iou < 0.3


def test_client_area_crops_a_window_screenshot() -> None:
    client = np.random.default_rng(0).integers(0, 256, (20, 30, 3), dtype=np.uint8)
    for left in (1, 0):   # some course screenshots lack the left border
        area, what = client_area(framed(client, left), 30, 20)
        assert (area == client).all() and "window screenshot" in what
    area, what = client_area(client, 30, 20)
    assert (area == client).all() and what == "30x20"
    with pytest.raises(EngineError, match="neither the render's 30x20"):
        client_area(np.zeros((100, 100, 3), np.uint8), 30, 20)


def test_heat_map_scale() -> None:
    a = np.zeros((2, 2, 3), np.uint8)
    b = a.copy()
    b[0, 0] = 255
    heat = heat_map(a, b)
    assert (heat[1, 1] == 0).all() and (heat[0, 0] == 255).all()
    picture = side_by_side_image(a, b)
    assert picture.shape[1] == 3 * 2 + 2 * 4 and picture.dtype == np.uint8


# -- the command: two images ---------------------------------------------------------------

def test_cli_two_images_pass_with_the_frame_cropped(tmp_path: Path) -> None:
    path = scene_file(tmp_path, model("sphere.3d"), LIGHT)
    img = vkengine.render(path)[..., :3]
    render = save(tmp_path / "render.png", img)
    shot = save(tmp_path / "shot.png", framed(img))
    done = run_compare(str(render), str(shot), "--json")
    assert done.returncode == 0, done.stderr
    result = json.loads(done.stdout)
    assert result["mae"] == 0 and result["iou"] == 1 and result["passed"] is True
    assert result["reference_area"].startswith("window screenshot 130x160, client 128x128")


def test_cli_two_images_fail_with_a_difference_picture(tmp_path: Path) -> None:
    img = np.zeros((64, 64, 3), np.uint8)
    img[20:40, 10:30] = 220
    other = np.roll(img, 20, axis=1)
    out = tmp_path / "diff.png"
    done = run_compare(str(save(tmp_path / "a.png", img)), str(save(tmp_path / "b.png", other)),
                       "--out", str(out))
    assert done.returncode == 1, done.stderr
    assert "FAIL" in done.stdout and "MAE" in done.stdout and "IoU" in done.stdout
    with Image.open(out) as im:
        picture = np.asarray(im)
    assert picture.shape == (16 + 64, 3 * 64 + 8, 3)
    # Heat map panel: hot where only one image is drawn, black where both agree.
    heat = picture[16:, 2 * (64 + 4):]
    assert heat[30, 15].max() > 200 and heat[30, 35].max() > 200 and heat[5, 5].max() == 0


def test_cli_thresholds_are_options(tmp_path: Path) -> None:
    img = np.zeros((32, 32, 3), np.uint8)
    img[8:24, 8:24] = 200
    other = img.copy()
    other[8:24, 8:12] = 0
    a, b = save(tmp_path / "a.png", img), save(tmp_path / "b.png", other)
    assert run_compare(str(a), str(b)).returncode == 1
    loose = run_compare(str(a), str(b), "--max-mae", "none", "--min-iou", "0.5", "--json")
    assert loose.returncode == 0, loose.stdout + loose.stderr
    assert json.loads(loose.stdout)["max_mae"] is None


@pytest.mark.parametrize(("args", "message"), [
    (["missing.png", "missing2.png"], "missing2.png: file not found"),
    (["a.png", "big.png"], "big.png: the reference is 100x90: neither the render's 32x32"),
    (["a.png", "a.png", "--objects"], "--objects needs a scene"),
])
def test_cli_errors_are_one_line_exit_2(tmp_path: Path, args: list[str], message: str) -> None:
    save(tmp_path / "a.png", np.zeros((32, 32, 3), np.uint8))
    save(tmp_path / "big.png", np.zeros((90, 100, 3), np.uint8))
    done = subprocess.run([sys.executable, "-m", "vkengine", "compare", *args],
                          capture_output=True, text=True, cwd=tmp_path, timeout=60)
    assert done.returncode == 2
    assert message in done.stderr and done.stderr.count("\n") == 1


# -- the command: a scene ------------------------------------------------------------------

def test_cli_objects_point_at_the_model_that_is_off(tmp_path: Path) -> None:
    """The reference has the box moved: its group carries the error, the sphere's none."""
    good = two_objects(tmp_path, 0.9)
    reference = save(tmp_path / "ref.png", vkengine.render(two_objects(tmp_path, 1.1),
                                                            shading="gouraud")[..., :3])
    done = run_compare(str(good), str(reference), "--no-axes", "--objects", "--json")
    assert done.returncode == 1, done.stderr
    objects = json.loads(done.stdout)["objects"]
    assert [o["label"].split(": ")[1] for o in objects] == ["sphere.3d", "box.3d"]
    sphere, box = objects
    assert sphere["mae"] < 0.5 and box["mae"] > 5 * max(sphere["mae"], 0.1)
    assert sphere["pixels"] > 0 and box["pixels"] > 0
    text = run_compare(str(good), str(reference), "--no-axes", "--objects").stdout
    assert "box.3d   <- largest error" in text


def test_cli_scene_without_a_reference_is_one_line(tmp_path: Path) -> None:
    done = run_compare(str(two_objects(tmp_path)), str(tmp_path / "none.png"))
    assert done.returncode == 2 and "none.png: file not found" in done.stderr


@pytest.mark.parametrize("name", ["phase4/test_4_6", "phase2/test_2_4"])
def test_cli_course_scene_matches_its_screenshot(tmp_path: Path, name: str,
                                                 reference: Path) -> None:
    """As the conformance test, through the command: the same figures, pass, a side-by-side
    picture, and one object figure per top-level group of the scene."""
    xml = prepare_scene(reference / f"{name}.xml", tmp_path)
    shot = reference / f"{name}.png"
    out = tmp_path / "diff.png"
    done = run_compare(str(xml), str(shot), "--out", str(out), "--objects", "--json")
    assert done.returncode == 0, done.stdout + done.stderr
    result = json.loads(done.stdout)
    img = vkengine.render(xml, axes=True, shading="gouraud")
    ref = client_area(np.asarray(Image.open(shot).convert("RGB")), 512, 512)[0]
    mae, iou = compare(img, ref)
    assert (result["mae"], result["iou"]) == (round(mae, 4), round(iou, 5))
    max_mae, min_iou = SCENES[name]
    assert (result["max_mae"], result["min_iou"]) == (max_mae, min_iou)
    groups = 5 if name.endswith("4_6") else 7
    assert len(result["objects"]) == groups
    assert all(o["pixels"] > 1000 for o in result["objects"])
    with Image.open(out) as im:
        assert im.size == (3 * 512 + 8, 16 + ref.shape[0])


def test_cli_wireframe_scene_objects(tmp_path: Path, reference: Path) -> None:
    """An unlit (wireframe) scene still gets its object regions (filled, from colour ids)."""
    xml = prepare_scene(reference / "phase2/test_2_2.xml", tmp_path)
    done = run_compare(str(xml), str(reference / "phase2/test_2_2.png"), "--objects", "--json")
    assert done.returncode == 0, done.stdout + done.stderr
    objects = json.loads(done.stdout)["objects"]
    assert len(objects) >= 2 and all(o["pixels"] > 0 for o in objects)
