"""``vkengine batch``: many scenes (and time samples) rendered by one renderer per worker.

    vkengine batch 'scenes/**/*.xml' list.txt --out DIR [--time 0,1.5] [--jobs N]
                   [--compare REFDIR]

Each argument is a scene file, a directory (its ``*.xml``, recursively), a glob pattern
(quoted, ``**`` recursive) or a list file (one scene path a line, relative to the list;
``#`` comments). Each worker process keeps one ``vkengine.Renderer``: one Vulkan context,
and models and textures uploaded once for all the scenes that name them. A scene that fails
is reported in the summary table with its one-line error; the others still render, and the
exit status is then 1 (also when a comparison fails).

``--out DIR`` is an output folder: made when missing, as ``mkdir`` without ``-p`` would (its
parent must exist: else one line naming the parent and exit 2, before any render), the
rule of every output folder of the command line (see ``vkengine.commands.cli``).
"""

from __future__ import annotations

import argparse
import sys
import time as _time
from pathlib import Path
from typing import TYPE_CHECKING

from ..errors import EngineError, is_vulkan_error, printable
from .batch_plan import (  # noqa: F401  (the planning's public names, importable here too)
    NAME_MAX,
    Job,
    Outcome,
    check_name,
    expand,
    plan,
)

if TYPE_CHECKING:
    import numpy as np

    from ..api import RenderArgs, Renderer
    from ..gpu.instance import ValidationLog
    from ..scene import Scene
    from .compare_measures import Measures

# -- the worker side ----------------------------------------------------------------------

_renderer: Renderer | None = None


def _worker_renderer(device: str | None) -> Renderer:
    """This process's ``Renderer``, created once and closed when the process exits."""
    global _renderer
    if _renderer is None:
        import atexit
        from multiprocessing import util

        from ..api import Renderer

        _renderer = Renderer(device)
        # Pool workers leave through multiprocessing's exit path, the main process
        # through atexit: both close the renderer (the validation layer checks it).
        util.Finalize(_renderer, _renderer.close, exitpriority=10)
        atexit.register(_renderer.close)
    return _renderer


def run_job(job: Job, options: RenderArgs, device: str | None, size: tuple[int, int] | None
            ) -> Outcome:
    """Render ``job`` with this process's renderer (and compare it); never raises for a
    bad scene: its error is in the ``Outcome``."""
    from ..io import write_image

    result = Outcome(job.name)
    if job.error is not None:   # refused when planned: a short line, the others go on
        result.error = job.error
        return result
    log = _validation_log()
    before = len(log.messages) if log is not None else 0
    try:
        r = _worker_renderer(device)
        _check_scene_link(job)
        scene = r.load(job.scene)
        _check_tree(job, scene)
        result.warnings = list(scene.warnings)
        _check_format(job, scene, size)
        t0 = _time.perf_counter()
        for t, out, pixels in zip(job.times, job.outputs,
                                  r.frames(scene, job.times, size, **options), strict=True):
            write_image(out, pixels)
            result.seconds.append(_time.perf_counter() - t0)
            t0 = _time.perf_counter()
            ref = None
            if job.reference is not None and t == job.times[0]:
                ref = _compare(job, scene, pixels, result, r)
            if job.report:
                from .report import worker_pictures

                result.pictures.append(worker_pictures(pixels, ref))
    except EngineError as exc:
        result.error = str(exc)
    except MemoryError:
        # A worker that runs out (a huge --size, a reference to compare) fails its row,
        # not the batch: the other scenes' renders and rows stand.
        what = "render and compare" if job.reference is not None else "render"
        result.error = f"{job.scene}: not enough memory to {what} it"
    except Exception as exc:
        if not is_vulkan_error(exc):
            raise
        result.error = f"{job.scene}: Vulkan error {type(exc).__name__}"
    log = _validation_log()
    if log is not None:
        result.validation = len(log.messages) - before
    return result


