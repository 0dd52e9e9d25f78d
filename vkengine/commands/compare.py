"""``vkengine compare``: a render (or a scene) against a reference screenshot.

The figures are the conformance tests' (tests/rendering/test_conformance.py uses these functions):
both images are blurred (Gaussian, sigma 1.5 px) so that a line a pixel off costs little,
then MAE is the mean absolute RGB difference (0..255) and IoU the intersection over union
of the drawn masks (luma > 20, dilated by 5 px). Screenshots of the course engine are whole
windows: the client area is cut out of the frame (``client_area``).

A reference this engine wrote carries how it was made in its PNG text chunks
(``vkengine.provenance``): it is rendered again in that look, at that time and size, and
judged object by object with thresholds measured for that job (``vkengine.commands.grading``).

    vkengine compare SCENE.xml REFERENCE.png [--time T] [--out DIFF.png] [--json] [--objects]
    vkengine compare RENDER.png REFERENCE.png

Exit status: 0 pass, 1 fail (a figure beyond its threshold), 2 an error (unreadable file,
bad option).
"""

from __future__ import annotations

import argparse
import json
import math
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Final, Literal

import numpy as np

from ..errors import EngineError, printable
from ..modes import Shading
from .compare_measures import (  # noqa: F401  (the figures, importable from here too)
    BAND_PIXELS,
    DILATE,
    DRAWN_LUMA,
    FRAME_X,
    FRAME_Y,
    HEAT_FULL_SCALE,
    LIT,
    LUMA,
    MAX_FRAME_H,
    MAX_FRAME_W,
    SIGMA,
    TEXTURED,
    WIRE,
    Measures,
    client_area,
    compare,
    crop_client,
    drawn_mask,
    gaussian_blur,
    heat_map,
    max_filter,
    measure,
    read_image,
    side_by_side,
    side_by_side_image,
    side_by_side_picture,
)
from .compare_regions import (  # noqa: F401  (the regions, importable from here too)
    MAX_REGIONS,
    Region,
    id_scene,
    id_scenes,
    object_regions,
)
from .grading import whole_reason

if TYPE_CHECKING:
    from ..api import Renderer
    from ..provenance import Look
    from ..scene import Scene

Default = Literal["default"]
DEFAULT: Final = "default"   # a threshold not given: the conformance tests' value for the scene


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
    reason: str = ""                     # why it failed (empty: it passed)
    failed_objects: list[str] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)   # what could not be reproduced
    job: str = "images"    # "own reference", "course screenshot" or "images"
    show_objects: bool = field(default=False, repr=False)

    def lines(self) -> list[str]:
        def lim(v: float | None, op: str) -> str:
            return "" if v is None else f" ({op} {v:g})"

        out = [f"render:    {self.render} ({self.size[0]}x{self.size[1]})",
               f"reference: {self.reference} ({self.reference_area})",
               f"MAE {self.mae:.2f}{lim(self.max_mae, 'max')}   IoU {self.iou:.4f}"
               f"{lim(self.min_iou, 'min')}   {'PASS' if self.passed else 'FAIL'}"]
        out += [f"note: {n}" for n in self.notes]
        if self.reason:
            out.append(f"why: {self.reason}")
        if self.objects and self.show_objects:
            worst = max(range(len(self.objects)), key=lambda i: self.objects[i]["mae"])
            out.append("per object (top-level groups; MAE and IoU within each's region):")
            for i, o in enumerate(self.objects):
                mark = "   <- largest error" if i == worst and len(self.objects) > 1 else ""
                why = f"   FAIL: {o['why']}" if o.get("why") else ""
                out.append(f"  MAE {o['mae']:6.2f}  IoU {o['iou']:.4f}  {o['pixels']:7d} px  "
                           f"{o['label']}{mark}{why}")
        if self.diff:
            out.append(f"wrote {self.diff} (render | reference | difference)")
        return out


def _check_tree(scene: Scene, allow: tuple[Path, ...]) -> None:
    """A one-line ``EngineError`` for a model or texture outside the folders ``allow``
    (the scene's, as named, and ``--allow-dir``'s), before any is read."""
    from ..scene.files import outside_tree

    problem = outside_tree(scene.path, scene.file_lines, [p.resolve() for p in allow])
    if problem is not None:
        raise EngineError(problem)


def passes(mae: float, iou: float, max_mae: float | None, min_iou: float | None) -> bool:
    """The verdict: MAE at most ``max_mae`` and IoU at least ``min_iou`` (None: unchecked)."""
    return (max_mae is None or mae <= max_mae) and (min_iou is None or iou >= min_iou)


