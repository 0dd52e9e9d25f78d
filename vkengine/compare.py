"""``vkengine compare``: a render (or a scene) against a reference screenshot.

The figures are the conformance tests' (tests/test_conformance.py uses these functions):
both images are blurred (Gaussian, sigma 1.5 px) so that a line a pixel off costs little,
then MAE is the mean absolute RGB difference (0..255) and IoU the intersection over union
of the drawn masks (luma > 20, dilated by 5 px). Screenshots of the course engine are whole
windows: the client area is cut out of the frame (``client_area``).

    vkengine compare SCENE.xml REFERENCE.png [--time T] [--out DIFF.png] [--json] [--objects]
    vkengine compare RENDER.png REFERENCE.png

Exit status: 0 pass, 1 fail (a figure beyond its threshold), 2 an error (unreadable file,
bad option).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import tempfile
from collections.abc import Iterator
from dataclasses import asdict, dataclass, field
from pathlib import Path
from xml.sax.saxutils import quoteattr

import numpy as np

from .errors import EngineError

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
DEFAULT = "default"   # a threshold not given: the conformance tests' value for the scene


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
    its left border (test_2_4.png is 513 wide) starts at x = 0. One cut short at the bottom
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
        return gaussian_blur(self.sources[0][:self.height, :, :3], self.sigma)

    @property
    def b(self) -> np.ndarray:
        """The blurred reference (H, W, 3) float64, made on demand."""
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
        d = np.abs(render[y0:y1, :, :3].astype(np.int16)
                   - reference[y0:y1, :, :3].astype(np.int16))
        x = np.clip(d.mean(axis=2) / HEAT_FULL_SCALE, 0.0, 1.0) * (len(_HEAT) - 1)
        lo = np.minimum(x.astype(np.int64), len(_HEAT) - 2)
        f = (x - lo)[..., None]
        out[y0:y1] = ((1 - f) * _HEAT[lo] + f * _HEAT[lo + 1]).round()
    return out


def side_by_side_image(render: np.ndarray, reference: np.ndarray,
                       labels: tuple[str, str, str] | None = None) -> np.ndarray:
    """(H + title, 3 W + 2 gaps, 3) uint8: render | reference | heat map, each labelled."""
    from PIL import Image, ImageDraw

    h = min(render.shape[0], reference.shape[0])
    w = render.shape[1]
    gap = 4
    labels = labels or ("render", "reference", "difference")
    title = 16
    out = np.full((h + title, 3 * w + 2 * gap, 3), 48, dtype=np.uint8)
    out[title:, :w] = render[:h, :, :3]
    out[title:, w + gap:w + gap + min(w, reference.shape[1])] = reference[:h, :w, :3]
    out[title:, 2 * (w + gap):] = heat_map(render, reference[:, :w])
    strip = Image.fromarray(out[:title], "RGB")   # the labels: drawn on the title strip only
    draw = ImageDraw.Draw(strip)
    for i, text in enumerate(labels):
        draw.text((i * (w + gap) + 4, 2), text, fill=(235, 235, 235))
    out[:title] = np.asarray(strip)
    return out


def side_by_side(path: Path, render: np.ndarray, reference: np.ndarray,
                 labels: tuple[str, str, str] | None = None) -> Path:
    """Write render | reference | difference heat map to ``path`` (any image format)."""
    from .api import write_image

    return write_image(path, side_by_side_image(render, reference, labels))


# -- per-object regions -----------------------------------------------------------------------

@dataclass
class Region:
    """A top-level group of the scene: its label and (H, W) bool screen mask (dilated)."""

    label: str
    mask: np.ndarray


def _id_color(k: int) -> tuple[int, int, int]:
    """Colour number ``k`` (1..215) of a 6-level-per-channel cube (black is 0)."""
    return (k // 36 % 6 * 51, k // 6 % 6 * 51, k % 6 * 51)


MAX_REGIONS = 215


def _xml(el: object, inner: dict[int, str]) -> str:
    """``el`` as XML text; ``inner[id(e)]`` is put first inside element ``e``."""
    attrs = "".join(f" {name}={quoteattr(value)}" for name, value in el.attrs.values())
    body = inner.get(id(el), "") + "".join(_xml(c, inner) for c in el.children)
    return f"<{el.tag}{attrs}>{body}</{el.tag}>"


def _top_groups(world: object) -> list[tuple[object, list]]:
    """(group, elements) per region: the groups at the first level with more than one,
    going through wrapper groups (one group holding all); a wrapper's own models (beside
    its groups) are a region of their own."""
    node = world
    while True:
        groups = [c for c in node.children if c.name == "group"]
        if len(groups) != 1:
            return [(g, [g]) for g in groups]
        g = groups[0]
        sub = [c for c in g.children if c.name == "group"]
        own = [c for c in g.children if c.name == "models"]
        if not sub:
            return [(g, [g])]
        if own:
            return [(g, own)] + [(s, [s]) for s in sub]
        node = g


def _models(el: object) -> list[object]:
    out, stack = [], [el]
    while stack:
        e = stack.pop()
        if e.name == "model":
            out.append(e)
        stack.extend(reversed(e.children))
    return out


def _id_color_xml(rgb: tuple[int, int, int]) -> str:
    black = ' R="0" G="0" B="0"'
    r, g, b = rgb
    return (f"<color><diffuse{black}/><ambient{black}/><specular{black}/>"
            f'<emissive R="{r}" G="{g}" B="{b}"/><shininess value="0"/></color>')


def _strip_materials(el: object, base: Path) -> None:
    """Every ``<texture>`` and ``<color>`` under ``el`` removed (those inside a model, those
    written after it as siblings, a glColor), and every model's file made absolute."""
    stack = [el]
    while stack:
        e = stack.pop()
        if e.name == "model" and "file" in e.attrs:
            name, file = e.attrs["file"]
            e.attrs["file"] = (name, str((base / file).resolve()))
        e.children = [c for c in e.children if c.name not in ("texture", "color")]
        stack.extend(e.children)


