"""The offscreen renderer: API, CLI, lighting model, resources, under validation."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from conftest import ROOT
from helpers.scenes import colour, model, scene_file
from PIL import Image

import vkengine
from vkengine.errors import EngineError

pytestmark = pytest.mark.vulkan


def test_render_returns_rgba_image(tmp_path: Path) -> None:
    path = scene_file(tmp_path, model("sphere.3d"), '<light type="directional" dirx="0" '
                      'diry="0" dirz="1"/>')
    img = vkengine.render(path)
    assert img.shape == (128, 128, 4) and img.dtype == np.uint8
    assert (img[..., 3] == 255).all()
    # The sphere faces the light: its centre is lit, the corners are background.
    assert img[64, 64, :3].min() > 150
    assert (img[0, 0, :3] == 0).all()


def test_size_option(tmp_path: Path) -> None:
    path = scene_file(tmp_path, model("sphere.3d"))
    assert vkengine.render(path, size=(200, 100)).shape == (100, 200, 4)


def test_directional_light_direction_points_towards_the_light(tmp_path: Path) -> None:
    body = model("sphere.3d", colour(diffuse="255 255 255"))
    left = vkengine.render(scene_file(tmp_path, body, '<light type="directional" dirx="-1" '
                                      'diry="0" dirz="0"/>'), shading="phong")
    # Light from -X: the left half is lit, the right half dark (no ambient).
    assert left[64, 33, 0] > 150
    assert left[64, 95, 0] < 10


def test_point_light_and_no_attenuation(tmp_path: Path) -> None:
    body = ('<transform><rotate angle="90" x="1" y="0" z="0"/></transform>'
            + model("plane.3d", colour(diffuse="255 255 255")))
    # The plane faces +Z (towards the camera) after the rotation... of +Y by 90 about X.
    near = vkengine.render(scene_file(tmp_path, body, '<light type="point" posx="0" posy="0" '
                                      'posz="1"/>'))
    far = vkengine.render(scene_file(tmp_path, body, '<light type="point" posx="0" posy="0" '
                                     'posz="50"/>'))
    # Straight below the light N.L = 1 whatever the distance: no attenuation.
    assert abs(int(near[64, 64, 0]) - int(far[64, 64, 0])) <= 2
    assert near[64, 64, 0] > 240
    # Off-centre the nearby light grazes the plane: darker than under it.
    assert near[64, 32, 0] < near[64, 64, 0] - 40


def test_spot_light_has_a_hard_cutoff(tmp_path: Path) -> None:
    body = ('<transform><rotate angle="90" x="1" y="0" z="0"/></transform>'
            + model("plane.3d", colour(diffuse="255 255 255")))
    light = ('<light type="spot" posx="0" posy="0" posz="2" dirx="0" diry="0" dirz="-1" '
             'cutoff="15"/>')
    img = vkengine.render(scene_file(tmp_path, body, light), size=(128, 128))
    assert img[64, 64, 0] > 200          # inside the cone
    assert img[64, 32, 0] == 0           # outside: nothing
    row = img[64, :, 0].astype(int)
    lit = np.flatnonzero(row > 100)
    # A disc of radius 2*tan(15 deg) = 0.54 world units around the centre.
    assert 20 < lit.size < 60


def test_mixed_light_kinds_in_any_order(tmp_path: Path) -> None:
    body = ('<transform><rotate angle="90" x="1" y="0" z="0"/></transform>'
            + model("plane.3d", colour(diffuse="60 60 60", specular="255 255 255",
                                       shininess=20)))
    spot = ('<light type="spot" posx="0.5" posy="0" posz="2" dirx="0" diry="0" dirz="-1" '
            'cutoff="10"/>')
    point = '<light type="point" posx="-1" posy="0" posz="1"/>'
    sun = '<light type="directional" dirx="0" diry="1" dirz="1"/>'
    a = vkengine.render(scene_file(tmp_path, body, spot + point + sun))
    b = vkengine.render(scene_file(tmp_path, body, sun + spot + point))
    assert np.array_equal(a, b)
    # Each light adds its own part: all three together are brighter than any two.
    two = vkengine.render(scene_file(tmp_path, body, point + sun)).astype(int)
    lit_by_spot = np.abs(a.astype(int) - two)[..., 0] > 20
    assert 100 < lit_by_spot.sum() < 3000       # the spot's small disc only


def test_emissive_and_global_ambient(tmp_path: Path) -> None:
    body = model("sphere.3d", colour(diffuse="0 0 0", ambient="0 0 0", emissive="255 0 0"))
    img = vkengine.render(scene_file(tmp_path, body, '<light type="point" posx="0" posy="5" '
                                     'posz="0"/>'))
    assert tuple(img[64, 64, :3]) == (255, 0, 0)
    body = model("sphere.3d", colour(diffuse="0 0 0", ambient="0 128 0"))
    img = vkengine.render(scene_file(tmp_path, body, '<light type="point" posx="0" posy="5" '
                                     'posz="0"/>'))
    # Global ambient (1, 1, 1) times the material's ambient, with no light ambient term.
    assert abs(int(img[64, 64, 1]) - 128) <= 1 and img[64, 64, 0] == 0


def test_specular_highlight_with_shininess(tmp_path: Path) -> None:
    light = '<light type="directional" dirx="0" diry="0" dirz="1"/>'
    dull = vkengine.render(scene_file(tmp_path, model("sphere.3d", colour(
        diffuse="100 100 100")), light))
    shiny = vkengine.render(scene_file(tmp_path, model("sphere.3d", colour(
        diffuse="100 100 100", specular="255 255 255", shininess=64)), light))
    assert shiny[64, 64, 0] > dull[64, 64, 0] + 100     # highlight at the centre
    assert abs(int(shiny[64, 34, 0]) - int(dull[64, 34, 0])) < 10  # gone off-centre


def test_normals_renormalised_after_scaling(tmp_path: Path) -> None:
    light = '<light type="directional" dirx="0" diry="0" dirz="1"/>'
    small = vkengine.render(scene_file(tmp_path, '<transform><scale x="0.3" y="0.3" z="0.3"/>'
                                       '</transform>' + model("sphere.3d"), light))
    big = vkengine.render(scene_file(tmp_path, model("sphere.3d"), light))
    assert abs(int(small[64, 64, 0]) - int(big[64, 64, 0])) <= 2


def test_more_than_eight_lights(tmp_path: Path) -> None:
    body = model("sphere.3d", colour(diffuse="20 20 20"))
    one = vkengine.render(scene_file(tmp_path, body, '<light type="directional" dirx="0" '
                                     'diry="0" dirz="1"/>'))
    twelve = vkengine.render(scene_file(tmp_path, body, '<light type="directional" dirx="0" '
                                        'diry="0" dirz="1"/>' * 12))
    assert abs(int(twelve[64, 64, 0]) - 12 * int(one[64, 64, 0])) <= 12


def test_five_hundred_lights_and_a_clear_limit(tmp_path: Path) -> None:
    # 511 lights behind the sphere add nothing; the 512th (the last one read) lights it.
    body = model("sphere.3d", colour(diffuse="200 200 200"))
    behind = '<light type="directional" dirx="0" diry="0" dirz="-1"/>'
    front = '<light type="directional" dirx="0" diry="0" dirz="1"/>'
    alone = vkengine.render(scene_file(tmp_path, body, front))
    last = vkengine.render(scene_file(tmp_path, body, behind * 511 + front))
    assert int(alone[64, 64, 0]) > 150
    np.testing.assert_array_equal(last, alone)
    with pytest.raises(EngineError, match="513 lights; the engine draws at most 512"):
        vkengine.render(scene_file(tmp_path, body, behind * 513))


def test_gouraud_and_phong_agree_on_flat_light(tmp_path: Path) -> None:
    path = scene_file(tmp_path, model("sphere.3d"), '<light type="directional" dirx="0.3" '
                      'diry="0.4" dirz="1"/>')
    a = vkengine.render(path, shading="gouraud").astype(int)
    b = vkengine.render(path, shading="phong").astype(int)
    assert np.abs(a - b).mean() < 3


def test_texture_modulates_lit_colour_and_t_zero_is_the_bottom(tmp_path: Path) -> None:
    tex = np.zeros((2, 1, 3), dtype=np.uint8)
    tex[0] = (255, 0, 0)   # top row of the image: red
    tex[1] = (0, 0, 255)   # bottom row: blue
    Image.fromarray(tex).save(tmp_path / "tex.png")
    body = ('<transform><rotate angle="90" x="1" y="0" z="0"/></transform>'
            + model("plane.3d", colour(diffuse="255 255 255"), "tex.png"))
    img = vkengine.render(scene_file(tmp_path, body, '<light type="directional" dirx="0" '
                                     'diry="0" dirz="1"/>'))
    # The plane's t grows towards -Z, which the rotation turns to +Y (screen up):
    # t = 1 at the top shows the image's top row (red), t = 0 the bottom row (blue).
    top, bottom = img[40, 64, :3].astype(int), img[88, 64, :3].astype(int)
    assert top[0] > 200 and top[2] < 60
    assert bottom[2] > 200 and bottom[0] < 60


def test_translucent_texture_blends_over_opaque(tmp_path: Path) -> None:
    Image.fromarray(np.full((4, 4, 4), (255, 255, 255, 128), np.uint8)).save(tmp_path / "a.png")
    body = (model("sphere.3d", colour(diffuse="0 0 0", emissive="255 0 0"))
            + '<group><transform><translate x="0" y="0" z="2"/><rotate angle="90" x="1" y="0" '
            'z="0"/></transform>' + model("plane.3d", colour(diffuse="0 0 0",
                                                             emissive="0 0 255"), "a.png")
            + "</group>")
    img = vkengine.render(scene_file(tmp_path, body, '<light type="point" posx="0" posy="0" '
                                     'posz="9"/>'))
    r, _, b = img[64, 64, :3].astype(int)
    assert 100 < r < 160 and 100 < b < 160      # half red sphere, half blue glass


def test_msaa_smooths_edges(tmp_path: Path) -> None:
    path = scene_file(tmp_path, model("sphere.3d", colour(diffuse="0 0 0",
                                                          emissive="255 255 255")),
                      '<light type="point" posx="0" posy="0" posz="9"/>')
    hard = vkengine.render(path, samples=1)[..., 0]
    soft = vkengine.render(path, samples=4)[..., 0]
    # Without MSAA the silhouette is black or white; with it, edge pixels are in between.
    assert np.count_nonzero((hard > 0) & (hard < 255)) == 0
    assert np.count_nonzero((soft > 20) & (soft < 235)) > 50
    assert np.abs(hard.astype(int) - soft.astype(int)).mean() < 3


def test_one_gpu_mesh_per_model_file(tmp_path: Path) -> None:
    from vkengine.gpu.context import create_context
    from vkengine.rendering.offscreen import OffscreenRenderer
    from vkengine.scene import load_scene

    groups = "".join(f'<group><transform><translate x="{i % 10 - 5}" y="{i // 10 - 5}" z="0"/>'
                     f'<scale x="0.3" y="0.3" z="0.3"/></transform>{model("sphere.3d")}'
                     f'{model("box.3d")}</group>' for i in range(100))
    path = scene_file(tmp_path, groups, '<light type="point" posx="0" posy="0" posz="9"/>')
    scene = load_scene(path)
    ctx, _ = create_context()
    try:
        with OffscreenRenderer(ctx, scene, 64, 64) as off:
            off.draw(0.0, read=True)
            stats = off.renderer.stats()
    finally:
        ctx.destroy()
    assert stats.instances == 200
    assert stats.meshes == 2 and stats.textures == 1
    assert stats.draws == 2      # one instanced draw per mesh, whatever the object count


def test_instances_outside_the_view_are_culled(tmp_path: Path) -> None:
    from vkengine.gpu.context import create_context
    from vkengine.rendering.offscreen import OffscreenRenderer
    from vkengine.scene import load_scene

    # 50 spheres in front of the camera and 50 behind it: only the first half is drawn.
    groups = "".join(f'<group><transform><translate x="{((i % 10) - 4.5) * 0.4}" y="0" '
                     f'z="{-2 if i < 50 else 8}"/><scale x="0.2" y="0.2" z="0.2"/>'
                     f'</transform>{model("sphere.3d")}</group>' for i in range(100))
    path = scene_file(tmp_path, groups, '<light type="point" posx="0" posy="0" posz="9"/>')
    ctx, _ = create_context()
    try:
        with OffscreenRenderer(ctx, load_scene(path), 64, 64) as off:
            img = off.draw(0.0, read=True)
            stats = off.renderer.stats()
    finally:
        ctx.destroy()
    assert stats.culled == 50
    assert stats.triangles == 50 * 960
    assert img[..., :3].max() > 100     # the visible half is drawn


def test_committed_spirv_is_current() -> None:
    out = subprocess.run([sys.executable, str(ROOT / "shaders" / "compile.py"), "--check"],
                         capture_output=True, text=True)
    assert out.returncode == 0, out.stdout + out.stderr


# -- the command line --------------------------------------------------------------------


def run_cli(*args: str, env: dict | None = None) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "vkengine", *args], capture_output=True,
                          text=True, timeout=120, env=env)


def test_cli_writes_png_with_stats(tmp_path: Path) -> None:
    path = scene_file(tmp_path, model("sphere.3d"), '<light type="point" posx="0" posy="3" '
                      'posz="3"/>')
    out = tmp_path / "out.png"
    done = run_cli(str(path), "--output", str(out), "--axes", "--stats", "--size", "64x48")
    assert done.returncode == 0, done.stderr
    assert Image.open(out).size == (64, 48)
    assert "triangles: 960" in done.stdout and "descriptor sets:" in done.stdout
    assert "validation" not in done.stderr


@pytest.mark.parametrize("xml, expected", [
    ("<world><group>", "scene.xml:1"),
    ('<world><group><models><model file="nope.3d"/></models></group></world>', "nope.3d"),
    ('<world><lights><light type="laser"/></lights></world>', "laser"),
])
def test_cli_bad_scene_is_one_line(tmp_path: Path, xml: str, expected: str) -> None:
    path = tmp_path / "scene.xml"
    path.write_text(xml)
    out = tmp_path / "out.png"
    done = run_cli(str(path), "--output", str(out))
    assert done.returncode == 1
    assert expected in done.stderr and "Traceback" not in done.stderr
    assert len(done.stderr.strip().splitlines()) == 1
    assert not out.exists()


def test_cli_corrupt_model_is_one_line(tmp_path: Path) -> None:
    path = scene_file(tmp_path, model("bad.3d"))
    (tmp_path / "bad.3d").write_bytes(b"ply\nformat binary_little_endian 1.0\nelement vertex 9")
    done = run_cli(str(path), "--output", str(tmp_path / "o.png"))
    assert done.returncode == 1 and "bad.3d" in done.stderr
    assert "Traceback" not in done.stderr and not (tmp_path / "o.png").exists()


def test_cli_corrupt_texture_is_one_line(tmp_path: Path) -> None:
    (tmp_path / "t.png").write_bytes(b"not a png")
    path = scene_file(tmp_path, model("sphere.3d", texture="t.png"))
    done = run_cli(str(path), "--output", str(tmp_path / "o.png"))
    assert done.returncode == 1 and "t.png" in done.stderr
    assert "Traceback" not in done.stderr


def test_cli_without_display_suggests_output(tmp_path: Path) -> None:
    path = scene_file(tmp_path, model("sphere.3d"))
    env = {k: v for k, v in __import__("os").environ.items()
           if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    done = run_cli(str(path), env=env)
    assert done.returncode == 2
    assert "no display" in done.stderr and "--output" in done.stderr


def test_cli_bad_arguments(tmp_path: Path) -> None:
    path = scene_file(tmp_path, model("sphere.3d"))
    for args in (["--size", "0x10"], ["--size", "big"], ["--time", "nan"], ["--msaa", "0"]):
        done = run_cli(str(path), "--output", str(tmp_path / "o.png"), *args)
        assert done.returncode == 2, args
        assert "Traceback" not in done.stderr


def test_unknown_device_is_refused(tmp_path: Path) -> None:
    path = scene_file(tmp_path, model("sphere.3d"))
    with pytest.raises(EngineError, match="no Vulkan device matches"):
        vkengine.render(path, device="no-such-gpu")


def test_cli_vulkan_error_is_one_line(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                      capsys: pytest.CaptureFixture) -> None:
    import vkengine.commands.cli as cli
    from vkengine.gpu.vk import vk

    def fail(*args: object) -> int:
        raise vk.VkErrorOutOfDeviceMemory()

    monkeypatch.setattr(cli, "_offscreen", fail)
    path = scene_file(tmp_path, model("sphere.3d"))
    assert cli.main([str(path), "--output", str(tmp_path / "o.png")]) == 1
    err = capsys.readouterr().err.strip()
    assert err.startswith("vkengine: Vulkan error VkErrorOutOfDeviceMemory") and "\n" not in err


def test_cli_png_sequence(tmp_path: Path) -> None:
    body = ('<transform><rotate time="2" x="0" y="1" z="0"/></transform>'
            + model("box.3d", colour(diffuse="255 255 255")))
    path = scene_file(tmp_path, body, '<light type="directional" dirx="1" diry="1" dirz="1"/>')
    done = run_cli(str(path), "--output", str(tmp_path / "seq.png"), "--frames", "3",
                   "--fps", "4", "--size", "64x64")
    assert done.returncode == 0, done.stderr
    frames = [np.asarray(Image.open(tmp_path / f"seq_{k:04d}.png")) for k in range(3)]
    assert not (tmp_path / "seq_0003.png").exists()
    # An eighth of a turn a frame: the rotating box looks different in each.
    assert np.abs(frames[0].astype(int) - frames[1].astype(int)).max() > 30
