"""The GPU animation and culling pass (vkengine/rendering/culling.py) against the CPU path."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from helpers.naive import naive, random_scene

from generator import box, write_model
from vkengine.gpu.context import create_context
from vkengine.rendering.offscreen import OffscreenRenderer
from vkengine.rendering.renderer import RenderOptions
from vkengine.scene import NodeKind, load_scene

pytestmark = pytest.mark.vulkan

# A camera far enough away to see every instance of the random scenes.
CAMERA = ('<window width="96" height="96"/><camera><position x="30" y="40" z="50"/>'
          '<lookAt x="0" y="0" z="0"/><projection fov="60" near="1" far="1000"/></camera>'
          '<lights><light type="point" posx="20" posy="30" posz="40"/></lights>')


GPU = RenderOptions(gpu_culling=True)


def with_camera(path: Path) -> Path:
    for i in range(3):
        write_model(path.parent / f"m{i}.3d", box(1.0 + i * 0.3, 1))
    path.write_text(path.read_text().replace("<world>", "<world>" + CAMERA, 1))
    return path


@pytest.fixture(scope="module")
def ctx():
    c, _ = create_context()
    yield c
    c.destroy()


def gpu_worlds(off: OffscreenRenderer, t: float) -> np.ndarray:
    """The world matrices the compute pass wrote for time t, in scene order."""
    off.draw(t, read=True)
    r = off.renderer
    assert r.culling is not None
    sorted_worlds = r.slots[r.drawn.slot].draw_view["world"].copy()
    out = np.empty_like(sorted_worlds)
    out[r.plan.order] = sorted_worlds
    return out


@pytest.mark.parametrize("seed", range(6))
def test_gpu_worlds_equal_the_reference(ctx, tmp_path: Path, seed: int) -> None:
    path = with_camera(random_scene(tmp_path, seed, 0.6, depth=3))
    scene = load_scene(path)
    with OffscreenRenderer(ctx, scene, 96, 96, GPU) as off:
        for t in (0.0, 0.37, 2.5, 123.4):
            world = gpu_worlds(off, t)
            assert off.renderer.stats().culled == 0
            np.testing.assert_allclose(world, naive(path, t), rtol=1e-4, atol=1e-4)


def test_every_node_kind_on_the_gpu(ctx, tmp_path: Path) -> None:
    from helpers.naive import pts

    spin = '<rotate time="3" x="0.3" y="1" z="0.2"/>'
    kinds = [spin, f'<translate time="4">{pts(1)}</translate>',
             f'<translate time="4">{pts(2)}</translate>{spin}',
             f'<translate time="5" align="true">{pts(3)}</translate>',
             f'<translate time="5" align="true">{pts(4)}</translate>{spin}',
             f'<translate time="4">{pts(5)}</translate><scale x="2"/>{spin}',
             # a vertical tangent: the align frame's fallback reference axis
             '<translate time="2" align="true"><point x="0" y="0" z="0"/><point x="0" y="1" '
             'z="0"/><point x="0" y="2" z="0"/><point x="0" y="1" z="0"/></translate>']
    body = "".join(
        f"<group><transform>{ops}</transform><models><model file='m0.3d'/></models>"
        f"<group><transform>{spin}<translate x='1'/></transform>"
        "<models><model file='m1.3d'/></models></group></group>" for ops in kinds)
    path = tmp_path / "kinds.xml"
    path.write_text(f"<world><group><transform><translate x='1'/></transform>{body}"
                    "<models><model file='m2.3d'/></models></group></world>")
    path = with_camera(path)
    scene = load_scene(path)
    assert set(scene.program.nodes["kind"].tolist()) == set(NodeKind)   # all five kinds
    with OffscreenRenderer(ctx, scene, 96, 96, GPU) as off:
        for t in (0.0, 0.4, 0.5, 2.9, 11.0):   # the CPU path (tested against naive())
            np.testing.assert_allclose(gpu_worlds(off, t), scene.evaluate(t).world, atol=1e-4)


def test_long_running_time_stays_exact(ctx, tmp_path: Path) -> None:
    # Phases are reduced in float64 on the CPU: after ~11.6 days the GPU still agrees.
    path = with_camera(random_scene(tmp_path, 2, 0.8, depth=2))
    scene = load_scene(path)
    t = 1_000_000.37
    with OffscreenRenderer(ctx, scene, 96, 96, GPU) as off:
        np.testing.assert_allclose(gpu_worlds(off, t), scene.evaluate(t).world, atol=2e-4)


def test_gpu_and_cpu_paths_draw_the_same_picture(ctx, tmp_path: Path) -> None:
    path = with_camera(random_scene(tmp_path, 4, 0.6, depth=3))
    scene = load_scene(path)
    images = {}
    for gpu in (True, False):
        with OffscreenRenderer(ctx, scene, 96, 96, RenderOptions(gpu_culling=gpu)) as off:
            assert (off.renderer.culling is not None) == gpu
            images[gpu] = [off.draw(t, read=True) for t in (0.0, 1.7, 1.7, 5.2)]
    for a, b in zip(images[True], images[False], strict=True):
        assert a[..., :3].max() > 50
        diff = np.abs(a.astype(int) - b.astype(int)).max(axis=2)
        assert diff.max() <= 8 and (diff > 2).mean() < 0.002   # float32 vs float64 rounding


def test_culled_instances_are_moved_behind_the_eye(ctx, tmp_path: Path) -> None:
    write_model(tmp_path / "m0.3d", box(1, 1))
    body = ("<group><transform><translate x='0' y='0' z='-5'/></transform><models>"
            "<model file='m0.3d'/></models></group>"
            "<group><transform><translate x='0' y='0' z='50'/></transform><models>"
            "<model file='m0.3d'/></models></group>")
    path = tmp_path / "two.xml"
    path.write_text('<world><window width="64" height="64"/><camera><position x="0" y="0" '
                    'z="0"/><lookAt x="0" y="0" z="-1"/></camera><lights><light '
                    f'type="point" posx="0" posy="0" posz="0"/></lights>{body}</world>')
    with OffscreenRenderer(ctx, load_scene(path), 64, 64, GPU) as off:
        world = gpu_worlds(off, 0.0)
        assert off.renderer.stats().culled == 1
    np.testing.assert_allclose(world[0][:3, 3], (0, 0, -5))
    assert not world[1][:3, :3].any()                  # collapsed to one point ...
    np.testing.assert_allclose(world[1][:3, 3], (0, 0, 1), atol=1e-6)   # ... behind the eye


def test_small_scenes_use_the_cpu_path_unless_asked(ctx, tmp_path: Path) -> None:
    path = with_camera(random_scene(tmp_path, 1, 0.5, depth=2))
    scene = load_scene(path)
    assert scene.instance_count < 64
    with OffscreenRenderer(ctx, scene, 32, 32) as off:
        assert off.renderer.culling is None
    many = tmp_path / "many.xml"
    many.write_text("<world>" + CAMERA + "<group><transform><scale x='20' y='20' z='20'/>"
                    "</transform><models>" + "<model file='m0.3d'/>" * 64
                    + "</models></group></world>")
    with OffscreenRenderer(ctx, load_scene(many), 32, 32) as off:
        assert off.renderer.culling is not None   # a static scene: no animated node at all
        assert off.draw(0.0, read=True)[..., :3].max() > 50


def test_very_deep_trees_use_the_cpu_path(ctx, tmp_path: Path) -> None:
    write_model(tmp_path / "m0.3d", box(6, 1))
    rot = '<rotate time="7" x="0" y="1" z="0"/>'
    body = "".join(f"<group><transform>{rot}<translate x='0.01'/></transform><models>"
                   "<model file='m0.3d'/></models>" for _ in range(40)) + "</group>" * 40
    path = tmp_path / "deep.xml"
    path.write_text("<world>" + CAMERA + body + "</world>")
    scene = load_scene(path)
    with OffscreenRenderer(ctx, scene, 64, 64, GPU) as off:
        assert off.renderer.culling is None
        img = off.draw(1.0, read=True)
    assert img[..., :3].max() > 50


def test_stats_count_what_was_created(ctx, tmp_path: Path, monkeypatch) -> None:
    # An 80-instance animated scene takes the GPU path. The oracle counts the Vulkan calls
    # themselves: buffers created and not destroyed, descriptor sets allocated.
    from vkengine.gpu.vk import vk
    from vkengine.rendering.renderer import SceneRenderer

    calls = {"buffers": 0, "sets": 0}

    def counting(name: str, key: str, amount):
        real = getattr(vk, name)

        def wrapper(*args, **kwargs):
            out = real(*args, **kwargs)
            calls[key] += amount(args)
            return out
        monkeypatch.setattr(vk, name, wrapper)

    counting("vkCreateBuffer", "buffers", lambda args: 1)
    counting("vkDestroyBuffer", "buffers", lambda args: -1)
    counting("vkAllocateDescriptorSets", "sets", lambda args: args[1].descriptorSetCount)
    path = tmp_path / "eighty.xml"
    path.write_text("<world><group><transform><rotate time='5' x='0' y='1' z='0'/><scale "
                    "x='20' y='20' z='20'/></transform><models>"
                    + "<model file='m0.3d'/>" * 80 + "</models></group></world>")
    scene = load_scene(with_camera(path))
    renderer = SceneRenderer(ctx, scene, vk.VK_FORMAT_R8G8B8A8_UNORM,
                             vk.VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL)
    try:
        assert renderer.culling is not None
        stats = renderer.stats()
        assert (stats.buffers, stats.descriptor_sets) == (calls["buffers"], calls["sets"])
        # one mesh's two buffers, materials, four per frame slot; the GPU pass's three
        # tables and three per slot. Sets: the white texture, one per slot, the pass's two.
        assert (stats.buffers, stats.descriptor_sets) == (2 + 1 + 2 * 4 + 3 + 2 * 3, 5)
        assert (stats.meshes, stats.textures, stats.instances) == (1, 1, 80)
    finally:
        renderer.destroy()
    assert renderer.count.buffers == 0 and calls["buffers"] == 0   # all destroyed