def id_scenes(scene_path: Path) -> tuple[list[str], list[str]]:
    """The scene's XML, once per ``MAX_REGIONS`` regions, with every model of region k of
    that pass in flat colour ``_id_color(k)`` and every other model black (lit by nothing:
    emissive only; textures and colours removed; model paths absolute), and the labels of
    all the regions."""
    from .scene import parse_xml

    world = parse_xml(scene_path.read_bytes(), str(scene_path)).root
    regions = _top_groups(world)
    _strip_materials(world, scene_path.parent)
    labels: list[str] = []
    region_models: list[list[object]] = []
    for group, elements in regions:
        models = [m for e in elements for m in _models(e)]
        names = [Path(m.attrs.get("file", ("", "?"))[1]).name for m in models]
        shown = ", ".join(dict.fromkeys(names[:3]))
        more = f" +{len(names) - 3}" if len(names) > 3 else ""
        own = " (own models)" if elements[0] is not group else ""
        labels.append(f"group at line {group.line}{own}: {shown or 'no models'}{more}")
        region_models.append(models)
    all_models = _models(world)
    texts = []
    for first in range(0, max(len(regions), 1), MAX_REGIONS):
        black = _id_color_xml((0, 0, 0))
        inner = {id(m): black for m in all_models}   # occludes, but is no region
        for k, models in enumerate(region_models[first:first + MAX_REGIONS], start=1):
            colour = _id_color_xml(_id_color(k))
            for m in models:
                inner[id(m)] = colour
        if not any(c.name == "lights" for c in world.children):
            # A scene without lights is drawn white: one light makes the materials count.
            inner[id(world)] = ('<lights><light type="directional" dirx="0" diry="0" '
                                'dirz="1"/></lights>')
        texts.append(_xml(world, inner))
    return texts, labels


