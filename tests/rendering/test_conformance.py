"""The course's reference scenes, rendered and compared with the course's screenshots.

Each model a scene names is generated with the project's generator from the command in
the XML comment next to it; the render (``--axes --shading gouraud`` at the window size)
is compared with the screenshot's 512x512 client area after a Gaussian blur.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from conftest import ARTIFACTS, REFERENCE
from helpers.reference import SCENES, prepare_scene
from PIL import Image

from vkengine.commands.compare import compare, crop_client, side_by_side

# test_1_3.png was captured with the camera at (3, 2, 1), not the XML's (3, -2, 1): it shows
# the sphere's north-pole fan and the axes as seen from above, and with y = 2 our render
# matches it to MAE 0.01. The scene is compared with that camera, and a separate test
# checks that the XML as written does not match (so the override hides no bug).
SCREENSHOT_CAMERA = {"phase1/test_1_3": ('<position x="3" y="-2" z="1" />',
                                         '<position x="3" y="2" z="1" />')}
# Every test here reads ../shared/reference: skipped (or failed, under
# VKENGINE_REQUIRE_REFERENCE=1) with the reason when it is missing.
pytestmark = [pytest.mark.vulkan, pytest.mark.usefixtures('reference')]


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
