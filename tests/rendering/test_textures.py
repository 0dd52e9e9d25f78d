"""Texture files: oversized images are downscaled, bombs and broken files get one line."""

from __future__ import annotations

import io
import struct
import subprocess
import warnings
import zlib
from pathlib import Path

import numpy as np
import pytest
from helpers.engine import ENV, VKENGINE
from helpers.scenes import colour, model, scene_file
from PIL import Image

from vkengine.errors import EngineError
from vkengine.rendering.resources import read_image

pytestmark = pytest.mark.vulkan

LIGHT = '<light type="directional" dirx="0" diry="0" dirz="1"/>'


def png_claiming(width: int, height: int) -> bytes:
    """A tiny PNG whose header claims ``width`` x ``height`` RGBA pixels (a 'bomb')."""

    def chunk(kind: bytes, data: bytes) -> bytes:
        return (struct.pack(">I", len(data)) + kind + data
                + struct.pack(">I", zlib.crc32(kind + data)))

    ihdr = struct.pack(">IIBBBBB", width, height, 8, 6, 0, 0, 0)
    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr)
            + chunk(b"IDAT", zlib.compress(b"\0" * 64)) + chunk(b"IEND", b""))


def encoded(fmt: str, size: tuple[int, int] = (64, 32), rgb: tuple = (200, 40, 90)) -> bytes:
    buf = io.BytesIO()
    Image.new("RGB", size, rgb).save(buf, fmt)
    return buf.getvalue()


def one_line_error(path: Path) -> str:
    """The message of the EngineError reading ``path`` raises; no warning may escape."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(EngineError) as err:
            read_image(path)
    text = str(err.value)
    assert "\n" not in text and text.startswith(str(path)), text
    assert len(text) < 400, text
    return text


# -- downscaling ----------------------------------------------------------------------------

@pytest.mark.parametrize("fmt", ["PNG", "JPEG"])
def test_image_over_the_maximum_side_is_downscaled_with_a_warning(tmp_path: Path,
                                                                  fmt: str) -> None:
    path = tmp_path / f"wide.{fmt.lower()}"
    path.write_bytes(encoded(fmt, (400, 100)))
    told: list[str] = []
    rgba = read_image(path, max_side=64, warn=told.append)
    assert rgba.shape == (16, 64, 4) and rgba.dtype == np.uint8
    assert rgba.flags.c_contiguous
    # A uniform picture stays that colour (JPEG: within its quantisation).
    assert np.abs(rgba[..., :3].astype(int) - (200, 40, 90)).max() <= 4
    assert (rgba[..., 3] == 255).all()
    (line,) = told
    assert str(path) in line and "400x100" in line and "64x16" in line and "64" in line


def test_image_within_the_maximum_is_untouched(tmp_path: Path) -> None:
    path = tmp_path / "t.png"
    path.write_bytes(encoded("PNG", (64, 32)))
    told: list[str] = []
    assert read_image(path, max_side=64, warn=told.append).shape == (32, 64, 4)
    assert told == []


# -- refused with one line ------------------------------------------------------------------

def test_header_claiming_a_huge_image_is_refused_with_its_size(tmp_path: Path) -> None:
    # 10^10 pixels: over twice Pillow's limit, where Pillow itself raises in open().
    path = tmp_path / "bomb.png"
    path.write_bytes(png_claiming(100_000, 100_000))
    text = one_line_error(path)
    assert "10,000,000,000 pixels" in text and "decompression" in text


def test_image_over_a_lowered_pixel_limit_is_refused_with_width_and_height(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    # Between one and two times the limit Pillow only warns: that must be refused too.
    monkeypatch.setattr(Image, "MAX_IMAGE_PIXELS", 1500)
    path = tmp_path / "big.png"
    path.write_bytes(encoded("PNG", (40, 40)))
    text = one_line_error(path)
    assert "40x40 (1,600 pixels)" in text and "1,500" in text


@pytest.mark.parametrize("damage", ["truncated-png", "truncated-jpeg", "jpeg-header-only",
                                    "bad-png-crc", "garbage", "empty", "directory"])
def test_broken_image_files_get_one_line(tmp_path: Path, damage: str) -> None:
    png, jpeg = encoded("PNG"), encoded("JPEG")
    path = tmp_path / f"{damage}.{'jpg' if 'jpeg' in damage else 'png'}"
    if damage == "directory":
        path.mkdir()
    else:
        path.write_bytes({
            "truncated-png": png[: len(png) // 2],
            "truncated-jpeg": jpeg[: len(jpeg) // 2],
            "jpeg-header-only": jpeg[:30],
            "bad-png-crc": png[:20] + bytes([png[20] ^ 0xFF]) + png[21:],
            "garbage": b"this is not an image" * 10,
            "empty": b"",
        }[damage])
    assert "cannot read texture image" in one_line_error(path)


# -- through the engine ---------------------------------------------------------------------

def run_engine(scene: Path, *args: str) -> subprocess.CompletedProcess:
    return subprocess.run([*VKENGINE, str(scene), "-o", str(scene.with_suffix(".png")),
                           "--size", "48x48", *args], capture_output=True, text=True,
                          timeout=120, env=ENV)


def test_texture_wider_than_the_device_renders_downscaled(tmp_path: Path, gpu) -> None:
    wide = gpu.limits.max_image_dimension + 1
    Image.new("RGB", (wide, 2), (30, 220, 60)).save(tmp_path / "wide.png")
    scene = scene_file(tmp_path, model("sphere.3d", colour(diffuse="255 255 255"),
                                       "wide.png"), LIGHT, size=48)
    proc = run_engine(scene)
    assert proc.returncode == 0, proc.stderr
    warning = [ln for ln in proc.stderr.splitlines() if "downscaled" in ln]
    assert warning == [f"vkengine: warning: {tmp_path / 'wide.png'}: texture image {wide}x2 "
                       f"is larger than the device's maximum image side "
                       f"{gpu.limits.max_image_dimension}; downscaled to "
                       f"{gpu.limits.max_image_dimension}x2"], proc.stderr
    img = np.asarray(Image.open(scene.with_suffix(".png")))
    # The lit centre of the sphere shows the texture's green.
    r, g, b = img[24, 24, :3].astype(int)
    assert g > 150 and g > 2 * r and g > 2 * b, (r, g, b)


def test_bomb_texture_in_a_scene_is_one_line_and_exit_1(tmp_path: Path) -> None:
    (tmp_path / "bomb.png").write_bytes(png_claiming(50_000, 50_000))
    scene = scene_file(tmp_path, model("sphere.3d", texture="bomb.png"), LIGHT, size=48)
    proc = run_engine(scene)
    assert proc.returncode == 1
    assert "Traceback" not in proc.stderr and len(proc.stderr.splitlines()) == 1, proc.stderr
    assert "bomb.png" in proc.stderr and "2,500,000,000 pixels" in proc.stderr
    assert not scene.with_suffix(".png").exists()
