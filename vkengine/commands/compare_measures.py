"""The figures of ``vkengine compare`` and the conformance tests, numpy only: the Gaussian
blur (sigma 1.5 px, band by band of rows), the drawn masks (luma > 20, dilated by 5 px), MAE
and IoU (``measure``, ``compare``), the client area of a course screenshot, the difference
heat map and the side-by-side picture, and ``read_image``. The command itself (scenes
rendered, thresholds, the CLI) is ``vkengine.commands.compare``.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from ..errors import EngineError

if TYPE_CHECKING:
    from PIL.Image import Image as PILImage

SIGMA = 1.5
LUMA = np.array([0.299, 0.587, 0.114])
DRAWN_LUMA = 20          # a pixel brighter than this is drawn (the background is black)
DILATE = 5
# (max MAE, min IoU) by kind of scene, as the conformance tests check them: lit untextured,
# textured (the course allows other texture mappings on cone and box), and unlit wireframe
# (one-pixel lines: MAE says little, the drawn mask says what is drawn).
LIT, TEXTURED, WIRE = (3.0, 0.98), (6.0, 0.98), (None, 0.9)
# Window frames of the course screenshots: client area at (1, 31) behind a 1-pixel border
# and a 30-pixel title bar; some are a pixel narrower or cut short at the bottom.
FRAME_X, FRAME_Y = 1, 31
MAX_FRAME_W, MAX_FRAME_H = 4, 40


# -- image measures (numpy only) --------------------------------------------------------------

def _kernel(sigma: float) -> tuple[np.ndarray, int]:
    radius = int(np.ceil(3 * sigma))
    x = np.arange(-radius, radius + 1)
    k = np.exp(-(x ** 2) / (2 * sigma ** 2))
    k /= k.sum()
    return k, radius


def _blur_rows(img: np.ndarray, y0: int, y1: int, k: np.ndarray, radius: int) -> np.ndarray:
    """Rows ``y0:y1`` of the separable Gaussian blur of an (H, W, C) array (edges clamped),
    float64: the same sums in the same order as blurring the whole image, so a band is
    bit for bit the whole image's rows."""
    h = img.shape[0]
    rows = np.clip(np.arange(y0 - radius, y1 + radius), 0, h - 1)
    src = img[rows].astype(np.float64)   # the band and its clamped halo: a copy of a band
    n = y1 - y0
    acc = np.zeros((n, *img.shape[1:]), np.float64)
    for i, w in enumerate(k):   # vertical
        acc += w * src[i:i + n]
    del src
    padded = np.pad(acc, [(0, 0), (radius, radius)] + [(0, 0)] * (acc.ndim - 2), mode="edge")
    out = np.zeros_like(acc)
    n = acc.shape[1]
    for i, w in enumerate(k):   # horizontal
        out += w * padded[:, i:i + n]
    return out


def gaussian_blur(img: np.ndarray, sigma: float) -> np.ndarray:
    """Separable Gaussian blur of an (H, W, C) array, edges clamped; float64 result."""
    k, radius = _kernel(sigma)
    return _blur_rows(img, 0, img.shape[0], k, radius)


def max_filter(mask: np.ndarray, size: int) -> np.ndarray:
    """Dilation of an (H, W) bool mask by a ``size`` x ``size`` square."""
    r = size // 2
    padded = np.pad(mask, r, mode="constant")
    out = np.zeros_like(mask)
    h, w = mask.shape
    for dy in range(size):
        for dx in range(size):
            out |= padded[dy:dy + h, dx:dx + w]
    return out


def crop_client(screenshot: np.ndarray, width: int, height: int, x: int = FRAME_X,
                y: int = FRAME_Y) -> np.ndarray:
    """The window's (height, width, 3) client area of a course screenshot (whole window).

    The client area starts at (1, 31) behind a one-pixel border; a screenshot cut without
    its left border (the course's test_2_4.png, ../shared/reference/phase2/, is 513 wide)
    starts at x = 0. One cut short at the bottom
    gives fewer rows (``compare`` uses the common height).
    """
    if screenshot.shape[1] < width + 2:
        x = 0
    return screenshot[y:y + height, x:x + width, :3]