def id_scene(scene_path: Path) -> tuple[str, list[str]]:
    """The first of ``id_scenes``: the XML of the first ``MAX_REGIONS`` regions' colours, and
    the labels of those regions."""
    texts, labels = id_scenes(scene_path)
    return texts[0], labels[:MAX_REGIONS]


def object_regions(scene_path: Path, width: int, height: int, time: float,
                   renderer: object) -> list[Region]:
    """One ``Region`` per top-level group: where it is drawn (filled, in front of the
    others) in a ``width`` x ``height`` render at ``time``, dilated like the masks. Over
    ``MAX_REGIONS`` groups the scene is drawn once per ``MAX_REGIONS`` of them."""
    texts, labels = id_scenes(scene_path)
    out: list[Region] = []
    with tempfile.TemporaryDirectory(prefix="vkengine-compare-") as tmp:
        xml = Path(tmp) / "ids.xml"
        for n, text in enumerate(texts):
            xml.write_text(text, encoding="utf-8")
            try:
                ids = renderer.render(xml, time, (width, height), polygon="fill",
                                      shading="gouraud", samples=1)[..., :3]
            except EngineError as exc:   # the copy's path and lines mean nothing to the user
                why = str(exc).replace(f"{xml}:", "").replace(str(xml), "").strip(" :")
                raise EngineError(f"{scene_path}: cannot render its objects' regions "
                                  f"({why})") from None
            # Nearest level per channel (51 apart): exact colours survive the UNORM trip.
            level = (ids.astype(np.int16) + 25) // 51
            k = level[..., 0] * 36 + level[..., 1] * 6 + level[..., 2]
            first = n * MAX_REGIONS
            for i, label in enumerate(labels[first:first + MAX_REGIONS], 1):
                out.append(Region(label, max_filter(k == i, DILATE)))
    return out


# -- the command ------------------------------------------------------------------------------

@dataclass
class Result:
    """One comparison: the figures, the thresholds and the verdict (JSON-ready)."""

    render: str
    reference: str
    reference_area: str
    size: tuple[int, int]
    mae: float
    iou: float
    max_mae: float | None
    min_iou: float | None
    passed: bool
    diff: str | None = None
    objects: list[dict] = field(default_factory=list)

    def lines(self) -> list[str]:
        def lim(v: float | None, op: str) -> str:
            return "" if v is None else f" ({op} {v:g})"

        out = [f"render:    {self.render} ({self.size[0]}x{self.size[1]})",
               f"reference: {self.reference} ({self.reference_area})",
               f"MAE {self.mae:.2f}{lim(self.max_mae, 'max')}   IoU {self.iou:.4f}"
               f"{lim(self.min_iou, 'min')}   {'PASS' if self.passed else 'FAIL'}"]
        if self.objects:
            worst = max(range(len(self.objects)), key=lambda i: self.objects[i]["mae"])
            out.append("per object (top-level groups; MAE and IoU within each's region):")
            for i, o in enumerate(self.objects):
                mark = "   <- largest error" if i == worst and len(self.objects) > 1 else ""
                out.append(f"  MAE {o['mae']:6.2f}  IoU {o['iou']:.4f}  {o['pixels']:7d} px  "
                           f"{o['label']}{mark}")
        if self.diff:
            out.append(f"wrote {self.diff} (render | reference | difference)")
        return out


def passes(mae: float, iou: float, max_mae: float | None, min_iou: float | None) -> bool:
    """The verdict: MAE at most ``max_mae`` and IoU at least ``min_iou`` (None: unchecked)."""
    return (max_mae is None or mae <= max_mae) and (min_iou is None or iou >= min_iou)


def thresholds_for(scene: object) -> tuple[float | None, float]:
    """The conformance tests' (max MAE, min IoU) for a scene of this kind."""
    if not scene.has_lights:
        return WIRE
    return TEXTURED if any(m.texture is not None for m in scene.materials) else LIT