def thresholds_for(scene: Scene) -> tuple[float | None, float]:
    """The conformance tests' (max MAE, min IoU) for a scene of this kind (a scene drawn
    filled and unlit, ``Scene.filled_unlit``, is judged as a filled one, not a wireframe)."""
    if not scene.has_lights and not scene.filled_unlit:
        return WIRE
    return TEXTURED if any(m.texture is not None for m in scene.materials) else LIT


def _same_file(a: Path, b: Path) -> bool:
    try:
        return a.exists() and b.exists() and a.samefile(b)
    except (OSError, ValueError):
        return False


def run_compare(source: Path, reference: Path, *, time: float | None = None,
                max_mae: float | Default | None = DEFAULT,
                min_iou: float | Default | None = DEFAULT,
                axes: bool | None = None, shading: Shading | None = None,
                objects: bool = False, out: Path | None = None,
                renderer: Renderer | None = None, allow: tuple[Path, ...] = ()
                ) -> tuple[Result, np.ndarray, np.ndarray]:
    """Compare a scene's render (``source`` .xml) or an image with ``reference``.

    The scene's model and texture files are read only from its folder's tree and those of
    ``allow`` (``--allow-dir``): a file outside is one line, unread.

    A reference this engine wrote (its PNG text chunks, ``vkengine.provenance``) is
    compared in the look it was made in, at its time and size, with the thresholds of
    that job (``grading.OWN``, and every object's ``grading.OWN_OBJECT``); ``time``,
    ``axes`` and ``shading`` given override it (with a note). Any other reference (a
    course screenshot) is compared in the course's look (axes, Gouraud) at ``time``
    (default 0) with the conformance tests' thresholds. A threshold None is not
    checked; ``DEFAULT`` takes the job's value. Returns (result, the render (H, W, 3|4)
    uint8, the reference's client area (h, W, 3) uint8).
    """
    from ..api import Renderer
    from ..io import check_output_file, image_format
    from ..provenance import read_look

    if out is not None:
        image_format(out)   # an unwritable --out fails before the render, not after
        check_output_file(out, "--out")   # in a folder that exists (none is made)
        for what, path in (("the reference", reference), ("the render", source)):
            if _same_file(out, path):
                raise EngineError(f"--out {out}: is {what} {path} (the difference picture "
                                  "would replace it): write it to another file")
    ref_full = read_image(reference)
    look = read_look(reference)
    own = renderer is None
    renderer = renderer or Renderer()
    try:
        if source.suffix.lower() == ".xml":
            result, img, ref = _compare_scene(source, reference, ref_full, look, renderer,
                                              time, axes, shading, (max_mae, min_iou),
                                              allow=allow, out=out)
        else:
            if objects:
                raise EngineError("--objects needs a scene (SCENE.xml) to find the objects")
            img = read_image(source)
            height, width = img.shape[:2]
            try:
                ref, area = client_area(ref_full, width, height)
            except EngineError as exc:
                raise EngineError(f"{reference}: {exc}") from None
            limits = _limits(LIT, max_mae, min_iou)
            m = measure(img, ref)
            mae, iou = m.mae(), m.iou()
            result = Result(str(source), str(reference), area, (width, height),
                            round(mae, 4), round(iou, 5), *limits,
                            passes(mae, iou, *limits))
            if not result.passed:
                result.reason = whole_reason(mae, iou, limits)
        result.show_objects = objects
        if out is not None:
            labels = ("render", "reference", f"difference (MAE {result.mae:.2f}, IoU "
                      f"{result.iou:.3f})")
            result.diff = str(side_by_side(out, img, ref, labels))
    finally:
        if own:
            renderer.close()
    return result, img, ref


def _limits(kind: tuple[float | None, float | None], max_mae: float | Default | None,
            min_iou: float | Default | None) -> tuple[float | None, float | None]:
    return (kind[0] if max_mae == DEFAULT else max_mae,
            kind[1] if min_iou == DEFAULT else min_iou)


