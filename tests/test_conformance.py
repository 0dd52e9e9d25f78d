"""The course's reference scenes, rendered and compared with the course's screenshots.

Each model a scene names is generated with the project's generator from the command in
the XML comment next to it; the render (``--axes --shading gouraud`` at the window size)
is compared with the screenshot's 512x512 client area after a Gaussian blur.
"""

from __future__ import annotations

import re
import shutil
from pathlib import Path

import numpy as np
import pytest
from conftest import ARTIFACTS, REFERENCE
from PIL import Image

from generator.cli import main as generator_main
from vkengine.compare import compare, crop_client, side_by_side

# scene -> (max MAE, min IoU); lit untextured 3 / 0.98, textured 6 / 0.98, wireframe 0.9.
LIT, TEXTURED, WIRE = (3.0, 0.98), (6.0, 0.98), (None, 0.9)
SCENES = {
    "phase1/test_1_1": WIRE, "phase1/test_1_3": WIRE, "phase1/test_1_4": WIRE,
    "phase1/test_1_5": WIRE, "phase2/test_2_1": WIRE, "phase2/test_2_2": WIRE,
    "phase2/test_2_4": WIRE, "phase3/test_3_2": WIRE, "phase4/test_4_1": LIT,
    "phase4/test_4_2": LIT, "phase4/test_4_3": LIT, "phase4/test_4_4": LIT,
    "phase4/test_4_6": TEXTURED,
}
# test_1_3.png was captured with the camera at (3, 2, 1), not the XML's (3, -2, 1): it shows
# the sphere's north-pole fan and the axes as seen from above, and with y = 2 our render
# matches it to MAE 0.01. The scene is compared with that camera, and a separate test
# checks that the XML as written does not match (so the override hides no bug).
SCREENSHOT_CAMERA = {"phase1/test_1_3": ('<position x="3" y="-2" z="1" />',
                                         '<position x="3" y="2" z="1" />')}
COMMAND = re.compile(r"<!--\s*generator\s+([^>]*?)\s*-->")
# Every test here reads ../shared/reference: skipped (or failed, under
# VKENGINE_REQUIRE_REFERENCE=1) with the reason when it is missing.
pytestmark = pytest.mark.usefixtures("reference")


def prepare_scene(xml: Path, workdir: Path, replace: tuple[str, str] | None = None) -> Path:
    """Copy ``xml`` (and its textures) to ``workdir`` and generate the models it names."""
    workdir.mkdir(parents=True, exist_ok=True)
    text = xml.read_text()
    if replace is not None:
        assert replace[0] in text
        text = text.replace(*replace)
    for f in xml.parent.iterdir():
        if f.suffix.lower() in (".jpg", ".png") and f.stem != xml.stem:
            shutil.copy(f, workdir / f.name)
    shutil.copy(REFERENCE / "teapot.patch", workdir / "teapot.patch")
    for cmd in COMMAND.findall(text):
        argv = cmd.split()
        if argv[0].replace(".", "").isdigit():   # "generator 2 3 box_2_3.3d": the box
            argv = ["box", *argv]
        if argv[0] == "patch":
            argv[1] = str(workdir / Path(argv[1]).name)
        argv[-1] = str(workdir / argv[-1])
        if not Path(argv[-1]).exists():
            assert generator_main(argv) == 0, argv
    out = workdir / xml.name
    out.write_text(text)
    return out


@pytest.mark.parametrize("name", list(SCENES))
def test_matches_course_screenshot(name: str, tmp_path: Path) -> None:
    xml = REFERENCE / f"{name}.xml"
    mae, iou, img, ref = render_and_compare(xml, tmp_path, SCREENSHOT_CAMERA.get(name))
    max_mae, min_iou = SCENES[name]
    ok = (max_mae is None or mae <= max_mae) and iou >= min_iou
    if not ok:
        side_by_side(ARTIFACTS / f"{Path(name).name}_render_reference_diff.png", img, ref)
    assert ok, f"{name}: MAE {mae:.2f} (max {max_mae}), IoU {iou:.4f} (min {min_iou})"


def render_and_compare(xml: Path, workdir: Path, replace: tuple[str, str] | None = None
                       ) -> tuple[float, float, np.ndarray, np.ndarray]:
    import vkengine

    scene = prepare_scene(xml, workdir, replace)
    img = vkengine.render(scene, axes=True, shading="gouraud")
    ref = crop_client(np.asarray(Image.open(xml.with_suffix(".png")).convert("RGB")), 512, 512)
    mae, iou = compare(img, ref)
    return mae, iou, img, ref


def test_screenshot_1_3_is_of_another_camera(tmp_path: Path) -> None:
    """As written (camera below the sphere) the XML does not give the screenshot."""
    _, iou, _, _ = render_and_compare(REFERENCE / "phase1/test_1_3.xml", tmp_path)
    assert iou < 0.8