def client_area(reference: np.ndarray, width: int, height: int) -> tuple[np.ndarray, str]:
    """The part of ``reference`` (H, W, 3|4) to compare with a ``width`` x ``height`` render,
    and a description. A window screenshot (the render's size plus a frame of at most
    4 x 40 px) is cropped as ``crop_client`` does; an image of the render's size is used
    whole. Anything else raises ``EngineError``."""
    h, w = reference.shape[:2]
    if (w, h) == (width, height):
        return reference[..., :3], f"{w}x{h}"
    if 0 <= w - width <= MAX_FRAME_W and 0 < h - height <= MAX_FRAME_H and h > FRAME_Y:
        client = crop_client(reference, width, height)
        x = 0 if w < width + 2 else FRAME_X
        return client, (f"window screenshot {w}x{h}, client {client.shape[1]}x"
                        f"{client.shape[0]} at ({x}, {FRAME_Y})")
    raise EngineError(f"the reference is {w}x{h}: neither the render's {width}x{height} nor "
                      "a window screenshot of it (a frame of at most "
                      f"{MAX_FRAME_W}x{MAX_FRAME_H} px)")


def drawn_mask(blurred: np.ndarray) -> np.ndarray:
    """(H, W) bool: pixels of a blurred (H, W, 3) image that are drawn, dilated."""
    return max_filter(blurred @ LUMA > DRAWN_LUMA, DILATE)


# Rows are measured in bands of about this many pixels: the float64 work arrays of a band
# stay a few MB whatever the image's size (a whole 4096x4096 image in float64 is 400 MB).
BAND_PIXELS = 1 << 16