def _check_scene_link(job: Job) -> None:
    """A one-line ``EngineError``, the file unread, for a scene file that is a link to a
    file outside the group's folder."""
    if job.tree is None:
        return
    target = job.scene.resolve()
    if not target.is_relative_to(job.tree.resolve()):
        raise EngineError(f"{job.scene}: a link to {target}, outside the group's folder "
                          f"({job.tree}): not read")


def _check_tree(job: Job, scene: Scene) -> None:
    """A one-line ``EngineError`` before anything the scene names is read, when a model or
    texture file (resolved, links followed) is outside the group's folder."""
    from ..scene.files import outside_tree

    if job.tree is not None:
        problem = outside_tree(scene.path, scene.file_lines, [job.tree.resolve()])
        if problem is not None:
            raise EngineError(problem)


def _check_format(job: Job, scene: Scene, size: tuple[int, int] | None) -> None:
    """A one-line ``EngineError`` before rendering when the job's size (``size``, else the
    scene's window) is more than its image format holds (WebP 16383 px a side, ...)."""
    from ..io import check_image_size

    w, h = size or (scene.width, scene.height)
    try:
        check_image_size(job.outputs[0], w, h)
    except EngineError as exc:
        what = "--size" if size else "its window"
        raise EngineError(f"{job.scene}: {what} {w}x{h}: {exc}") from None


def _check_options(args: argparse.Namespace) -> None:
    """The folders of the options: a one-line ``EngineError`` for a name the system
    refuses (too long, a NUL)."""
    for option in ("out", "compare", "report"):
        value = getattr(args, option, None)
        if value:
            check_name(value, f"--{option}")


def _compare(job: Job, scene: Scene, pixels: np.ndarray, result: Outcome, renderer: Renderer
             ) -> np.ndarray:
    from .compare import client_area, measure, passes, read_image, side_by_side, thresholds_for

    assert job.reference is not None and job.diff is not None  # plan() names both
    ref, _ = client_area(read_image(job.reference), pixels.shape[1], pixels.shape[0])
    m = measure(pixels, ref)
    result.mae, result.iou = m.mae(), m.iou()
    result.max_mae, result.min_iou = thresholds_for(scene)
    result.passed = passes(result.mae, result.iou, result.max_mae, result.min_iou)
    if job.objects:
        _objects(job, pixels, m, result, renderer)
    if not result.passed:
        side_by_side(job.diff, pixels, ref, ("render", f"reference {job.reference.name}",
                                             f"difference (MAE {result.mae:.2f}, IoU "
                                             f"{result.iou:.3f})"))
    return ref


def _objects(job: Job, pixels: np.ndarray, m: Measures, result: Outcome, renderer: Renderer
             ) -> None:
    import numpy as np

    from .compare import object_regions

    h, w = m.height, pixels.shape[1]
    try:
        regions = object_regions(job.scene, w, pixels.shape[0], job.times[0], renderer)
    except EngineError:
        return   # the figures of the whole scene stand without the regions
    labels = np.zeros((h, w), np.uint8)
    for k, reg in reversed(list(enumerate(regions[:255], 1))):
        mask = reg.mask[:h]
        labels[mask] = k
        result.objects.insert(0, {"label": reg.label, "pixels": int(mask.sum()),
                                  "mae": round(m.mae(mask), 4), "iou": round(m.iou(mask), 5)})
    result.regions = labels


def _validation_log() -> ValidationLog | None:
    mod = sys.modules.get("vkengine.gpu.instance")
    return None if mod is None else mod.validation_log


# -- the command ------------------------------------------------------------------------------