def _compare_scene(source: Path, reference: Path, ref_full: np.ndarray, look: Look | None,
                   renderer: Renderer, time: float | None, axes: bool | None,
                   shading: Shading | None, given: tuple[float | Default | None, ...], *,
                   allow: tuple[Path, ...] = (), out: Path | None = None
                   ) -> tuple[Result, np.ndarray, np.ndarray]:
    """``run_compare`` of a scene: rendered in the reference's look (or the course's),
    measured, and judged object by object (``grading.judge``)."""
    from ..api import Renderer
    from ..provenance import read_objects, scene_name
    from .grading import OWN, OWN_OBJECT, judge

    scene = Renderer.load(source)
    _check_tree(scene, (source.absolute().parent, *allow))
    if out is not None:   # not one of the files the scene reads either
        from ..io import check_not_input

        check_not_input(out, scene.file_lines, "--out")
    notes: list[str] = []
    if look is not None:
        options, t, (width, height) = look.options(), look.time, look.size
        if look.scene != scene_name(source):
            notes.append(f"the reference was made from {look.scene}, not {source.name}: "
                         "compared all the same")
        for name, value, made in (("time", time, look.time), ("axes", axes, look.axes),
                                  ("shading", shading, look.shading)):
            if value is not None and value != made:
                notes.append(f"--{name} {value} given: the reference was made with "
                             f"{made}, so the figures do not say whether it matches")
                if name == "time":
                    t = float(value)
                else:
                    options[name] = value  # type: ignore[literal-required]
        ref, area = ref_full[..., :3], f"{ref_full.shape[1]}x{ref_full.shape[0]}, made by " \
            f"{look.software or 'vkengine'}: {look.describe()}"
        if (ref_full.shape[1], ref_full.shape[0]) != (width, height):
            raise EngineError(f"{reference}: the image is {ref_full.shape[1]}x"
                              f"{ref_full.shape[0]}, its text chunks say {width}x{height}")
        limits, per_object = _limits(OWN, *given), OWN_OBJECT
    else:
        t = 0.0 if time is None else time
        options = {"axes": True if axes is None else axes,
                   "shading": shading or "gouraud"}
        width, height = scene.width, scene.height
        try:
            ref, area = client_area(ref_full, width, height)
        except EngineError:
            # A reference of another size is a client area: render at its size.
            height, width = ref_full.shape[:2]
            ref, area = ref_full, f"{width}x{height}, the render's size"
        limits, per_object = _limits(thresholds_for(scene), *given), None
    img = renderer.render(scene, t, (width, height), **options)
    m = measure(img, ref)
    regions = object_regions(source, width, height, t, renderer)
    v = judge(m, regions, limits, per_object, read_objects(reference) if look else [])
    result = Result(f"{source} at t={t:g} s", str(reference), area, (width, height),
                    round(m.mae(), 4), round(m.iou(), 5), *limits, v.passed,
                    objects=v.objects, reason=v.reason, failed_objects=v.failed_objects,
                    notes=notes, job="own reference" if look else "course screenshot")
    return result, img, ref


def _limit(text: str) -> float | Default | None:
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
    from .common import Parser, nonneg_float

    p = Parser(
        prog="vkengine compare",
        description="Compare a scene's render (SCENE.xml) or an image (RENDER.png) with a "
        "reference image, as the conformance tests do: MAE of the blurred images and IoU "
        "of the drawn masks, with pass/fail. A reference that is a window screenshot (the "
        "course's) is cropped to its client area. Exit 0 pass, 1 fail, 2 error.")
    p.add_argument("source", metavar="SCENE.xml|RENDER.png")
    p.add_argument("reference", metavar="REFERENCE.png")
    p.add_argument("--time", type=nonneg_float, default=None, metavar="T",
                   help="scene time in seconds (default: the reference's, as its PNG text "
                   "chunks say when this engine made it; else 0)")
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
    p.add_argument("--no-axes", dest="axes", action="store_false", default=None,
                   help="render without the X, Y, Z axes (the course's screenshots show them; "
                   "a reference this engine made: as it was made)")
    p.add_argument("--shading", choices=("gouraud", "phong"), default=None,
                   help="lighting of the render (default gouraud, per vertex, as the course; "
                   "a reference this engine made: as it was made)")
    p.add_argument("--allow-dir", action="append", default=[], metavar="DIR",
                   help="also read the scene's models and textures from DIR's folder tree "
                   "(repeatable; by default only the scene's folder tree)")
    return p


def main(argv: list[str]) -> int:
    from .common import guarded, validation_exit

    parser = build_parser()
    args = parser.parse_args(argv)

    def body() -> int:
        result, _, _ = run_compare(
            Path(args.source), Path(args.reference), time=args.time, max_mae=args.max_mae,
            min_iou=args.min_iou, axes=args.axes, shading=args.shading,
            objects=args.objects, out=Path(args.out) if args.out else None,
            allow=tuple(Path(d) for d in args.allow_dir))
        if args.json:
            record = asdict(result)
            del record["show_objects"]
            print(json.dumps(record))
        else:
            print("\n".join(printable(line) for line in result.lines()))
        return validation_exit(0 if result.passed else 1)

    return guarded("vkengine compare", body, status=2, memory="not enough memory to "
                   f"compare {args.source} with {args.reference}")
