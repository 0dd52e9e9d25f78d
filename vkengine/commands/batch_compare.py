"""``vkengine batch --compare``: each reference of a scene compared with its render, in a
batch worker (``compare_all``, ``compare_one``): a course screenshot at the first time with
the conformance thresholds, a reference this engine made in its look at its time, judged
object by object (``vkengine.commands.grading``).
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

from ..errors import EngineError

if TYPE_CHECKING:
    import numpy as np

    from ..api import RenderArgs, Renderer
    from ..scene import Scene
    from .batch_plan import Job, Outcome
    from .compare_regions import Region


Shown = dict[int, tuple["np.ndarray", "np.ndarray | None", "np.ndarray | None"]]


def compare_all(job: Job, scene: Scene, frames: dict[int, np.ndarray], options: RenderArgs,
                result: Outcome, renderer: Renderer) -> Shown:
    """Every reference of ``job`` compared (``compare_one``); the ``Outcome``'s figures are
    the worst comparison's, ``passed`` whether all passed, ``regions`` the first time's.
    Returns, per time index, what the report shows: (the compared render, the reference's
    client area, the failing regions)."""
    from .compare import side_by_side

    shown: Shown = {}
    worst = None
    for ref_path in job.references:
        c, pixels, ref, labels, failing = compare_one(job, scene, ref_path, frames, options,
                                                     renderer)
        result.comparisons.append(c)
        if c["k"] is not None and c["k"] not in shown:
            shown[c["k"]] = (pixels, ref, failing)
            if c["k"] == 0:   # the report pictures the first time's regions (--objects)
                result.regions = labels
        if worst is None or (not c["passed"], c["mae"]) > (not worst[0]["passed"],
                                                           worst[0]["mae"]):
            worst = (c, pixels, ref, labels)
    if worst is None:
        return shown
    c, pixels, ref, labels = worst
    result.mae, result.iou, result.max_mae, result.min_iou = (
        c["mae"], c["iou"], c["max_mae"], c["min_iou"])
    result.passed = all(x["passed"] for x in result.comparisons)
    result.objects = c["objects"]
    if not result.passed:
        assert job.diff is not None and job.reference is not None  # plan() names both
        side_by_side(job.diff, pixels, ref, (
            "render", f"reference {Path(c['reference']).name}",
            f"difference (MAE {c['mae']:.2f}, IoU {c['iou']:.3f})"))
    return shown


def compare_one(job: Job, scene: Scene, ref_path: Path, frames: dict[int, np.ndarray],
                options: RenderArgs, renderer: Renderer
                ) -> tuple[dict, np.ndarray, np.ndarray, np.ndarray | None, np.ndarray | None]:
    """One reference compared: a course screenshot with the first time's render (the
    conformance thresholds), one this engine made with a render in its look at its time
    (the batch's own where it is the same, else drawn again), judged object by object.
    Returns (the comparison's record, the render, the reference's client area, the
    regions' labels (H, W) uint8 or None, the failing regions (H, W) bool or None)."""
    from ..provenance import read_look, read_objects, scene_name
    from .compare import client_area, measure, read_image, thresholds_for
    from .grading import OWN, OWN_OBJECT, judge

    ref_full = read_image(ref_path)
    look = read_look(ref_path)
    notes = []
    if look is None:
        k: int | None = 0
        t, pixels = job.times[0], frames[0]
        ref, _ = client_area(ref_full, pixels.shape[1], pixels.shape[0])
        whole, per_object = thresholds_for(scene), None
    else:
        t = look.time
        k = job.times.index(t) if t in job.times else None
        own = frames.get(k) if k is not None else None
        if (own is None or (own.shape[1], own.shape[0]) != look.size
                or not look.same_options(options)):
            own = renderer.render(scene, t, look.size, **look.options())
        pixels = own
        if look.scene != scene_name(job.scene):
            notes.append(f"the reference was made from {look.scene}, not {job.scene.name}")
        if (ref_full.shape[1], ref_full.shape[0]) != look.size:
            raise EngineError(f"{ref_path}: the image is {ref_full.shape[1]}x"
                              f"{ref_full.shape[0]}, its text chunks say "
                              f"{look.size[0]}x{look.size[1]}")
        ref, whole, per_object = ref_full, OWN, OWN_OBJECT
    m = measure(pixels, ref)
    regions = _regions(job, pixels, t, renderer, notes)
    v = judge(m, regions, whole, per_object, read_objects(ref_path) if look else [])
    labels = _labels(regions, m.height, pixels.shape[1]) if regions else None
    c = {"time": t, "k": k, "reference": str(ref_path), "mae": m.mae(), "iou": m.iou(),
         "max_mae": whole[0], "min_iou": whole[1], "passed": v.passed, "reason": v.reason,
         "failed_objects": v.failed_objects, "objects": v.objects, "notes": notes,
         "job": "course screenshot" if look is None else "own reference"}
    return c, pixels, ref, labels, v.failing


def _regions(job: Job, pixels: np.ndarray, t: float, renderer: Renderer,
             notes: list[str]) -> list[Region]:
    from .compare import object_regions

    try:
        return object_regions(job.scene, pixels.shape[1], pixels.shape[0], t, renderer)
    except EngineError as exc:
        notes.append(f"no object regions ({exc})")
        return []   # the figures of the whole scene stand without the regions


def _labels(regions: list[Region], h: int, w: int) -> np.ndarray:
    """(h, w) uint8: 1 + the index of the region drawn at each pixel, 0 none."""
    import numpy as np

    labels = np.zeros((h, w), np.uint8)
    for k, reg in reversed(list(enumerate(regions[:255], 1))):
        labels[reg.mask[:h]] = k
    return labels


def objects_text(scene_path: Path, pixels: np.ndarray, t: float, renderer: Renderer) -> str:
    """``provenance.OBJECTS_KEY``'s JSON for a reference: each top-level group's label,
    bounding box and pixels in this render ("[]" where the regions cannot be drawn)."""
    import json

    import numpy as np

    from .compare import object_regions

    try:
        regions = object_regions(scene_path, pixels.shape[1], pixels.shape[0], t, renderer)
    except EngineError:
        return "[]"
    out = []
    for reg in regions:
        ys, xs = np.nonzero(reg.mask)
        if len(xs):
            out.append({"label": reg.label, "pixels": len(xs),
                        "box": [int(xs.min()), int(ys.min()), int(xs.max()), int(ys.max())]})
    return json.dumps(out, separators=(",", ":"))