def run_jobs(jobs: list[Job], options: RenderArgs, device: str | None,
             size: tuple[int, int] | None, workers: int) -> list[Outcome]:
    """Every job's ``Outcome``, in the order of ``jobs``; ``workers`` > 1 spreads them over
    that many processes (spawned: a Vulkan context must not be forked)."""
    from ..io import progress

    if workers <= 1 or len(jobs) <= 1:
        outcomes = [run_job(j, options, device, size)
                    for j in progress(jobs, len(jobs), "scenes")]
        if _renderer is not None:
            _renderer.close()
        return outcomes
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor, as_completed

    ctx = multiprocessing.get_context("spawn")
    with ProcessPoolExecutor(max_workers=min(workers, len(jobs)), mp_context=ctx) as pool:
        futures = {pool.submit(run_job, j, options, device, size): i
                   for i, j in enumerate(jobs)}
        done: dict[int, Outcome] = {}
        for f in progress(as_completed(futures), len(jobs), "scenes"):
            done[futures[f]] = f.result()
    return [done[i] for i in range(len(jobs))]


def _err(line: str) -> None:
    """A one-line message on stderr, every control character of its names escaped."""
    print(printable(line), file=sys.stderr)


def table(jobs: list[Job], outcomes: list[Outcome]) -> list[str]:
    """The summary: one row per scene (renders, their total ms with the scene's set-up,
    the comparison, or the error)."""
    compared = any(j.reference is not None for j in jobs)
    # Names as the terminal shows them: a crafted name cannot forge a row or a verdict.
    names = [printable(j.name) for j in jobs]
    width = max([len(n) for n in names] + [5])
    head = f"{'scene':<{width}}  {'renders':>7}  {'ms':>6}"
    if compared:
        head += f"  {'MAE':>6}  {'IoU':>6}"
    rows = [head + "  result"]
    for j, o, name in zip(jobs, outcomes, names, strict=True):
        ms = f"{1000 * sum(o.seconds):6.0f}" if o.seconds else f"{'-':>6}"
        row = f"{name:<{width}}  {len(o.seconds):>7}  {ms}"
        if compared:
            row += (f"  {o.mae:6.2f}  {o.iou:6.4f}" if o.mae is not None
                    else f"  {'-':>6}  {'-':>6}")
        if o.error is not None:
            verdict = f"error: {o.error}"
        elif j.reference is None and compared:
            verdict = "ok (no reference)"
        elif o.passed is False:
            verdict = f"FAIL (see {j.diff})"
        else:
            verdict = "pass" if o.passed else "ok"
        rows.append(f"{row}  {verdict}")
    return rows


def _times(text: str) -> list[float]:
    from .common import nonneg_float

    try:
        return [nonneg_float(t) for t in text.split(",") if t.strip()] or [0.0]
    except argparse.ArgumentTypeError as exc:
        raise argparse.ArgumentTypeError(f"--time {text!r}: {exc}") from None


def build_parser() -> argparse.ArgumentParser:
    from .common import Parser, positive_int, window_size

    p = Parser(
        prog="vkengine batch", description="Render many scenes (and time samples) with one "
        "renderer per worker process, and print a summary table. Exit 1 if any scene "
        "failed (or any comparison with --compare).")
    p.add_argument("inputs", nargs="+", metavar="LIST_OR_GLOB",
                   help="scene files, directories, quoted glob patterns or list files")
    p.add_argument("--out", required=True, metavar="DIR", help="folder for the images "
                   "(made if missing, but its parent must exist)")
    p.add_argument("--time", type=_times, action="append", metavar="T[,T...]",
                   help="scene time(s) in seconds (repeatable; default 0)")
    p.add_argument("--jobs", type=positive_int, default=1, metavar="N",
                   help="worker processes (default 1; lavapipe already draws on every core)")
    p.add_argument("--compare", metavar="REFDIR", help="compare each render with the "
                   "REFDIR/**/<scene stem>.png reference as 'vkengine compare' does")
    p.add_argument("--objects", action="store_true", help="with --compare: also measure "
                   "each top-level group's screen region (in --report and its results)")
    p.add_argument("--report", metavar="DIR", help="write a grading report there: index.html "
                   "(renders, references and differences by group, no network), results.csv "
                   "and results.json (made if missing, but its parent must exist)")
    p.add_argument("--format", default="png", choices=("png", "jpg", "bmp", "tif", "webp"),
                   help="image format (default png)")
    p.add_argument("--size", type=window_size, metavar="WxH", help="image size (default: each "
                   "scene's window)")
    p.add_argument("--axes", action=argparse.BooleanOptionalAction, default=None,
                   help="draw the axes (default: off; on with --compare, as the course)")
    p.add_argument("--shading", choices=("phong", "gouraud"),
                   help="default phong; gouraud with --compare, as the course")
    p.add_argument("--polygon", choices=("fill", "line", "point"))
    p.add_argument("--msaa", type=positive_int, metavar="N")
    p.add_argument("--device", metavar="NAME", help="Vulkan device (as for vkengine)")
    return p


