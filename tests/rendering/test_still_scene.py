"""A scene without animation, seen from an unchanged camera, keeps its frame's draws.

``SceneRenderer.prepare`` skips evaluating, culling and writing the per-draw data of a
still scene when the frame in flight last drew it from the same camera; a camera move
rewrites them in every frame slot.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from helpers.reference import prepare_scene

from vkengine.rendering.offscreen import OffscreenRenderer
from vkengine.rendering.renderer import RenderOptions, SceneRenderer
from vkengine.scene import load_scene

pytestmark = pytest.mark.vulkan


def _count_writes(monkeypatch) -> list[int]:
    calls: list[int] = []
    real = SceneRenderer._write_draws

    def counting(self, *args: object) -> None:
        calls.append(1)
        real(self, *args)

    monkeypatch.setattr(SceneRenderer, "_write_draws", counting)
    return calls


def test_still_scene_is_written_once_per_slot_and_again_after_a_move(
        reference: Path, gpu, tmp_path: Path, monkeypatch) -> None:
    scene = load_scene(prepare_scene(reference / "phase4" / "test_4_6.xml", tmp_path))
    assert not scene.animated
    opts = RenderOptions(shading="gouraud", samples=1, gpu_culling=False)
    with OffscreenRenderer(gpu, scene, 128, 128, opts) as fresh:
        # The camera turned a little about the scene: some objects leave the view.
        turn = np.eye(4)
        c, s = np.cos(0.6), np.sin(0.6)
        turn[0, 0], turn[0, 2], turn[2, 0], turn[2, 2] = c, s, -s, c
        moved_view = fresh.view @ turn
        fresh.view = moved_view
        expected = fresh.draw(0.0, read=True)
    calls = _count_writes(monkeypatch)
    with OffscreenRenderer(gpu, scene, 128, 128, opts) as off:
        slots = len(off.renderer.slots)
        first = [off.draw(i / 60, read=True) for i in range(3 * slots)]
        assert len(calls) == slots           # once per slot, never again while still
        assert all(np.array_equal(img, first[0]) for img in first)
        off.view = moved_view
        after = [off.draw(1 + i / 60, read=True) for i in range(2 * slots)]
        assert len(calls) == 2 * slots       # each slot rewrote its draws once
    assert not np.array_equal(expected, first[0])
    for img in after:
        assert np.array_equal(img, expected)


def test_animated_scene_is_written_every_frame(gpu, tmp_path: Path, monkeypatch) -> None:
    from generator import box, write_model

    write_model(tmp_path / "b.3d", box(1, 1))
    xml = tmp_path / "spin.xml"
    xml.write_text('<world><window width="64" height="64"/><camera><position x="0" y="2" '
                   'z="4"/><lookAt x="0" y="0" z="0"/></camera><lights><light '
                   'type="directional" dirx="1" diry="1" dirz="1"/></lights><group>'
                   '<transform><rotate time="4" x="0" y="1" z="0"/></transform><models>'
                   '<model file="b.3d"/></models></group></world>')
    scene = load_scene(xml)
    assert scene.animated
    calls = _count_writes(monkeypatch)
    with OffscreenRenderer(gpu, scene, 64, 64, RenderOptions(samples=1,
                                                             gpu_culling=False)) as off:
        frames = [off.draw(i / 4, read=True) for i in range(4)]
    assert len(calls) == 4
    assert not np.array_equal(frames[0], frames[1])
