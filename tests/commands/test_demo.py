"""The solar-system demo, checked the way a viewer would look at it."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest
from conftest import ROOT

import vkengine
from vkengine.commands.demo import SCENE, ensure_models
from vkengine.scene import load_scene

pytestmark = pytest.mark.cpu

LUMA = np.array([0.299, 0.587, 0.114])


@pytest.fixture(scope="module")
def demo_scene() -> Path:
    ensure_models()
    return SCENE


def with_camera(scene: Path, tmp: Path, eye: np.ndarray, target: np.ndarray,
                up: tuple[float, float, float] | np.ndarray = (0.0, 1.0, 0.0)) -> Path:
    """A copy of the demo scene (next to it, so relative paths hold) seen from ``eye``."""
    text = scene.read_text(encoding="utf-8")
    cam = (f'<camera><position x="{eye[0]}" y="{eye[1]}" z="{eye[2]}"/>'
           f'<lookAt x="{target[0]}" y="{target[1]}" z="{target[2]}"/>'
           f'<up x="{up[0]}" y="{up[1]}" z="{up[2]}"/>'
           '<projection fov="60" near="0.05" far="2000"/></camera>')
    text = re.sub(r"<camera>.*?</camera>", cam, text, count=1, flags=re.DOTALL)
    out = scene.parent / f".test_{tmp.name}.xml"
    out.write_text(text, encoding="utf-8")
    return out


def components(mask: np.ndarray) -> list[np.ndarray]:
    """8-connected components of a sparse boolean mask, as (K, 2) arrays of (y, x)."""
    todo = {(int(y), int(x)) for y, x in np.argwhere(mask)}
    out = []
    while todo:
        stack = [todo.pop()]
        comp = []
        while stack:
            y, x = stack.pop()
            comp.append((y, x))
            for dy in (-1, 0, 1):
                for dx in (-1, 0, 1):
                    n = (y + dy, x + dx)
                    if n in todo:
                        todo.remove(n)
                        stack.append(n)
        out.append(np.array(comp))
    return out


def instance_of(scene: object, texture: str) -> int:
    mats = [i for i, m in enumerate(scene.materials)
            if m.texture is not None and m.texture.name == texture]
    return int(np.flatnonzero(np.isin(scene.instance_material, mats))[0])


def project(scene: object, point: np.ndarray, w: int, h: int) -> tuple[float, float]:
    """Pixel (x, y) where the scene camera shows world ``point``."""
    from vkengine.rendering.camera import perspective

    cam = scene.camera
    clip = perspective(cam.fov, w / h, cam.near, cam.far) @ cam.view_matrix() @ np.append(
        point, 1.0)
    ndc = clip[:3] / clip[3]
    return (ndc[0] + 1) * w / 2, (ndc[1] + 1) * h / 2


@pytest.mark.vulkan
def test_default_view_sun_brightest_and_time_moves_planets(demo_scene: Path) -> None:
    a = vkengine.render(demo_scene, time=10.0, size=(960, 540))
    b = vkengine.render(demo_scene, time=14.0, size=(960, 540))
    la = a[..., :3] @ LUMA
    # The Sun (at the origin) is the brightest region: the brightest 2,000 pixels sit
    # where the camera shows the origin.
    sx, sy = project(load_scene(demo_scene), np.zeros(3), 960, 540)
    ys, xs = np.unravel_index(np.argsort(la, axis=None)[-2000:], la.shape)
    assert abs(np.median(xs) - sx) < 30 and abs(np.median(ys) - sy) < 30
    assert la[int(sy) - 10:int(sy) + 10, int(sx) - 10:int(sx) + 10].mean() > 150
    # Four seconds later planets have moved: many pixels changed, but not the whole sky.
    changed = np.abs(a[..., :3].astype(int) - b[..., :3].astype(int)).max(axis=2) > 40
    assert 200 < changed.sum() < 0.2 * changed.size


@pytest.mark.vulkan
def test_top_view_shows_at_least_eight_lit_bodies(demo_scene: Path, tmp_path: Path) -> None:
    xml = with_camera(demo_scene, tmp_path, np.array([0.0, 230.0, 0.01]), np.zeros(3),
                      np.array([0.0, 0.0, -1.0]))
    # The background stars are unlit points, not bodies: leave them out of this count.
    text = xml.read_text(encoding="utf-8")
    text, n = re.subn(r'<model file="models/stars\.3d">.*?</model>', "", text, flags=re.DOTALL)
    assert n == 1
    xml.write_text(text, encoding="utf-8")
    try:
        img = vkengine.render(xml, time=10.0, size=(1920, 1080))
    finally:
        xml.unlink()
    luma = img[..., :3] @ LUMA
    bodies = [c for c in components(luma > 40) if len(c) >= 3]
    assert len(bodies) >= 8, f"{len(bodies)} lit bodies"
    # The brightest of them (most light in all) is the Sun, at the image centre.
    brightest = max(bodies, key=lambda c: luma[c[:, 0], c[:, 1]].sum())
    cy, cx = brightest.mean(axis=0)
    assert abs(cx - 960) < 20 and abs(cy - 540) < 20


@pytest.mark.vulkan
def test_saturn_ring_shows_through_its_gaps(demo_scene: Path, tmp_path: Path) -> None:
    t = 10.0
    scene = load_scene(demo_scene)
    world = scene.evaluate(t).world
    ring = world[instance_of(scene, "saturn_ring.png")].astype(np.float64)
    centre = ring[:3, 3]
    normal = ring[:3, :3] @ np.array([0.0, 1.0, 0.0])
    normal /= np.linalg.norm(normal)
    if normal @ -centre < 0:        # look at the sunlit face
        normal = -normal
    radius = np.linalg.norm(ring[:3, :3] @ np.array([2.3, 0.0, 0.0]))
    eye = centre + normal * radius * 3.0
    side = np.cross(normal, [0.0, 0.0, 1.0])
    xml = with_camera(demo_scene, tmp_path, eye, centre, side / np.linalg.norm(side))
    try:
        img = vkengine.render(xml, time=t, size=(800, 800))
    finally:
        xml.unlink()
    luma = img[..., :3] @ LUMA
    # Along a ray from Saturn's centre outwards: Saturn, ring bands, a transparent gap
    # where the dark sky shows, and ring again.
    # The ring spans 1.2 .. 2.3 Saturn radii; the eye is 3 outer radii above its centre.
    px = 400 / (np.tan(np.radians(30)) * 3.0 * 2.3)    # pixels per Saturn radius
    profile = np.array([luma[400, round(400 + f * px)]
                        for f in np.linspace(1.22, 2.28, 300)])
    lit = np.flatnonzero(profile > 40)
    dark = np.flatnonzero(profile < 15)
    assert lit.size and dark.size, profile
    assert ((dark > lit.min()) & (dark < lit.max())).any(), "a dark gap between lit bands"
    texture = ROOT / "scenes" / "textures" / "saturn_ring.png"
    assert texture.exists()


def test_demo_models_are_remade_when_missing_or_stale(tmp_path: Path) -> None:
    import os

    scene = tmp_path / "mini.xml"
    scene.write_text("<!-- models:\n       models/s.3d   generator sphere 1 6 4 models/s.3d\n"
                     "-->\n<world/>\n", encoding="utf-8")
    made = ensure_models(scene)
    assert made == [tmp_path / "models" / "s.3d"] and made[0].stat().st_size > 0
    assert ensure_models(scene) == []              # up to date: nothing to do
    later = made[0].stat().st_mtime + 10
    os.utime(scene, (later, later))                # the scene (its command) changed
    assert ensure_models(scene) == made