def main(argv: list[str]) -> int:
    from ..io import check_output_folder, make_output_folder
    from .common import validation_exit

    args = build_parser().parse_args(argv)
    times = [t for group in (args.time or [[0.0]]) for t in group]
    try:
        _check_options(args)
        check_output_folder(args.out, "--out")
        if args.report:
            check_output_folder(args.report, "--report")
    except EngineError as exc:
        _err(f"vkengine batch: {exc}")
        return 2
    try:
        scenes, problems = expand(args.inputs)
    except EngineError as exc:
        _err(f"vkengine batch: {exc}")
        return 2
    for line in problems:
        _err(f"vkengine batch: {line}")
    if not scenes:
        print("vkengine batch: no scenes to render", file=sys.stderr)
        return 2
    refdir = Path(args.compare) if args.compare else None
    if refdir is not None and not refdir.is_dir():
        _err(f"vkengine batch: --compare {refdir}: not a directory")
        return 2
    course = refdir is not None
    options: RenderArgs = {"axes": course if args.axes is None else args.axes,
               "shading": args.shading or ("gouraud" if course else "phong"),
               "polygon": args.polygon, "samples": args.msaa}
    try:
        jobs = plan(scenes, Path(args.out), times, f".{args.format}", refdir, args.size)
    except EngineError as exc:
        _err(f"vkengine batch: {exc}")
        return 2
    from .report import group_folder

    for job in jobs:
        job.objects, job.report = args.objects, bool(args.report)
        job.tree = group_folder(job.scene, args.inputs)
    if args.report:
        from .batch_plan import check_report_folder

        try:
            check_report_folder(Path(args.report), Path(args.out), jobs, refdir)
        except EngineError as exc:
            _err(f"vkengine batch: {exc}")
            return 2
    try:
        make_output_folder(args.out, "--out")
    except EngineError as exc:
        _err(f"vkengine batch: {exc}")
        return 2
    t0 = _time.perf_counter()
    try:
        outcomes = run_jobs(jobs, options, args.device, args.size, args.jobs)
    except KeyboardInterrupt:
        print("vkengine batch: interrupted", file=sys.stderr)
        return 130
    wall = _time.perf_counter() - t0
    print("\n".join(printable(row) for row in table(jobs, outcomes)))
    failed = sum(o.error is not None for o in outcomes)
    mismatched = sum(o.passed is False for o in outcomes)
    renders = sum(len(o.seconds) for o in outcomes)
    print(printable(f"{len(jobs)} scenes, {renders} renders in {wall:.2f} s to {args.out}; "
                    f"{failed} failed" + (f", {mismatched} did not match" if course else "")))
    if args.report:
        from .report import write_report

        try:
            index = write_report(Path(args.report), jobs, outcomes, args.inputs, refdir)
        except EngineError as exc:
            _err(f"vkengine batch: {exc}")
            return 2
        print(printable(f"report: {index}"))
    validation = sum(o.validation for o in outcomes)
    if validation:
        print(f"vkengine batch: the validation layer reported {validation} message(s) in "
              "the workers", file=sys.stderr)
        return 3
    return validation_exit(1 if failed or mismatched or problems else 0)
