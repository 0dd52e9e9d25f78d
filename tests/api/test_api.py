"""The Python API: Renderer (shared context and caches), validation, image/animation writers,
and the CLI's output formats (stills by extension, animated GIF, mp4 through ffmpeg)."""

from __future__ import annotations

import itertools
import os
import stat
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from helpers.scenes import colour, model, scene_file
from PIL import Image

import vkengine
from vkengine.errors import EngineError
from vkengine.io import gif_durations

pytestmark = pytest.mark.vulkan

LIGHT = '<light type="directional" dirx="0" diry="0" dirz="1"/>'


def run_cli(*args: str, env: dict | None = None) -> subprocess.CompletedProcess:
    # RuntimeWarning as an error: no numpy warning may reach a user.
    return subprocess.run([sys.executable, "-W", "error::RuntimeWarning", "-m", "vkengine",
                           *args], capture_output=True, text=True, timeout=120, env=env)


def lit_scene(tmp: Path, name: str = "scene.xml", body: str | None = None) -> Path:
    path = scene_file(tmp, body or model("sphere.3d", colour(diffuse="255 255 255")), LIGHT)
    return path.rename(tmp / name)


def spinning_box(tmp: Path) -> Path:
    body = ('<transform><rotate time="2" x="0" y="1" z="0"/></transform>'
            + model("box.3d", colour(diffuse="255 255 255")))
    return scene_file(tmp, body, '<light type="directional" dirx="1" diry="1" dirz="1"/>')


# -- Renderer -----------------------------------------------------------------------------

def test_renderer_shares_meshes_between_scenes(tmp_path: Path) -> None:
    a = lit_scene(tmp_path, "a.xml")
    b = lit_scene(tmp_path, "b.xml", '<transform><translate x="0.5" y="0" z="0"/></transform>'
                  + model("sphere.3d", colour(diffuse="255 0 0")))
    with vkengine.Renderer() as r:
        first = r.render(a)
        info = r.cache_info()
        assert (info.meshes, info.mesh_uploads) == (1, 1)
        second = r.render(b, size=(64, 32))
        again = r.render(a)
        info = r.cache_info()
    # Scene b names the same sphere.3d: no second upload; two renders of a are equal.
    assert (info.meshes, info.mesh_uploads) == (1, 1)
    assert second.shape == (32, 64, 4) and second.dtype == np.uint8
    assert (first == again).all()
    assert (first == vkengine.render(a)).all()
    # b's sphere is red and moved: a different picture from the same mesh.
    assert second[16, 40, 0] > 150 and second[16, 40, 1] < 20


def test_renderer_shares_textures_between_scenes(tmp_path: Path) -> None:
    tex = np.zeros((4, 4, 3), np.uint8)
    tex[..., 0] = 255
    Image.fromarray(tex).save(tmp_path / "red.png")
    a = lit_scene(tmp_path, "a.xml", model("sphere.3d", colour(diffuse="255 255 255"),
                                           texture="red.png"))
    b = lit_scene(tmp_path, "b.xml", model("box.3d", colour(diffuse="255 255 255"),
                                           texture="red.png"))
    with vkengine.Renderer() as r:
        r.render(a)
        img = r.render(b)
        info = r.cache_info()
    # The 1x1 white texture and red.png, each uploaded once for both scenes.
    assert (info.textures, info.texture_uploads) == (2, 2)
    assert (info.meshes, info.mesh_uploads) == (2, 2)
    assert img[64, 64, 0] > 150 and img[64, 64, 1] < 10


def test_renderer_reloads_a_model_changed_on_disk(tmp_path: Path) -> None:
    from generator import box, write_model

    path = lit_scene(tmp_path)
    with vkengine.Renderer() as r:
        sphere_img = r.render(path)
        write_model(tmp_path / "sphere.3d", box(0.5, 1))   # same name, a smaller box now
        box_img = r.render(path)
        assert r.cache_info().mesh_uploads == 2
    assert (sphere_img[..., :3] > 0).any(axis=2).sum() > (box_img[..., :3] > 0).any(axis=2).sum()


