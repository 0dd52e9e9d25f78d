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
from ..modes import POLYGON_MODES, SHADINGS
from .batch_compare import compare_all, compare_one  # noqa: F401  (importable here too)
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
    from ..api import render_options
    from ..io import write_image
    from ..provenance import OBJECTS_KEY, look_of
    from .batch_compare import objects_text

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
        frames: dict[int, np.ndarray] = {}
        with r.target(scene, size, render_options(**options)) as off:
            # The look records the MSAA count used, not "auto": another device draws the
            # same samples again (a GPU's default is 4, a CPU's 1).
            made: RenderArgs = {**options}
            made["samples"] = off.renderer.samples
            for k, (t, out) in enumerate(zip(job.times, job.outputs, strict=True)):
                pixels = off.draw(t, read=True)
                look = look_of(job.scene, t, (pixels.shape[1], pixels.shape[0]), made)
                text = look.text()
                if job.reference_objects:
                    text[OBJECTS_KEY] = objects_text(job.scene, pixels, t, r)
                write_image(out, pixels, text)
                result.seconds.append(_time.perf_counter() - t0)
                t0 = _time.perf_counter()
                if job.references or job.report:
                    frames[k] = pixels
        shown = compare_all(job, scene, frames, made, result, r)
        if job.report:
            from .report import worker_pictures

            for k in sorted(frames):
                pixels, ref, failing = shown.get(k, (frames[k], None, None))
                result.pictures.append(worker_pictures(pixels, ref, failing))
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


def _validation_log() -> ValidationLog | None:
    mod = sys.modules.get("vkengine.gpu.instance")
    return None if mod is None else mod.validation_log


# -- the command ------------------------------------------------------------------------------

def run_jobs(jobs: list[Job], options: RenderArgs, device: str | None,
             size: tuple[int, int] | None, workers: int) -> list[Outcome]:
    """Every job's ``Outcome``, in the order of ``jobs``; ``workers`` > 1 spreads them over
    that many processes (spawned: a Vulkan context must not be forked)."""
    from .common import progress

    if workers <= 1 or len(jobs) <= 1:
        outcomes = [run_job(j, options, device, size)
                    for j in progress(jobs, len(jobs), "scenes")]
        if _renderer is not None:
            _renderer.close()
        return outcomes
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor, as_completed

    ctx = multiprocessing.get_context("spawn")
    with ProcessPoolExecutor(max_workers=min(workers, len(jobs)), mp_context=ctx,
                             initializer=_worker_start) as pool:
        futures = {pool.submit(run_job, j, options, device, size): i
                   for i, j in enumerate(jobs)}
        done: dict[int, Outcome] = {}
        for f in progress(as_completed(futures), len(jobs), "scenes"):
            done[futures[f]] = f.result()
    return [done[i] for i in range(len(jobs))]