def _bands(height: int, width: int) -> Iterator[tuple[int, int]]:
    step = max(8, BAND_PIXELS // max(width, 1))
    for y0 in range(0, height, step):
        yield y0, min(height, y0 + step)


@dataclass
class Measures:
    """What the figures need, over the images' common height: the per-pixel mean absolute
    RGB difference of the blurred images (H, W) float32, the drawn masks (H, W) bool, and
    the whole image's MAE (summed in float64). About 6 bytes a pixel."""

    diff: np.ndarray
    mask_a: np.ndarray
    mask_b: np.ndarray
    total: float
    sources: tuple[np.ndarray, np.ndarray] | None = field(default=None, repr=False)
    sigma: float = SIGMA

    @property
    def height(self) -> int:
        return self.diff.shape[0]

    @property
    def a(self) -> np.ndarray:
        """The blurred render (H, W, 3) float64, made on demand (24 bytes a pixel)."""
        assert self.sources is not None, "Measures made without its images"
        return gaussian_blur(self.sources[0][:self.height, :, :3], self.sigma)

    @property
    def b(self) -> np.ndarray:
        """The blurred reference (H, W, 3) float64, made on demand."""
        assert self.sources is not None, "Measures made without its images"
        return gaussian_blur(self.sources[1][:self.height, :, :3], self.sigma)

    def mae(self, region: np.ndarray | None = None) -> float:
        if region is None:
            return self.total
        return float(self.diff[region].mean(dtype=np.float64)) if region.any() else 0.0

    def iou(self, region: np.ndarray | None = None) -> float:
        inter, union = self.mask_a & self.mask_b, self.mask_a | self.mask_b
        if region is not None:
            inter, union = inter & region, union & region
        n = union.sum()
        return float(inter.sum() / n) if n else 1.0


def measure(render: np.ndarray, reference: np.ndarray, sigma: float = SIGMA) -> Measures:
    """Blur both (H, W, 3|4) uint8 images (over their common height) and mask them.

    Band by band of rows: each band is blurred with its halo of rows, so the figures are
    those of blurring the whole images, in a few MB of work arrays."""
    h = min(render.shape[0], reference.shape[0])
    w = render.shape[1]
    if reference.shape[1] != w:
        raise EngineError(f"the images differ in width: {w} and {reference.shape[1]} px")
    k, radius = _kernel(sigma)
    r = DILATE // 2
    diff = np.empty((h, w), np.float32)
    masks = np.empty((h, w), bool), np.empty((h, w), bool)
    total = 0.0
    for y0, y1 in _bands(h, w):
        e0, e1 = max(0, y0 - r), min(h, y1 + r)   # the rows the dilation of the band reads
        blurred = []
        for img, mask in zip((render, reference), masks, strict=True):
            b = _blur_rows(img[:h, :, :3], e0, e1, k, radius)
            mask[y0:y1] = max_filter(b @ LUMA > DRAWN_LUMA, DILATE)[y0 - e0:y1 - e0]
            blurred.append(b[y0 - e0:y1 - e0])
        d = np.abs(blurred[0] - blurred[1]).mean(axis=2)
        total += float(d.sum())
        diff[y0:y1] = d
    return Measures(diff, masks[0], masks[1], total / (h * w) if h * w else 0.0,
                    (render, reference), sigma)


def compare(render: np.ndarray, reference: np.ndarray, sigma: float = SIGMA
            ) -> tuple[float, float]:
    """(mean absolute RGB difference 0..255, IoU of dilated drawn masks), both blurred."""
    m = measure(render, reference, sigma)
    return m.mae(), m.iou()


# -- pictures ---------------------------------------------------------------------------------

# Heat map anchors: 0 black, then blue, red, yellow, white at full scale.
_HEAT = np.array([[0, 0, 0], [40, 40, 200], [220, 30, 30], [250, 220, 40], [255, 255, 255]],
                 dtype=np.float64)
HEAT_FULL_SCALE = 64.0   # a mean channel difference of 64 (of 255) is white


def heat_map(render: np.ndarray, reference: np.ndarray) -> np.ndarray:
    """(H, W, 3) uint8: the per-pixel mean absolute RGB difference (unblurred, so that every
    pixel that differs shows) through a black-blue-red-yellow-white scale."""
    h = min(render.shape[0], reference.shape[0])
    w = render.shape[1]
    out = np.empty((h, w, 3), np.uint8)
    for y0, y1 in _bands(h, w):   # band by band: the float64 steps stay a few MB
        out[y0:y1] = _heat_band(render[y0:y1], reference[y0:y1])
    return out


def _heat_band(render: np.ndarray, reference: np.ndarray) -> np.ndarray:
    """``heat_map`` of rows of the same height of both images."""
    d = np.abs(render[..., :3].astype(np.int16) - reference[..., :3].astype(np.int16))
    x = np.clip(d.mean(axis=2) / HEAT_FULL_SCALE, 0.0, 1.0) * (len(_HEAT) - 1)
    lo = np.minimum(x.astype(np.int64), len(_HEAT) - 2)
    f = (x - lo)[..., None]
    band: np.ndarray = ((1 - f) * _HEAT[lo] + f * _HEAT[lo + 1]).round().astype(np.uint8)
    return band


_GAP = 4       # pixels between the three pictures
_TITLE = 16    # the label strip above them


def side_by_side_picture(render: np.ndarray, reference: np.ndarray,
                         labels: tuple[str, str, str] | None = None) -> PILImage:
    """The Pillow image of render | reference | heat map, each labelled (see
    ``side_by_side_image``), pasted band by band: no full-size array besides the picture
    itself, which is what keeps ``compare --out`` under 20 bytes a pixel."""
    from PIL import Image, ImageDraw

    h = min(render.shape[0], reference.shape[0])
    w = render.shape[1]
    rw = min(w, reference.shape[1])
    labels = labels or ("render", "reference", "difference")
    out = Image.new("RGB", (3 * w + 2 * _GAP, h + _TITLE), (48, 48, 48))
    strip = Image.new("RGB", (out.width, _TITLE), (48, 48, 48))  # text stays in the strip
    draw = ImageDraw.Draw(strip)
    for i, text in enumerate(labels):
        draw.text((i * (w + _GAP) + 4, 2), text, fill=(235, 235, 235))
    out.paste(strip, (0, 0))
    for y0, y1 in _bands(h, w):
        y = _TITLE + y0
        out.paste(Image.fromarray(np.ascontiguousarray(render[y0:y1, :, :3]), "RGB"), (0, y))
        out.paste(Image.fromarray(np.ascontiguousarray(reference[y0:y1, :rw, :3]), "RGB"),
                  (w + _GAP, y))
        out.paste(Image.fromarray(_heat_band(render[y0:y1], reference[y0:y1, :w]), "RGB"),
                  (2 * (w + _GAP), y))
    return out


def side_by_side_image(render: np.ndarray, reference: np.ndarray,
                       labels: tuple[str, str, str] | None = None) -> np.ndarray:
    """(H + title, 3 W + 2 gaps, 3) uint8: render | reference | heat map, each labelled."""
    return np.asarray(side_by_side_picture(render, reference, labels))


def side_by_side(path: Path, render: np.ndarray, reference: np.ndarray,
                 labels: tuple[str, str, str] | None = None) -> Path:
    """Write render | reference | difference heat map to ``path`` (any image format)."""
    from ..io import write_picture

    return write_picture(path, side_by_side_picture(render, reference, labels))


def read_image(path: Path) -> np.ndarray:
    """(H, W, 3) uint8 RGB of an image file, or a one-line ``EngineError``: also for a
    file that is not a regular one (a FIFO, ``/dev/zero``: refused before it is opened, as
    every input is, ``generator.inputs``), one over the bound of an image file, an image
    over Pillow's decompression-bomb limit (``Image.MAX_IMAGE_PIXELS``, checked from the
    header before any pixel is decoded) and one that does not fit in memory."""
    import warnings

    from PIL import Image, UnidentifiedImageError

    from generator.inputs import InputError, open_input

    from ..names import name_refusal, short_name

    why = name_refusal(path)
    if why is not None:   # too long, a NUL: one short line
        raise EngineError(f"{short_name(path)}: {why}")
    limit = Image.MAX_IMAGE_PIXELS
    size = ""
    try:
        with warnings.catch_warnings():
            # Pillow only warns between one and two times its limit: refused below instead.
            warnings.simplefilter("ignore", Image.DecompressionBombWarning)
            with open_input(path, "image") as f, Image.open(f) as im:
                w, h = im.size
                size = f" {w}x{h}"
                if limit is not None and w * h > limit:
                    raise EngineError(f"{path}: the image is {w}x{h} ({w * h:,} pixels), "
                                      f"over the limit of {limit:,} pixels")
                if im.mode in ("P", "PA") and "transparency" in im.info:
                    # Through RGBA, as Pillow asks (its two-line warning otherwise).
                    return np.asarray(im.convert("RGBA").convert("RGB"))
                return np.asarray(im.convert("RGB"))
    except FileNotFoundError:
        raise EngineError(f"{path}: file not found") from None
    except InputError as exc:
        raise EngineError(f"{path}: cannot read image: {exc.strerror}") from None
    except Image.DecompressionBombError:
        raise EngineError(f"{path}: the image is over the limit of {limit:,} pixels"
                          ) from None
    except MemoryError:
        raise EngineError(f"{path}: not enough memory to read this{size} image") from None
    except (OSError, UnidentifiedImageError, ValueError, SyntaxError, EOFError) as exc:
        reason = " ".join(str(getattr(exc, "strerror", None) or exc).split())[:200]
        raise EngineError(f"{path}: cannot read image ({reason})") from None
