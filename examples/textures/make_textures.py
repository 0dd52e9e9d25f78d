"""Write the small textures the example scenes use (run it from anywhere):

    python examples/textures/make_textures.py

Every picture is computed from a fixed seed with numpy and saved with Pillow, so running
the script again gives the same files. Remember the engine's convention (OpenGL's): texture
coordinate t = 0 is the image's BOTTOM row, t = 1 its top row; s = 0 is the left column.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from PIL import Image

HERE = Path(__file__).resolve().parent


def save(name: str, rgb: np.ndarray) -> Path:
    """Save a float image (H, W, 3 or 4) in 0..1 as an 8-bit PNG next to this script."""
    pixels = np.clip(np.rint(rgb * 255.0), 0, 255).astype(np.uint8)
    path = HERE / name
    Image.fromarray(pixels, "RGBA" if pixels.shape[2] == 4 else "RGB").save(
        path, optimize=True)
    return path


def value_noise(h: int, w: int, cells: int, seed: int, wrap: bool = True) -> np.ndarray:
    """Smooth random values in 0..1 on an (h, w) grid: a cells x cells lattice blended with
    smoothstep. ``wrap`` makes the left and right edges meet (for a sphere's seam)."""
    rng = np.random.default_rng(seed)
    lattice = rng.random((cells + 1, cells + 1))
    if wrap:
        lattice[:, -1] = lattice[:, 0]
    y = np.linspace(0, cells, h, endpoint=False)[:, None] + 0.5 * cells / h
    x = np.linspace(0, cells, w, endpoint=False)[None, :] + 0.5 * cells / w
    iy, ix = np.floor(y).astype(int), np.floor(x).astype(int)
    fy, fx = y - iy, x - ix
    fy, fx = fy * fy * (3 - 2 * fy), fx * fx * (3 - 2 * fx)
    top = lattice[iy, ix] * (1 - fx) + lattice[iy, ix + 1] * fx
    bottom = lattice[iy + 1, ix] * (1 - fx) + lattice[iy + 1, ix + 1] * fx
    return top * (1 - fy) + bottom * fy


def fractal(h: int, w: int, seed: int, octaves: int = 4) -> np.ndarray:
    """Sum of value noise at doubling frequencies, normalised to 0..1."""
    total = np.zeros((h, w))
    weight = 0.0
    for k in range(octaves):
        amp = 0.5 ** k
        total += amp * value_noise(h, w, 4 * 2 ** k, seed + k)
        weight += amp
    total /= weight
    return (total - total.min()) / (total.max() - total.min())


def ramp(x: np.ndarray, stops: list[tuple[float, tuple[int, int, int]]]) -> np.ndarray:
    """Map x in 0..1 through colour stops [(position, (r, g, b) 0..255), ...]."""
    pos = np.array([p for p, _ in stops])
    cols = np.array([c for _, c in stops], dtype=np.float64) / 255.0
    return np.stack([np.interp(x, pos, cols[:, i]) for i in range(3)], axis=-1)


def uv_grid() -> Path:
    """A test card: 8 x 8 cells, red growing with s (left to right), green with t (bottom
    to top), a dark checker and a white cross-hair at s = t = 0.5. It shows how a shape's
    texture coordinates run across it."""
    n = 256
    s = (np.arange(n) + 0.5) / n
    t = 1.0 - (np.arange(n) + 0.5) / n          # row 0 is the top row: t = 1
    ss, tt = np.meshgrid(s, t)
    rgb = np.stack([0.15 + 0.85 * ss, 0.15 + 0.85 * tt, np.full_like(ss, 0.55)], axis=-1)
    checker = (np.floor(ss * 8) + np.floor(tt * 8)) % 2 == 1
    rgb[checker] *= 0.45
    lines = (np.abs(ss * 8 - np.rint(ss * 8)) < 0.04) | (np.abs(tt * 8 - np.rint(tt * 8)) < 0.04)
    rgb[lines] = 0.1
    cross = (np.abs(ss - 0.5) < 0.008) | (np.abs(tt - 0.5) < 0.008)
    rgb[cross] = 1.0
    return save("uv_grid.png", rgb)


def bricks() -> Path:
    """Red bricks in running bond with grey mortar (seamless: it tiles)."""
    n = 128
    y, x = np.mgrid[0:n, 0:n]
    row = y // 16
    xs = (x + (row % 2) * 16) % 32
    mortar = (y % 16 < 2) | (xs < 2)
    rng = np.random.default_rng(7)
    shade = rng.uniform(0.75, 1.1, (n // 16, n // 32 + 1))
    brick_id = (x + (row % 2) * 16) // 32 % (n // 32 + 1)
    tone = shade[row, brick_id][..., None] * (0.9 + 0.2 * fractal(n, n, 3)[..., None])
    rgb = np.where(mortar[..., None], np.array([0.68, 0.66, 0.62]),
                   np.array([0.62, 0.22, 0.14]) * tone)
    return save("bricks.png", rgb)


def planet(name: str, w: int, h: int, seed: int, sea: float,
           land: list[tuple[float, tuple[int, int, int]]],
           water: tuple[int, int, int] | None, caps: bool) -> Path:
    """An equirectangular planet map: fractal heights, water below ``sea`` (if any), white
    polar caps when ``caps``. Its left and right edges meet at the sphere's seam."""
    height = fractal(h, w, seed, 5)
    rgb = ramp(height, land)
    if water is not None:
        depth = np.clip((sea - height) / max(sea, 1e-6), 0, 1)[..., None]
        ocean = np.array(water) / 255.0 * (1.0 - 0.4 * depth)
        rgb = np.where((height < sea)[..., None], ocean, rgb)
    if caps:
        lat = np.abs(np.linspace(1, -1, h))[:, None] * np.ones((1, w))
        ice = lat + 0.08 * (value_noise(h, w, 16, seed + 50) - 0.5) > 0.86
        rgb[ice] = 0.95
    return save(name, rgb)


def bands(name: str, w: int, h: int, seed: int,
          stops: list[tuple[float, tuple[int, int, int]]]) -> Path:
    """A gas giant: colour bands by latitude, wobbled by noise."""
    lat = np.linspace(0, 1, h)[:, None] * np.ones((1, w))
    wobble = 0.04 * (fractal(h, w, seed, 3) - 0.5)
    return save(name, ramp(np.clip(lat + wobble, 0, 1), stops))


def ring() -> Path:
    """Saturn's rings for ``generator ring``: s runs from the inner to the outer edge (the
    image's columns), t around; alpha 0 where there is a gap, so they are drawn translucent."""
    w, h = 128, 4
    s = (np.arange(w) + 0.5) / w
    alpha = 0.55 + 0.35 * np.sin(s * 40.0) ** 2
    alpha[(s > 0.62) & (s < 0.68)] = 0.0                  # a gap like Cassini's division
    alpha[(s < 0.04) | (s > 0.97)] = 0.0
    col = ramp(s, [(0.0, (150, 130, 105)), (0.5, (225, 205, 170)), (1.0, (190, 175, 150))])
    rgba = np.concatenate([col, alpha[:, None]], axis=1)
    return save("ring.png", np.repeat(rgba[None], h, axis=0))


def star_ramp() -> Path:
    """Colours for ``generator stars``: s (columns) is a star's brightness, t (rows, t = 0
    at the bottom) its colour temperature, bluish white (bottom) to orange (top)."""
    w, h = 64, 8
    bright = (np.arange(w) + 0.5) / w
    t = 1.0 - (np.arange(h) + 0.5) / h
    hot, cool = np.array([0.75, 0.85, 1.0]), np.array([1.0, 0.8, 0.6])
    tint = hot + (cool - hot) * t[:, None]
    return save("star_ramp.png", (0.25 + 0.75 * bright)[None, :, None] * tint[:, None, :])


def main() -> None:
    made = [
        uv_grid(),
        bricks(),
        planet("earth.png", 256, 128, 11, 0.52,
               [(0.0, (60, 120, 40)), (0.75, (120, 110, 70)), (1.0, (235, 235, 235))],
               (20, 60, 150), caps=True),
        planet("moon.png", 64, 32, 21, 0.0,
               [(0.0, (70, 70, 72)), (1.0, (200, 198, 190))], None, caps=False),
        planet("mars.png", 128, 64, 31, 0.0,
               [(0.0, (110, 45, 20)), (1.0, (230, 140, 80))], None, caps=True),
        planet("sun.png", 128, 64, 41, 0.0,
               [(0.0, (255, 150, 20)), (1.0, (255, 240, 150))], None, caps=False),
        bands("jupiter.png", 128, 64, 51,
              [(0.0, (150, 130, 110)), (0.2, (220, 200, 170)), (0.35, (170, 110, 70)),
               (0.5, (235, 220, 195)), (0.65, (180, 120, 80)), (0.8, (220, 205, 180)),
               (1.0, (150, 135, 120))]),
        bands("saturn.png", 128, 64, 61,
              [(0.0, (170, 160, 130)), (0.3, (225, 205, 160)), (0.5, (235, 218, 175)),
               (0.7, (215, 195, 150)), (1.0, (165, 155, 130))]),
        ring(),
        star_ramp(),
    ]
    for path in made:
        print(f"{path.name:12s} {path.stat().st_size / 1024:6.1f} KiB")


if __name__ == "__main__":
    main()
