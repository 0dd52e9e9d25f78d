"""The verdict of a render against a reference, object by object, and why it failed.

Two jobs, two sets of thresholds:

* a **course screenshot** (no ``vkengine.*`` text chunks): the conformance tests' whole-image
  thresholds (``compare_measures.LIT``, ``TEXTURED``, ``WIRE``), as before. The objects'
  figures are given, and the worst object is named when the image fails, but they do not
  change the verdict (fixed-function OpenGL and this engine differ everywhere by a few
  levels: no per-object threshold is measured to hold there).
* a **reference this engine made** (``vkengine.provenance``): it is rendered again in its
  look at its time, with the MSAA count it was made with, so only the driver differs.
  Measured over the 11 examples, the 13 course scenes of the conformance tests and the
  demo's solar system, at t = 0, 1.7 and 5 s, with MSAA 1 and 4 (150 renders a driver:
  ``benchmarks/grading_thresholds.py``, docs/usage.md): Mesa 22.3 against Mesa 25 differ
  by at most MAE 0.001 over the whole image and 0.026 within an object's region (unlit
  wireframes only), IoU 1.0000, nothing missing. MSAA 4 against 1 differs far more (an
  object's MAE up to 6.7, its IoU down to 0.54 for small planets): the look keeps the
  count and compare draws it again; it is not a tolerance. The thresholds, ``OWN`` for
  the whole image and ``OWN_OBJECT`` for each top-level group's region, sit between the
  driver's 0.03 and the faintest seeded mistake of tests/commands/test_grading.py (2 levels in an
  object, an object's IoU 0.964): a margin of about 50 over what the driver does.
  The scene passes only when the whole image and every object pass.

An object's region is where its group is drawn in the render (``compare_regions``). A
failing object is told by how: ``extra`` (drawn where the reference has nothing), ``shape or
place differs`` (its drawn masks differ: IoU under the limit), ``colour differs, N levels``
(the masks agree, the colours do not: its MAE). What the reference draws outside every
region and the render does not is ``missing``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from .compare_measures import Measures
    from .compare_regions import Region

# Against this engine's own references (measured: see the module's docstring).
OWN = (1.0, 0.99)             # whole image: max MAE, min IoU
OWN_OBJECT = (1.5, 0.97)      # each top-level group's region: max MAE, min IoU
EXTRA = 0.05                  # a region where the reference draws under 5 % of the render's
# Of the image: drawn in the reference only, in no region (MSAA 4 against 1: 0.062 %).
MISSING_PIXELS = 0.001


@dataclass
class Verdict:
    """One comparison's verdict: pass, and if not why (one line) and which objects."""

    passed: bool
    reason: str = ""
    failed_objects: list[str] = field(default_factory=list)
    objects: list[dict] = field(default_factory=list)
    failing: np.ndarray | None = field(default=None, repr=False)   # (H, W) bool regions


@dataclass
class _Figures:
    """One region's figures, from its bounding box only (``_figures``)."""

    pixels: int
    mae: float
    iou: float
    drawn: int     # drawn in the render, within the region
    in_ref: int    # drawn in the reference, within the region


def _figures(m: Measures, mask: np.ndarray) -> _Figures:
    """``m.mae(mask)``, ``m.iou(mask)`` and the drawn counts, over ``mask``'s bounding
    box: the same figures as over the whole image, at the cost of the region's size."""
    rows, cols = np.flatnonzero(mask.any(axis=1)), np.flatnonzero(mask.any(axis=0))
    if not len(rows):
        return _Figures(0, 0.0, 1.0, 0, 0)
    box = np.s_[rows[0]:rows[-1] + 1, cols[0]:cols[-1] + 1]
    sub = mask[box]
    a, b = m.mask_a[box] & sub, m.mask_b[box] & sub
    union = int((a | b).sum())
    n = int(sub.sum())
    return _Figures(n, float(m.diff[box][sub].mean(dtype=np.float64)),
                    float((a & b).sum() / union) if union else 1.0, int(a.sum()), int(b.sum()))


def _judge(f: _Figures, limits: tuple[float, float]) -> str:
    """Why the object of figures ``f`` fails (empty: it passes)."""
    drawn, in_ref, iou, mae = f.drawn, f.in_ref, f.iou, f.mae
    if drawn and in_ref < EXTRA * drawn:
        return "extra: the reference draws nothing there"
    if iou < limits[1]:
        return f"shape or place differs (IoU {iou:.3f})"
    if mae > limits[0]:
        return f"colour differs, {mae:.0f} levels" if mae >= 1.5 else \
            f"colour differs, {mae:.1f} levels"
    return ""


def _short_label(label: str) -> str:
    """``group at line 58: box.3d`` -> ``box.3d at line 58`` (what a row names; a group's
    models are named as its label names them: the first three, and how many more)."""
    head, _, models = label.partition(": ")
    where = head.replace("group at ", "").replace(" (own models)", "")
    return f"{models.strip() or 'group'} at {where}"