def test_renderer_frames_equal_single_renders(tmp_path: Path) -> None:
    path = spinning_box(tmp_path)
    with vkengine.Renderer() as r:
        frames = list(r.frames(path, [0.0, 0.25], size=(48, 48)))
        single = r.render(path, time=0.25, size=(48, 48))
        assert r.cache_info().mesh_uploads == 1
    assert (frames[1] == single).all()
    assert np.abs(frames[0].astype(int) - frames[1].astype(int)).max() > 30


def test_renderer_close_is_idempotent_and_reopens(tmp_path: Path) -> None:
    path = lit_scene(tmp_path)
    r = vkengine.Renderer()
    assert r.cache_info().meshes == 0          # no context before the first render
    img = r.render(path)
    r.close()
    r.close()
    assert (r.render(path) == img).all()       # a new context on the next render
    r.close()


@pytest.mark.parametrize(("kwargs", "message"), [
    ({"size": (0, 10)}, "size 0x10: width and height must be at least 1"),
    ({"size": (-4, 10)}, "at least 1"),
    ({"size": (10,)}, "size must be (width, height)"),
    ({"size": "64x64"}, "size must be (width, height)"),
    ({"size": (1.5, 2)}, "two integers"),
    ({"size": (True, 2)}, "two integers"),
    ({"shading": "flat"}, "shading 'flat': expected one of phong, gouraud"),
    ({"polygon": "wire"}, "polygon 'wire': expected one of fill, line, point"),
    ({"samples": 0}, "samples 0"),
    ({"lod": "no"}, "lod 'no': expected True or False"),
    ({"time": float("nan")}, "time must be a finite number"),
    ({"time": float("inf")}, "time must be a finite number"),
])
def test_render_refuses_bad_arguments_in_one_line(tmp_path: Path, kwargs: dict,
                                                  message: str) -> None:
    path = lit_scene(tmp_path)
    with pytest.raises(EngineError) as err:
        vkengine.render(path, **kwargs)
    assert message in str(err.value) and "\n" not in str(err.value)
    with vkengine.Renderer() as r, pytest.raises(EngineError):
        r.render(path, **kwargs)


def test_render_takes_the_lod_switch(tmp_path: Path) -> None:
    """``lod`` becomes the renderer's option; this scene's model is too small for levels,
    so both pictures are the same."""
    from vkengine.api import render_options

    assert render_options(lod=False).lod is False and render_options().lod is True
    path = lit_scene(tmp_path)
    with vkengine.Renderer() as r:
        on, off = r.render(path, lod=True), r.render(path, lod=False)
    assert on.shape == off.shape and np.array_equal(on, off)


def test_render_zero_size_does_not_crash_the_process(tmp_path: Path) -> None:
    """It used to segfault: run it in a child process to see the exit."""
    path = lit_scene(tmp_path)
    code = ("import vkengine, sys\n"
            f"try: vkengine.render({str(path)!r}, size=(0, 10))\n"
            "except vkengine.EngineError as e: print(e); sys.exit(7)\n")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=60)
    assert done.returncode == 7, done.stderr
    assert "0x10" in done.stdout


def test_render_size_beyond_the_device_is_one_line(tmp_path: Path) -> None:
    with pytest.raises(EngineError) as err:
        vkengine.render(lit_scene(tmp_path), size=(10**6, 10))
    assert "1000000x10" in str(err.value) and "\n" not in str(err.value)


def test_render_refuses_what_is_not_a_scene() -> None:
    with pytest.raises(EngineError, match="scene must be a path"):
        vkengine.render(42)


# -- image writers ------------------------------------------------------------------------------

def pixels(shape: tuple[int, ...]) -> np.ndarray:
    rng = np.random.default_rng(1)
    return rng.integers(0, 256, size=shape, dtype=np.uint8)


@pytest.mark.parametrize("channels", [3, 4])
def test_write_image_png_round_trip(tmp_path: Path, channels: int) -> None:
    img = pixels((5, 7, channels))
    out = vkengine.write_png(tmp_path / "x.png", img)
    with Image.open(out) as im:
        assert im.format == "PNG"
        assert (np.asarray(im) == img).all()


