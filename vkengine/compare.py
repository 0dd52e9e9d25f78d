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

def gaussian_blur(img: np.ndarray, sigma: float) -> np.ndarray:
    """Separable Gaussian blur of an (H, W, C) array, edges clamped; float64 result."""
    radius = int(np.ceil(3 * sigma))
    x = np.arange(-radius, radius + 1)
    k = np.exp(-(x ** 2) / (2 * sigma ** 2))
    k /= k.sum()
    out = img.astype(np.float64)
    for axis in (0, 1):
        pad = [(0, 0)] * out.ndim
        pad[axis] = (radius, radius)
        padded = np.pad(out, pad, mode="edge")
        acc = np.zeros_like(out)
        n = out.shape[axis]
        window = [slice(None)] * out.ndim
        for i, w in enumerate(k):
            window[axis] = slice(i, i + n)   # a view: no copy per tap
            acc += w * padded[tuple(window)]
        out = acc
    return out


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


@dataclass
class Measures:
    """Blurred images (H, W, 3) float64 and their drawn masks (H, W) bool, common height."""

    a: np.ndarray
    b: np.ndarray
    mask_a: np.ndarray
    mask_b: np.ndarray

    def mae(self, region: np.ndarray | None = None) -> float:
        diff = np.abs(self.a - self.b).mean(axis=2)
        if region is None:
            return float(diff.mean())
        return float(diff[region].mean()) if region.any() else 0.0

    def iou(self, region: np.ndarray | None = None) -> float:
        inter, union = self.mask_a & self.mask_b, self.mask_a | self.mask_b
        if region is not None:
            inter, union = inter & region, union & region
        n = union.sum()
        return float(inter.sum() / n) if n else 1.0


def measure(render: np.ndarray, reference: np.ndarray, sigma: float = SIGMA) -> Measures:
    """Blur both (H, W, 3|4) uint8 images (over their common height) and mask them."""
    h = min(render.shape[0], reference.shape[0])
    a = gaussian_blur(render[:h, :, :3], sigma)
    b = gaussian_blur(reference[:h, :, :3], sigma)
    return Measures(a, b, drawn_mask(a), drawn_mask(b))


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
    d = np.abs(render[:h, :, :3].astype(np.int16) - reference[:h, :, :3].astype(np.int16))
    x = np.clip(d.mean(axis=2) / HEAT_FULL_SCALE, 0.0, 1.0) * (len(_HEAT) - 1)
    lo = np.minimum(x.astype(np.int64), len(_HEAT) - 2)
    f = (x - lo)[..., None]
    return ((1 - f) * _HEAT[lo] + f * _HEAT[lo + 1]).round().astype(np.uint8)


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
    panels = (render[:h, :, :3], reference[:h, :w, :3], heat_map(render, reference[:, :w]))
    for i, panel in enumerate(panels):
        x = i * (w + gap)
        out[title:, x:x + panel.shape[1]] = panel
    img = Image.fromarray(out, "RGB")
    draw = ImageDraw.Draw(img)
    for i, text in enumerate(labels):
        draw.text((i * (w + gap) + 4, 2), text, fill=(235, 235, 235))
    return np.asarray(img)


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


def id_scene(scene_path: Path) -> tuple[str, list[str]]:
    """The scene's XML with every model of region k in flat colour ``_id_color(k)`` (lit
    by nothing: emissive only; textures removed; model paths absolute), and the labels."""
    from .scene._xml import parse_xml

    world = parse_xml(scene_path.read_bytes(), str(scene_path)).root
    regions = _top_groups(world)[:MAX_REGIONS]
    labels: list[str] = []
    inner: dict[int, str] = {}
    black = ' R="0" G="0" B="0"'
    for k, (group, elements) in enumerate(regions, start=1):
        models = [m for e in elements for m in _models(e)]
        names = [Path(m.attrs.get("file", ("", "?"))[1]).name for m in models]
        shown = ", ".join(dict.fromkeys(names[:3]))
        more = f" +{len(names) - 3}" if len(names) > 3 else ""
        own = " (own models)" if elements[0] is not group else ""
        labels.append(f"group at line {group.line}{own}: {shown or 'no models'}{more}")
        r, g, b = _id_color(k)
        for m in models:
            name, file = m.attrs.get("file", ("file", ""))
            m.attrs["file"] = (name, str((scene_path.parent / file).resolve()))
            m.children = [c for c in m.children if c.name not in ("texture", "color")]
            inner[id(m)] = (f"<color><diffuse{black}/><ambient{black}/><specular{black}/>"
                            f'<emissive R="{r}" G="{g}" B="{b}"/><shininess value="0"/>'
                            "</color>")
    if not any(c.name == "lights" for c in world.children):
        # A scene without lights is drawn white: one light makes the materials count.
        inner[id(world)] = ('<lights><light type="directional" dirx="0" diry="0" dirz="1"/>'
                            "</lights>")
    return _xml(world, inner), labels


def object_regions(scene_path: Path, width: int, height: int, time: float,
                   renderer: object) -> list[Region]:
    """One ``Region`` per top-level group: where it is drawn (filled, in front of the
    others) in a ``width`` x ``height`` render at ``time``, dilated like the masks."""
    text, labels = id_scene(scene_path)
    with tempfile.TemporaryDirectory(prefix="vkengine-compare-") as tmp:
        xml = Path(tmp) / scene_path.name
        xml.write_text(text, encoding="utf-8")
        ids = renderer.render(xml, time, (width, height), polygon="fill", shading="gouraud",
                              samples=1)[..., :3].astype(np.int64)
    # Nearest level per channel (51 apart): exact colours survive the UNORM round trip.
    level = (ids + 25) // 51
    k = level[..., 0] * 36 + level[..., 1] * 6 + level[..., 2]
    return [Region(label, max_filter(k == i, DILATE)) for i, label in enumerate(labels, 1)]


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
    """(H, W, 3) uint8 RGB of an image file, or a one-line ``EngineError``."""
    from PIL import Image, UnidentifiedImageError

    try:
        with Image.open(path) as im:
            return np.asarray(im.convert("RGB"))
    except FileNotFoundError:
        raise EngineError(f"{path}: file not found") from None
    except (OSError, UnidentifiedImageError, ValueError, Image.DecompressionBombError) as exc:
        raise EngineError(f"{path}: cannot read image ({exc})") from None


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
            h = m.a.shape[0]
            for reg in object_regions(source, width, height, time, renderer):
                mask = reg.mask[:h]
                result.objects.append({"label": reg.label, "pixels": int(mask.sum()),
                                       "mae": round(m.mae(mask), 4),
                                       "iou": round(m.iou(mask), 5)})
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
    from .cli import _nonneg_float, _Parser

    p = _Parser(
        prog="vkengine compare",
        description="Compare a scene's render (SCENE.xml) or an image (RENDER.png) with a "
        "reference image, as the conformance tests do: MAE of the blurred images and IoU "
        "of the drawn masks, with pass/fail. A reference that is a window screenshot (the "
        "course's) is cropped to its client area. Exit 0 pass, 1 fail, 2 error.")
    p.add_argument("source", metavar="SCENE.xml|RENDER.png")
    p.add_argument("reference", metavar="REFERENCE.png")
    p.add_argument("--time", type=_nonneg_float, default=0.0, metavar="T",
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
    from .cli import _validation_exit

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
    if args.json:
        print(json.dumps(asdict(result)))
    else:
        print("\n".join(result.lines()))
    return _validation_exit(0 if result.passed else 1)
