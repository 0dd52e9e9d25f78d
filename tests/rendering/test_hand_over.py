"""Handing a render pass to lavapipe's rasterisers in parts (vkengine/rendering/record.py).

On a CPU device the recorder writes timestamps inside the render pass, every ~1/8 of the
frame's triangles, splitting an instanced draw at instance boundaries where it must: each
one makes lavapipe rasterise what it has binned while it bins the rest. The draws, their
order and so the pictures stay the same; the speed is measured by benchmarks/bench_frame.py
(``--env off:VKENGINE_PASS_PARTS=1``), not here. A window hands over only a dense pass
(``WINDOW_DENSITY`` triangles per pixel; sparse ones measured slower there).
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest
from PIL import Image as PILImage

from generator import plane, sphere, write_model
from vkengine.gpu.vk import vk
from vkengine.rendering.record import (
    DEFAULT_PARTS,
    HAND_OVER_QUERIES,
    MIN_PART_TRIANGLES,
    PARTS_VAR,
    WINDOW_DENSITY,
    pass_parts,
)

pytestmark = pytest.mark.vulkan


@pytest.fixture(scope="module")
def ctx():
    from vkengine.gpu.context import create_context

    c, _ = create_context(validation=True)
    yield c
    c.destroy()


def crowd_scene(tmp_path: Path, count: int, animated: bool) -> Path:
    """A textured plane and ``count`` spheres of 800 triangles (one batch), lit."""
    tmp_path.mkdir(parents=True, exist_ok=True)
    write_model(tmp_path / "s.3d", sphere(1.0, 20, 20))
    write_model(tmp_path / "p.3d", plane(40.0, 4))
    rgb = np.random.default_rng(3).integers(0, 255, (64, 64, 3), dtype=np.uint8)
    PILImage.fromarray(rgb).save(tmp_path / "t.png")
    spin = "<rotate time='7' x='0' y='1' z='0'/>" if animated else ""
    spheres = "".join(
        f"<group><transform><translate x='{(i % 10) * 3 - 13.5}' y='1' "
        f"z='{(i // 10) * 3 - 13.5}'/>{spin}</transform><models><model file='s.3d'>"
        f"<texture file='t.png'/></model></models></group>" for i in range(count))
    path = tmp_path / "scene.xml"
    path.write_text(
        "<world><window width='160' height='120'/><camera><position x='0' y='12' z='18'/>"
        "<lookAt x='0' y='0' z='0'/></camera><lights><light type='point' posx='0' posy='9' "
        "posz='9'/></lights><group><models><model file='p.3d'><texture file='t.png'/>"
        f"</model></models></group>{spheres}</world>")
    return path


def render(ctx, xml: Path, parts: str, monkeypatch, gpu_culling: bool,
           t: float = 1.5) -> tuple[np.ndarray, int]:
    """The picture at ``t`` with ``VKENGINE_PASS_PARTS=parts``, and how many timestamps
    the last frame's pass wrote."""
    from vkengine.rendering.offscreen import OffscreenRenderer
    from vkengine.rendering.renderer import RenderOptions
    from vkengine.scene import load_scene

    monkeypatch.setenv(PARTS_VAR, parts)
    scene = load_scene(xml)
    opts = RenderOptions(gpu_culling=gpu_culling, samples=1)
    with OffscreenRenderer(ctx, scene, scene.width, scene.height, opts) as off:
        off.draw(0.0)
        image = off.draw(t, read=True)
        written = off.renderer.recorder.hand_overs
        assert off.renderer.stats().hand_overs == written   # what --stats prints
        return image, written


@pytest.mark.parametrize("gpu_culling", [False, True], ids=["cpu-path", "gpu-culling"])
def test_the_parts_draw_the_same_picture(ctx, tmp_path: Path, monkeypatch,
                                         gpu_culling: bool) -> None:
    xml = crowd_scene(tmp_path, 100, animated=gpu_culling)
    whole, none = render(ctx, xml, "1", monkeypatch, gpu_culling)
    parted, written = render(ctx, xml, "8", monkeypatch, gpu_culling)
    assert none == 0
    # 80,000 triangles in 8 parts: 7 hand-overs, one of them inside the spheres' draw.
    assert written == 7
    assert np.array_equal(whole, parted)
    assert (whole[..., :3].max(axis=-1) > 0).mean() > 0.5   # the plane and spheres drawn
    default, written = render(ctx, xml, "", monkeypatch, gpu_culling)   # offscreen: 8 parts
    cpu = ctx.info.kind == vk.VK_PHYSICAL_DEVICE_TYPE_CPU
    assert written == (7 if cpu else 0) and np.array_equal(whole, default)
    many, written = render(ctx, xml, "999", monkeypatch, gpu_culling)   # the most: 33
    assert 7 < written <= HAND_OVER_QUERIES and np.array_equal(whole, many)


