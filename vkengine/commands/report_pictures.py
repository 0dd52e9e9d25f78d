"""The pictures of ``vkengine batch --report``: thumbnails (JPEG, max-pooled where a
picture is sparse), the difference heat maps (palette PNGs of ``heat_index``) and the object
regions drawn on a render. Pillow does the work, in C; the batch's workers make them while
the render is in memory (``worker_pictures``).
"""

from __future__ import annotations

import io
from pathlib import Path
from typing import TYPE_CHECKING, NotRequired, TypedDict

import numpy as np

if TYPE_CHECKING:
    from PIL.Image import Image as PILImage

THUMB = 256   # the long side of a thumbnail, in pixels
# Object regions on a render: outline colours (and the table's swatches).
PALETTE = ((255, 80, 80), (80, 200, 255), (255, 210, 60), (120, 230, 120), (230, 120, 255),
           (255, 150, 60), (60, 255, 210), (255, 120, 190), (180, 180, 255), (200, 255, 120))

_PALETTE_CACHE: list[int] = []


class Pictures(TypedDict):
    """One render's pictures (``make_pictures``): its (width, height), its thumbnail (the
    encoded bytes and their extension) and, against a reference, the heat map and its
    thumbnail (PNG bytes)."""

    size: tuple[int, int]
    thumb: bytes
    thumb_ext: str
    heat: NotRequired[bytes]
    heat_thumb: NotRequired[bytes]


def heat_palette() -> list[int]:
    """768 ints: the RGB of ``compare.heat_map``'s scale for a mean difference 0..255, so a
    heat map is a palette picture of ``heat_index`` (a fraction of the work and size)."""
    if not _PALETTE_CACHE:
        from .compare_measures import heat_map

        levels = np.repeat(np.arange(256, dtype=np.uint8)[None, :, None], 3, axis=2)
        _PALETTE_CACHE.extend(heat_map(levels, np.zeros_like(levels))[0].ravel().tolist())
    return _PALETTE_CACHE


def heat_index(render: np.ndarray, reference: np.ndarray) -> np.ndarray:
    """(h, w) uint8: the mean absolute RGB difference per pixel (unblurred, rounded)
    over the two images' common area; colour it with ``heat_palette``."""
    h = min(render.shape[0], reference.shape[0])
    w = min(render.shape[1], reference.shape[1])
    s = np.ones((h, w), np.uint16)   # + 1: rounded
    for c in range(3):   # a channel at a time: 2-D views, no (h, w, 3) temporaries
        a, b = render[:h, :w, c], reference[:h, :w, c]
        s += np.maximum(a, b) - np.minimum(a, b)
    s //= 3
    return s.astype(np.uint8)