def _worker_start() -> None:
    """A worker process prints the library's warnings and notices as the command does."""
    from ..log import use_cli_output

    use_cli_output(printable)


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
            why = next((c["reason"] for c in o.comparisons if not c["passed"]), "")
            verdict = f"FAIL: {why} (see {j.diff})" if why else f"FAIL (see {j.diff})"
        else:
            verdict = "pass" if o.passed else "ok"
        notes = sorted({n for c in o.comparisons for n in c["notes"]})
        rows.append(f"{row}  {verdict}" + "".join(f" [note: {n}]" for n in notes))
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
    p.add_argument("--out", metavar="DIR", help="folder for the images "
                   "(made if missing, but its parent must exist)")
    p.add_argument("--references", metavar="DIR", help="instead of --out: write the renders "
                   "as references to grade others with (--compare DIR): PNGs that carry how "
                   "they were made (time, size, look), compared in that look at that time")
    p.add_argument("--time", type=_times, action="append", metavar="T[,T...]",
                   help="scene time(s) in seconds (repeatable; default 0)")
    p.add_argument("--jobs", type=positive_int, default=1, metavar="N",
                   help="worker processes (default 1; lavapipe already draws on every core)")
    p.add_argument("--compare", metavar="REFDIR", help="compare each render with the "
                   "REFDIR/**/<scene stem>.png reference as 'vkengine compare' does")
    p.add_argument("--objects", action="store_true", help="with --report: also picture "
                   "each top-level group's screen region, numbered (the regions are measured "
                   "and judged whenever references are compared)")
    p.add_argument("--report", metavar="DIR", help="write a grading report there: index.html "
                   "(renders, references and differences by group, no network), results.csv "
                   "and results.json (made if missing, but its parent must exist)")
    p.add_argument("--format", default="png", choices=("png", "jpg", "bmp", "tif", "webp"),
                   help="image format (default png)")
    p.add_argument("--size", type=window_size, metavar="WxH", help="image size (default: each "
                   "scene's window)")
    p.add_argument("--axes", action=argparse.BooleanOptionalAction, default=None,
                   help="draw the axes (default: off; on with --compare, as the course)")
    p.add_argument("--shading", choices=SHADINGS,
                   help="default phong; gouraud with --compare, as the course")
    p.add_argument("--polygon", choices=POLYGON_MODES)
    p.add_argument("--msaa", type=positive_int, metavar="N")
    p.add_argument("--device", metavar="NAME", help="Vulkan device (as for vkengine)")
    return p


def _output_option(args: argparse.Namespace) -> None:
    """``--out`` or ``--references`` (PNG only), one of them; a one-line ``EngineError``."""
    if args.references and args.out:
        raise EngineError("--out and --references: give one (--references DIR is --out "
                          "DIR for references)")
    if args.references:
        if args.format != "png":
            raise EngineError(f"--references: references are PNG (their text chunks say "
                              f"how they were made), not --format {args.format}")
        args.out = args.references
    if not args.out:
        raise EngineError("--out DIR (or --references DIR) is required")


def _render_options(args: argparse.Namespace, jobs: list[Job]) -> RenderArgs:
    """The look of the renders: the options given; with --compare, where none is given,
    the look the references this engine made were made in (and their size, when all have
    one and no --size is given: ``args.size`` is set), else the course's (axes on, Gouraud,
    as its screenshots)."""
    from ..provenance import read_look

    course = args.compare is not None
    options: RenderArgs = {"axes": course if args.axes is None else args.axes,
                           "shading": args.shading or ("gouraud" if course else "phong"),
                           "polygon": args.polygon, "samples": args.msaa}
    looks = []
    for ref in (r for j in jobs for r in j.references):
        try:
            look = read_look(ref)
        except EngineError:
            continue
        if look is not None:
            looks.append(look)
    if looks and args.size is None and len({look.size for look in looks}) == 1:
        args.size = looks[0].size
    if looks and args.axes is None and args.shading is None and args.polygon is None \
            and args.msaa is None:
        return looks[0].options()
    return options


def main(argv: list[str]) -> int:
    from ..io import check_output_folder, make_output_folder
    from .common import validation_exit

    args = build_parser().parse_args(argv)
    times = [t for group in (args.time or [[0.0]]) for t in group]
    try:
        _output_option(args)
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
    try:
        jobs = plan(scenes, Path(args.out), times, f".{args.format}", refdir, args.size,
                    ref_times=not args.time)
    except EngineError as exc:
        _err(f"vkengine batch: {exc}")
        return 2
    options = _render_options(args, jobs)
    from .report import group_folder

    for job in jobs:
        job.objects, job.report = args.objects, bool(args.report)
        job.reference_objects = bool(args.references)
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
    if args.references:
        print(printable(f"references: {args.references} (grade with: vkengine batch CLASS "
                        f"--out DIR --compare {args.references} --report REPORT)"))
    validation = sum(o.validation for o in outcomes)
    if validation:
        print(f"vkengine batch: the validation layer reported {validation} message(s) in "
              "the workers", file=sys.stderr)
        return 3
    return validation_exit(1 if failed or mismatched or problems else 0)