@pytest.mark.parametrize(("name", "fmt", "mode"), [
    ("x.jpg", "JPEG", "RGB"), ("x.JPEG", "JPEG", "RGB"), ("x.bmp", "BMP", "RGB"),
    ("x.tif", "TIFF", "RGBA"), ("x.tiff", "TIFF", "RGBA"),
    ("x.webp", "WEBP", "RGB"),   # the encoder stores an all-opaque alpha as RGB
    ("x.gif", "GIF", "P"),
])
def test_write_image_format_by_extension(tmp_path: Path, name: str, fmt: str,
                                         mode: str) -> None:
    img = pixels((16, 16, 4))
    img[..., 3] = 255
    out = vkengine.write_image(tmp_path / name, img)
    with Image.open(out) as im:
        assert (im.format, im.mode) == (fmt, mode)
        if fmt in ("TIFF", "WEBP"):   # lossless
            assert (np.asarray(im.convert("RGBA")) == img).all()


def test_write_png_keeps_its_name_and_never_writes_png_under_another(tmp_path: Path) -> None:
    vkengine.write_png(tmp_path / "x.jpg", pixels((4, 4, 3)))
    assert (tmp_path / "x.jpg").read_bytes()[:3] == b"\xff\xd8\xff"   # JPEG, not PNG


@pytest.mark.parametrize("name", ["x.xyz", "x", "x.png.bak"])
def test_write_image_refuses_unknown_extensions(tmp_path: Path, name: str) -> None:
    with pytest.raises(EngineError) as err:
        vkengine.write_image(tmp_path / name, pixels((4, 4, 3)))
    assert ".png, .jpg" in str(err.value) and "\n" not in str(err.value)
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("bad", [
    np.zeros((4, 4), np.uint8), np.zeros((4, 4, 2), np.uint8), np.zeros((4, 4, 3), np.float32),
    np.zeros((0, 4, 3), np.uint8), np.zeros((4, 4, 4, 1), np.uint8), [[1, 2, 3]],
])
def test_write_image_refuses_other_arrays(tmp_path: Path, bad: object) -> None:
    with pytest.raises(EngineError) as err:
        vkengine.write_png(tmp_path / "x.png", bad)
    assert "(H, W, 3) or (H, W, 4)" in str(err.value) and "\n" not in str(err.value)
    assert not (tmp_path / "x.png").exists()


def test_gif_durations_keep_the_frame_rate() -> None:
    assert gif_durations(4, 10) == [100] * 4
    d = gif_durations(30, 30)
    assert set(d) == {30, 40} and sum(d) == 1000


# -- the CLI's outputs ----------------------------------------------------------------------------

@pytest.mark.parametrize(("ext", "magic"), [(".jpg", b"\xff\xd8\xff"), (".bmp", b"BM"),
                                            (".tif", b"II*\x00"), (".webp", b"RIFF"),
                                            (".png", b"\x89PNG")])
def test_cli_output_format_by_extension(tmp_path: Path, ext: str, magic: bytes) -> None:
    out = tmp_path / f"out{ext}"
    done = run_cli(str(lit_scene(tmp_path)), "-o", str(out), "--size", "32x24")
    assert done.returncode == 0, done.stderr
    assert out.read_bytes()[:len(magic)] == magic
    with Image.open(out) as im:
        assert im.size == (32, 24)


def test_cli_unknown_output_format_is_refused_before_rendering(tmp_path: Path) -> None:
    done = run_cli(str(lit_scene(tmp_path)), "-o", str(tmp_path / "out.xyz"))
    assert done.returncode == 1
    err = done.stderr.strip()
    assert "out.xyz" in err and ".png, .jpg" in err and ".gif" in err and "\n" not in err
    assert not (tmp_path / "out.xyz").exists()


def test_cli_animated_gif(tmp_path: Path) -> None:
    out = tmp_path / "spin.gif"
    scene = spinning_box(tmp_path)
    done = run_cli(str(scene), "-o", str(out), "--frames", "6", "--fps", "10", "--size",
                   "48x40", "--time", "0.5")
    assert done.returncode == 0, done.stderr
    assert done.stderr == ""          # no progress bar: stderr is not a terminal
    assert "spin.gif" in done.stdout and "6 frames" in done.stdout
    with Image.open(out) as im:
        assert (im.format, im.size, im.n_frames) == ("GIF", (48, 40), 6)
        assert im.info["loop"] == 0
        durations, frames = [], []
        for k in range(im.n_frames):
            im.seek(k)
            durations.append(im.info["duration"])
            frames.append(np.asarray(im.convert("RGB")).astype(int))
    assert durations == [100] * 6
    # An eighth of a turn a frame: consecutive frames differ, and each is the render of its
    # time (from --time 0.5, 0.1 s apart) up to the GIF's 256-colour palette.
    assert all(np.abs(a - b).max() > 30 for a, b in itertools.pairwise(frames))
    with vkengine.Renderer() as r:
        for k, frame in enumerate(frames):
            want = r.render(scene, time=0.5 + k / 10, size=(48, 40))[..., :3].astype(int)
            assert np.abs(frame - want).mean() < 2.0, k