def judge(m: Measures, regions: list[Region], whole: tuple[float | None, float | None],
          per_object: tuple[float, float] | None, ref_objects: list[dict] | None = None
          ) -> Verdict:
    """The verdict of ``m`` with ``whole`` (max MAE, min IoU; None: unchecked) and, where
    ``per_object`` is given, every region's; the objects' figures either way.
    ``ref_objects``: the reference's own (``provenance.read_objects``), which name what is
    missing."""
    h = m.height
    mae, iou = m.mae(), m.iou()
    whole_ok = (whole[0] is None or mae <= whole[0]) and (whole[1] is None or iou >= whole[1])
    v = Verdict(whole_ok)
    covered = np.zeros(m.mask_a.shape, bool)
    failing = np.zeros(m.mask_a.shape, bool)
    reasons = []
    for reg in regions:
        mask = reg.mask[:h]
        covered |= mask
        f = _figures(m, mask)
        o = {"label": reg.label, "pixels": f.pixels, "mae": round(f.mae, 4),
             "iou": round(f.iou, 5), "passed": True, "why": ""}
        if per_object is not None and o["pixels"]:
            why = _judge(f, per_object)
            if why:
                o["passed"], o["why"] = False, why
                v.failed_objects.append(reg.label)
                reasons.append(f"{_short_label(reg.label)}: {why}")
                failing |= mask
        v.objects.append(o)
    if per_object is not None:
        lost = m.mask_b & ~m.mask_a & ~covered
        if lost.sum() > MISSING_PIXELS * lost.size:
            ys, xs = np.nonzero(lost)
            box = f"({xs.min()}, {ys.min()})-({xs.max()}, {ys.max()})"
            named = _missing_objects(lost, ref_objects or [])
            if named:
                reasons.append(f"missing: {', '.join(named)} of the reference ({len(xs)} px "
                               f"at {box} that no object of the render covers)")
                v.failed_objects += [f"missing: {n}" for n in named]
            else:
                reasons.append(f"missing: the reference draws {len(xs)} px at {box} that no "
                               "object of the render covers")
                v.failed_objects.append(f"missing at {box}")
            failing |= lost
    v.passed = whole_ok and not reasons
    if reasons:
        more = f"; +{len(reasons) - 3} more" if len(reasons) > 3 else ""
        v.reason = "; ".join(reasons[:3]) + more
    elif not whole_ok:
        v.reason = whole_reason(mae, iou, whole)
        if v.objects:
            worst = max(v.objects, key=lambda o: o["mae"])
            v.reason += f"; largest error: {_short_label(worst['label'])} " \
                        f"(MAE {worst['mae']:.1f}, IoU {worst['iou']:.3f})"
    v.failing = failing if failing.any() else None
    return v


def _missing_objects(lost: np.ndarray, ref_objects: list[dict]) -> list[str]:
    """The reference's objects that hold most of ``lost`` (by their boxes): those whose box
    holds at least half of the lost pixels, or else the one that holds the most."""
    total = int(lost.sum())
    held = []
    for o in ref_objects:
        x0, y0, x1, y1 = o["box"]
        n = int(lost[y0:y1 + 1, x0:x1 + 1].sum())
        if n:
            held.append((n, _short_label(o["label"])))
    held.sort(reverse=True)
    most = [label for n, label in held if 2 * n >= total]
    return most[:3] or [label for _, label in held[:1]]


def whole_reason(mae: float, iou: float, whole: tuple[float | None, float | None]) -> str:
    parts = []
    if whole[0] is not None and mae > whole[0]:
        parts.append(f"MAE {mae:.2f} > {whole[0]:g}")
    if whole[1] is not None and iou < whole[1]:
        parts.append(f"IoU {iou:.4f} < {whole[1]:g}")
    return "whole image: " + ", ".join(parts)


def outline(pixels: np.ndarray, failing: np.ndarray | None, width: int = 2,
            colour: tuple[int, int, int] = (255, 0, 255)) -> np.ndarray:
    """``pixels`` (H, W, 3|4) with the border of ``failing`` (H', W) drawn ``width`` px
    wide on each side in ``colour`` (a copy; ``pixels`` itself when nothing fails)."""
    if failing is None:
        return pixels
    h = min(pixels.shape[0], failing.shape[0])
    f = failing[:h]
    edge = np.zeros_like(f)
    for shift in range(1, width + 1):
        edge[shift:] |= f[shift:] != f[:-shift]
        edge[:-shift] |= f[:-shift] != f[shift:]
        edge[:, shift:] |= f[:, shift:] != f[:, :-shift]
        edge[:, :-shift] |= f[:, :-shift] != f[:, shift:]
    out = np.array(pixels[..., :3])
    out[:h][edge] = colour
    return out