def _pool(a: np.ndarray, k: int) -> np.ndarray:
    """``a`` (H, W[, C]) max-pooled by ``k`` (zeros beyond the edges)."""
    h, w = a.shape[:2]
    ph, pw = -(-h // k) * k, -(-w // k) * k
    if (ph, pw) != (h, w):
        padded = np.zeros((ph, pw, *a.shape[2:]), a.dtype)
        padded[:h, :w] = a
        a = padded
    out = a[0::k, 0::k].copy()
    for dy in range(k):
        for dx in range(k):
            if dy or dx:
                np.maximum(out, a[dy::k, dx::k], out=out)
    return out


def _factor(h: int, w: int) -> int:
    return max(1, -(-max(h, w) // THUMB))


def _png(im: PILImage) -> bytes:
    buf = io.BytesIO()
    im.save(buf, format="PNG", compress_level=1)
    return buf.getvalue()


def _image(pixels: np.ndarray) -> PILImage:
    """(H, W, 3|4) uint8 as a Pillow RGB image (a C copy, no numpy temporaries)."""
    from PIL import Image

    if pixels.ndim == 3 and pixels.shape[2] == 4 and pixels.flags.c_contiguous:
        return Image.fromarray(pixels, "RGBA").convert("RGB")
    return Image.fromarray(np.ascontiguousarray(pixels[..., :3]), "RGB")


def _max_pool(im: PILImage, k: int) -> PILImage:
    """A Pillow image max-pooled by ``k``: the lightest of the k x k phases, each sampled
    by an affine nearest-neighbour transform (all in C)."""
    from PIL import Image, ImageChops

    w, h = im.size
    size = (-(-w // k), -(-h // k))
    out: PILImage | None = None
    for dy in range(k):
        for dx in range(k):
            # Output pixel i samples floor(k * (i + 0.5) + c) = k * i + dx.
            c, f = dx - k / 2 + 0.25, dy - k / 2 + 0.25
            phase = im.transform(size, Image.Transform.AFFINE, (k, 0, c, 0, k, f),
                                 Image.Resampling.NEAREST)
            out = phase if out is None else ImageChops.lighter(out, phase)
    assert out is not None  # k >= 1: one phase at least
    return out


def _thumbnail(im: PILImage) -> tuple[bytes, str]:
    from PIL import Image

    k = _factor(im.size[1], im.size[0])
    if k > 1:
        probe = np.asarray(im.resize((64, 64), Image.Resampling.NEAREST))
        sparse = float((probe.max(axis=2) > 20).mean()) < 0.25
        im = _max_pool(im, k) if sparse else im.reduce(k)
    buf = io.BytesIO()
    im.save(buf, format="JPEG", quality=92, subsampling=0)   # 4:4:4: thin colour lines
    return buf.getvalue(), ".jpg"


def thumbnail(pixels: np.ndarray) -> tuple[bytes, str]:
    """(the encoded thumbnail, its extension) of (H, W, 3|4) ``pixels``: at most ``THUMB``
    px on the long side, as JPEG (quality 92, no chroma subsampling: a fifth of a PNG's
    time). Sparse pictures (wireframes: under a quarter drawn) are max-pooled, so that
    one-pixel lines stay bright; filled ones are box-filtered."""
    return _thumbnail(_image(pixels))


def worker_pictures(pixels: np.ndarray, reference: np.ndarray | None,
                    failing: np.ndarray | None = None) -> Pictures:
    """What the report shows of one render, made in a batch worker while the render is in
    memory (no image is decoded again): ``make_pictures``."""
    return make_pictures(pixels, reference, failing)


def make_pictures(pixels: np.ndarray, reference: np.ndarray | None,
                  failing: np.ndarray | None = None) -> Pictures:
    """One render's size, its thumbnail and, against ``reference`` (its client area), the
    heat map and its thumbnail, encoded (PNG or JPEG bytes). Pillow does the work (in C).
    ``failing`` (H, W) bool: the regions of the objects that failed, outlined on the
    render's thumbnail (``grading.outline``)."""
    from PIL import ImageChops

    from .grading import outline

    im = _image(pixels)
    if failing is not None:
        scale = _factor(pixels.shape[0], pixels.shape[1])
        thick = _image(outline(pixels, failing, width=2 * scale))
        thumb, ext = _thumbnail(thick)
    else:
        thumb, ext = _thumbnail(im)
    out: Pictures = {"size": im.size, "thumb": thumb, "thumb_ext": ext}
    if reference is not None:
        ref = _image(reference)
        w, h = min(im.size[0], ref.size[0]), min(im.size[1], ref.size[1])
        if (w, h) != im.size:
            im = im.crop((0, 0, w, h))
        if (w, h) != ref.size:
            ref = ref.crop((0, 0, w, h))
        # The mean of the channels' absolute differences, rounded: ``heat_index``.
        full = ImageChops.difference(im, ref).convert("L", matrix=(1 / 3, 1 / 3, 1 / 3, 0))
        small = _max_pool(full, _factor(h, w))
        for pic in (full, small):
            pic.putpalette(_palette_bytes())
        out["heat"], out["heat_thumb"] = _png(full), _png(small)
    return out


_PALETTE_BYTES: list[bytes] = []


def _palette_bytes() -> bytes:
    if not _PALETTE_BYTES:
        _PALETTE_BYTES.append(bytes(heat_palette()))
    return _PALETTE_BYTES[0]


def regions_picture(render: np.ndarray, labels: np.ndarray) -> np.ndarray:
    """The render with each object region (``labels``: 1 + region index, 0 none) tinted
    and outlined in its palette colour, and numbered as in the page's table."""
    from PIL import Image, ImageDraw

    h = min(render.shape[0], labels.shape[0])
    out = render[:h, :, :3].astype(np.float32)
    lab = labels[:h, :render.shape[1]].astype(np.int32)
    colours = np.array([(0, 0, 0), *[PALETTE[i % len(PALETTE)] for i in range(255)]],
                       np.float32)
    inside = lab > 0
    out[inside] = 0.7 * out[inside] + 0.3 * colours[lab[inside]]
    edge = np.zeros_like(inside)
    for a, b in ((np.s_[1:], np.s_[:-1]), (np.s_[:-1], np.s_[1:])):
        edge[a] |= lab[a] != lab[b]
        edge[:, a] |= lab[:, a] != lab[:, b]
    edge &= inside
    out[edge] = colours[lab[edge]]
    im = Image.fromarray(out.round().astype(np.uint8), "RGB")
    draw = ImageDraw.Draw(im)
    for k in np.unique(lab[inside]):
        ys, xs = np.nonzero(lab == k)
        x, y = int(xs.min()) + 2, int(ys.min()) + 2
        draw.rectangle((x - 2, y - 1, x + 6 * len(str(k)) + 1, y + 10), fill=(0, 0, 0))
        draw.text((x, y - 1), str(k), fill=tuple(int(c) for c in colours[k]))
    return np.asarray(im)


def read_picture(path: Path) -> np.ndarray | None:
    """(H, W, 3) uint8 of an image file, or None where it cannot be read as the batch's
    inputs are (``compare.read_image``: regular files only, the pixel limit checked before
    decoding, a corrupt file): the report then shows the row without that picture."""
    from ..errors import EngineError
    from .compare_measures import read_image

    try:
        return read_image(path)
    except EngineError:
        return None