def test_cli_gif_at_30_fps_keeps_time(tmp_path: Path) -> None:
    out = tmp_path / "s.gif"
    done = run_cli(str(spinning_box(tmp_path)), "-o", str(out), "--frames", "9", "--fps",
                   "30", "--size", "16x16")
    assert done.returncode == 0, done.stderr
    with Image.open(out) as im:
        durations = []
        for k in range(im.n_frames):
            im.seek(k)
            durations.append(im.info["duration"])
    assert set(durations) <= {30, 40} and sum(durations) == 300


def test_cli_mp4_without_ffmpeg_is_one_line(tmp_path: Path) -> None:
    env = dict(os.environ, PATH=str(tmp_path / "empty-bin"))
    (tmp_path / "empty-bin").mkdir()
    out = tmp_path / "v.mp4"
    done = run_cli(str(spinning_box(tmp_path)), "-o", str(out), "--frames", "3", env=env)
    assert done.returncode == 1
    err = done.stderr.strip()
    assert "v.mp4" in err and "ffmpeg" in err and ".gif" in err and "\n" not in err
    assert list(tmp_path.glob("v*")) == []


FAKE_FFMPEG = """#!/bin/sh
# Records its arguments and how many bytes of frames it was given, in the output file.
for last; do :; done
{ echo "$@"; wc -c; } > "$last"
"""


def test_cli_mp4_pipes_raw_frames_to_ffmpeg(tmp_path: Path) -> None:
    """With ffmpeg on PATH (a stand-in here: the project does not install ffmpeg), the frames
    go to its stdin as raw RGBA and the output appears under the user's name only."""
    bin_dir = tmp_path / "bin"
    bin_dir.mkdir()
    fake = bin_dir / "ffmpeg"
    fake.write_text(FAKE_FFMPEG)
    fake.chmod(fake.stat().st_mode | stat.S_IEXEC)
    env = dict(os.environ, PATH=f"{bin_dir}{os.pathsep}{os.environ['PATH']}")
    out = tmp_path / "v.mp4"
    done = run_cli(str(spinning_box(tmp_path)), "-o", str(out), "--frames", "5", "--fps", "12",
                   "--size", "30x20", env=env)
    assert done.returncode == 0, done.stderr
    args, count = out.read_text().splitlines()
    assert "-f rawvideo -pix_fmt rgba -s 30x20 -framerate 12" in args
    assert int(count) == 5 * 30 * 20 * 4
    assert [p.name for p in tmp_path.iterdir() if p.name.startswith(".")] == []


@pytest.mark.skipif(not any((Path(p) / "ffmpeg").exists()
                            for p in os.environ.get("PATH", "").split(os.pathsep)),
                    reason="ffmpeg is not installed (optional: mp4 output needs it)")
def test_cli_mp4_with_real_ffmpeg(tmp_path: Path) -> None:
    out = tmp_path / "v.mp4"
    done = run_cli(str(spinning_box(tmp_path)), "-o", str(out), "--frames", "4",
                   "--size", "33x21")
    assert done.returncode == 0, done.stderr
    assert out.read_bytes()[4:8] == b"ftyp"


def test_write_image_under_a_file_is_one_line(tmp_path: Path) -> None:
    (tmp_path / "f").write_text("not a folder")
    with pytest.raises(EngineError) as err:
        vkengine.write_image(tmp_path / "f" / "x.png", pixels((2, 2, 3)))
    assert str(err.value) == f"{tmp_path / 'f' / 'x.png'}: {tmp_path / 'f'} is not a directory"