def read_image(path: Path) -> np.ndarray:
    """(H, W, 3) uint8 RGB of an image file, or a one-line ``EngineError``: also for an
    image over Pillow's decompression-bomb limit (``Image.MAX_IMAGE_PIXELS``, checked from
    the header before any pixel is decoded) and one that does not fit in memory."""
    import warnings

    from PIL import Image, UnidentifiedImageError

    limit = Image.MAX_IMAGE_PIXELS
    size = ""
    try:
        with warnings.catch_warnings():
            # Pillow only warns between one and two times its limit: refused below instead.
            warnings.simplefilter("ignore", Image.DecompressionBombWarning)
            with Image.open(path) as im:
                w, h = im.size
                size = f" {w}x{h}"
                if limit is not None and w * h > limit:
                    raise EngineError(f"{path}: the image is {w}x{h} ({w * h:,} pixels), "
                                      f"over the limit of {limit:,} pixels")
                return np.asarray(im.convert("RGB"))
    except FileNotFoundError:
        raise EngineError(f"{path}: file not found") from None
    except Image.DecompressionBombError:
        raise EngineError(f"{path}: the image is over the limit of {limit:,} pixels"
                          ) from None
    except MemoryError:
        raise EngineError(f"{path}: not enough memory to read this{size} image") from None
    except (OSError, UnidentifiedImageError, ValueError, SyntaxError, EOFError) as exc:
        raise EngineError(f"{path}: cannot read image ({exc})") from None


def _same_file(a: Path, b: Path) -> bool:
    try:
        return a.exists() and b.exists() and a.samefile(b)
    except (OSError, ValueError):
        return False


def run_compare(source: Path, reference: Path, *, time: float = 0.0,
                max_mae: float | str | None = DEFAULT, min_iou: float | str | None = DEFAULT,
                axes: bool = True, shading: str = "gouraud",
                objects: bool = False, out: Path | None = None,
                renderer: object = None) -> tuple[Result, np.ndarray, np.ndarray]:
    """Compare a scene's render (``source`` .xml) or an image with ``reference``.

    A threshold None is not checked; ``DEFAULT`` takes the conformance tests' value for
    the scene's kind (an image against an image: the lit ones). Returns (result, the render
    (H, W, 3|4) uint8, the reference's client area (h, W, 3) uint8).
    """
    from .api import Renderer, check_output_file, image_format

    if out is not None:
        image_format(out)   # an unwritable --out fails before the render, not after
        check_output_file(out, "--out")   # in a folder that exists (none is made)
        for what, path in (("the reference", reference), ("the render", source)):
            if _same_file(out, path):
                raise EngineError(f"--out {out}: is {what} {path} (the difference picture "
                                  "would replace it): write it to another file")
    ref_full = read_image(reference)
    own = renderer is None
    renderer = renderer or Renderer()
    try:
        if source.suffix.lower() == ".xml":
            scene = Renderer.load(source)
            width, height = scene.width, scene.height
            try:
                ref, area = client_area(ref_full, width, height)
            except EngineError:
                # A reference of another size is a client area: render at its size.
                height, width = ref_full.shape[:2]
                ref, area = ref_full, f"{width}x{height}, the render's size"
            img = renderer.render(scene, time, (width, height), axes=axes, shading=shading)
            limits = thresholds_for(scene)
            label = f"{source} at t={time:g} s"
        else:
            if objects:
                raise EngineError("--objects needs a scene (SCENE.xml) to find the objects")
            img = read_image(source)
            height, width = img.shape[:2]
            try:
                ref, area = client_area(ref_full, width, height)
            except EngineError as exc:
                raise EngineError(f"{reference}: {exc}") from None
            limits = LIT
            label = str(source)
        max_mae = limits[0] if max_mae == DEFAULT else max_mae
        min_iou = limits[1] if min_iou == DEFAULT else min_iou
        m = measure(img, ref)
        mae, iou = m.mae(), m.iou()
        passed = passes(mae, iou, max_mae, min_iou)
        result = Result(label, str(reference), area, (width, height), round(mae, 4),
                        round(iou, 5), max_mae, min_iou, passed)
        if objects:
            h = m.height
            for reg in object_regions(source, width, height, time, renderer):
                mask = reg.mask[:h]
                result.objects.append({"label": reg.label, "pixels": int(mask.sum()),
                                       "mae": round(m.mae(mask), 4),
                                       "iou": round(m.iou(mask), 5)})
        del m   # its arrays are not needed by the picture
        if out is not None:
            labels = ("render", "reference", f"difference (MAE {mae:.2f}, IoU {iou:.3f})")
            result.diff = str(side_by_side(out, img, ref, labels))
    finally:
        if own:
            renderer.close()
    return result, img, ref