def test_offscreen_a_sparse_pass_is_handed_over_too(ctx, tmp_path: Path,
                                                    monkeypatch) -> None:
    # 3,232 triangles at 320x240: a window draws it whole (WINDOW_DENSITY), offscreen it
    # is two parts.
    from vkengine.rendering.offscreen import OffscreenRenderer
    from vkengine.rendering.renderer import RenderOptions
    from vkengine.scene import load_scene

    monkeypatch.delenv(PARTS_VAR, raising=False)
    scene = load_scene(crowd_scene(tmp_path, 4, animated=False))
    with OffscreenRenderer(ctx, scene, 320, 240, RenderOptions(samples=1)) as off:
        off.draw(0.0, read=True)
        cpu = ctx.info.kind == vk.VK_PHYSICAL_DEVICE_TYPE_CPU
        assert off.renderer.recorder.hand_overs == (1 if cpu else 0)


def test_a_small_scene_is_one_part(ctx, tmp_path: Path, monkeypatch) -> None:
    xml = crowd_scene(tmp_path, 2, animated=False)   # 1,632 triangles
    assert MIN_PART_TRIANGLES >= 1632
    _, written = render(ctx, xml, "8", monkeypatch, gpu_culling=False)
    assert written == 0


def test_how_many_parts(ctx, monkeypatch) -> None:
    monkeypatch.delenv(PARTS_VAR, raising=False)
    cpu = ctx.info.kind == vk.VK_PHYSICAL_DEVICE_TYPE_CPU
    assert pass_parts(ctx) == (DEFAULT_PARTS if cpu and ctx.limits.timestamp_bits else 1)
    gpu = dataclasses.replace(ctx, info=dataclasses.replace(
        ctx.info, kind=vk.VK_PHYSICAL_DEVICE_TYPE_DISCRETE_GPU))
    assert pass_parts(gpu) == 1   # a GPU has no use for it
    stamps = dataclasses.replace(ctx, limits=dataclasses.replace(ctx.limits, timestamp_bits=64))
    default = DEFAULT_PARTS if cpu else 1
    for value, want in (("1", 1), ("0", 1), ("5", 5), ("99999", HAND_OVER_QUERIES + 1),
                        ("9" * 5000, HAND_OVER_QUERIES + 1), ("", default), ("x", default),
                        ("²", default), ("-3", default), (" 4", default)):
        monkeypatch.setenv(PARTS_VAR, value)
        assert pass_parts(stamps) == want, value
        # A queue that cannot write timestamps never gets them, whatever the knob says.
        none = dataclasses.replace(ctx, limits=dataclasses.replace(ctx.limits, timestamp_bits=0))
        assert pass_parts(none) == 1


@pytest.mark.window
def test_a_window_hands_over_only_a_dense_pass(tmp_path: Path, xdisplay: str,
                                             monkeypatch) -> None:
    from vkengine.rendering.renderer import RenderOptions
    from vkengine.scene import load_scene
    from vkengine.window import WindowApp, WindowOptions

    monkeypatch.setenv("DISPLAY", xdisplay)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    monkeypatch.delenv(PARTS_VAR, raising=False)
    dense = load_scene(crowd_scene(tmp_path / "dense", 100, animated=False))
    sparse = load_scene(crowd_scene(tmp_path / "sparse", 4, animated=False))
    # 80,032 triangles in 160x120 is dense, 3,232 in 320x240 (0.04 a pixel) is not, though
    # offscreen it is handed over once.
    assert 3232 < WINDOW_DENSITY * 320 * 240 < 80032
    for scene, size, written in ((dense, (160, 120), 7), (sparse, (320, 240), 0)):
        with WindowApp(scene, RenderOptions(),
                       WindowOptions(size=size, present="immediate", visible=False)) as app:
            assert app.draw_frame() and app.draw_frame()
            app.loop.wait_all()
            cpu = app.ctx.info.kind == vk.VK_PHYSICAL_DEVICE_TYPE_CPU
            assert app.renderer.recorder.hand_overs == (written if cpu else 0), size