def _limit(text: str) -> float | str | None:
    if text == DEFAULT:   # argparse passes a string default through ``type`` too
        return DEFAULT
    if text.lower() in ("none", "off"):
        return None
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number (or 'none'): {text!r}") from None
    if not math.isfinite(v) or v < 0:
        raise argparse.ArgumentTypeError(f"must be a finite number >= 0: {text!r}")
    return v


def build_parser() -> argparse.ArgumentParser:
    from .commands import Parser, nonneg_float

    p = Parser(
        prog="vkengine compare",
        description="Compare a scene's render (SCENE.xml) or an image (RENDER.png) with a "
        "reference image, as the conformance tests do: MAE of the blurred images and IoU "
        "of the drawn masks, with pass/fail. A reference that is a window screenshot (the "
        "course's) is cropped to its client area. Exit 0 pass, 1 fail, 2 error.")
    p.add_argument("source", metavar="SCENE.xml|RENDER.png")
    p.add_argument("reference", metavar="REFERENCE.png")
    p.add_argument("--time", type=nonneg_float, default=0.0, metavar="T",
                   help="scene time in seconds (default 0)")
    p.add_argument("--out", metavar="DIFF.png", help="write render | reference | "
                   "difference heat map side by side to this image (.png .jpg .bmp .tif "
                   ".webp .gif; its folder must exist)")
    p.add_argument("--json", action="store_true", help="print the result as one JSON object")
    p.add_argument("--objects", action="store_true", help="also give the error within each "
                   "top-level group's screen region (SCENE.xml only)")
    p.add_argument("--max-mae", type=_limit, default=DEFAULT, metavar="X",
                   help="fail above this MAE (0..255; 'none': not checked). Default as the "
                   "conformance tests: 3 for lit scenes, 6 textured, none for wireframe "
                   "(and 3 for two images)")
    p.add_argument("--min-iou", type=_limit, default=DEFAULT, metavar="X",
                   help="fail below this IoU (default 0.98 lit, 0.9 wireframe)")
    p.add_argument("--no-axes", dest="axes", action="store_false",
                   help="render without the X, Y, Z axes (the course's screenshots show them)")
    p.add_argument("--shading", choices=("gouraud", "phong"), default="gouraud",
                   help="lighting of the render (default gouraud, per vertex, as the course)")
    return p


def main(argv: list[str]) -> int:
    from .commands import validation_exit

    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        result, _, _ = run_compare(
            Path(args.source), Path(args.reference), time=args.time, max_mae=args.max_mae,
            min_iou=args.min_iou, axes=args.axes, shading=args.shading,
            objects=args.objects, out=Path(args.out) if args.out else None)
    except EngineError as exc:
        print(f"vkengine compare: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("vkengine compare: interrupted", file=sys.stderr)
        return 130
    except MemoryError:
        print(f"vkengine compare: not enough memory to compare {args.source} with "
              f"{args.reference}", file=sys.stderr)
        return 2
    if args.json:
        print(json.dumps(asdict(result)))
    else:
        print("\n".join(result.lines()))
    return validation_exit(0 if result.passed else 1)
