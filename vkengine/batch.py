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
rule of every output folder of the command line (see ``vkengine.cli``).
"""

from __future__ import annotations

import argparse
import glob
import sys
import time as _time
from dataclasses import dataclass, field
from pathlib import Path

from .errors import EngineError, is_vulkan_error


@dataclass
class Job:
    """One scene and where its renders go: ``outputs[i]`` is the image for ``times[i]``."""

    scene: Path
    name: str
    times: list[float]
    outputs: list[Path]
    reference: Path | None = None
    diff: Path | None = None


@dataclass
class Outcome:
    """What a worker did with a ``Job``: seconds per render, figures, or the error."""

    name: str
    seconds: list[float] = field(default_factory=list)
    error: str | None = None
    mae: float | None = None
    iou: float | None = None
    passed: bool | None = None
    validation: int = 0   # messages the validation layer reported in the worker


def _has_magic(text: str) -> bool:
    return any(c in text for c in "*?[")


def expand(args: list[str]) -> tuple[list[Path], list[str]]:
    """Scene files named by ``args`` (in order, each once) and one-line problems."""
    found: list[Path] = []
    seen: set[Path] = set()   # resolved: one scene named two ways renders once
    problems: list[str] = []

    def add(p: Path) -> None:
        key = p.resolve()
        if key not in seen:
            seen.add(key)
            found.append(p)

    for arg in args:
        p = Path(arg)
        if _has_magic(arg):
            matches = sorted(Path(m) for m in glob.glob(arg, recursive=True))
            if not matches:
                problems.append(f"{arg}: no file matches")
            for m in matches:
                if m.is_file():
                    add(m)
        elif p.is_dir():
            scenes = sorted(p.rglob("*.xml"))
            if not scenes:
                problems.append(f"{arg}: no .xml file in this directory")
            for m in scenes:
                add(m)
        elif p.suffix.lower() == ".xml" or not p.is_file():
            add(p)   # a missing scene is reported in the table like any bad scene
        else:
            try:
                lines = p.read_text(encoding="utf-8").splitlines()
            except (OSError, UnicodeDecodeError) as exc:
                problems.append(f"{arg}: cannot read the list ({exc})")
                continue
            for line in lines:
                line = line.split("#", 1)[0].strip()
                if line:
                    q = Path(line)
                    add(q if q.is_absolute() else p.parent / q)
    return found, problems


def plan(scenes: list[Path], out: Path, times: list[float], ext: str,
         refdir: Path | None) -> list[Job]:
    """A ``Job`` per scene: outputs named by the scene's stem (``_t<T>`` per time when
    there are several; the parent folder's name is prefixed when two stems collide)."""
    stems = [s.stem for s in scenes]
    references: dict[str, Path] = {}
    if refdir is not None:
        for ref in sorted(refdir.rglob("*.png")):
            references.setdefault(ref.stem, ref)
    jobs = []
    for scene, stem in zip(scenes, stems, strict=True):
        name = stem if stems.count(stem) == 1 else f"{scene.parent.name}_{stem}"
        if len(times) == 1:
            outputs = [out / f"{name}{ext}"]
        else:
            outputs = [out / f"{name}_t{t:g}{ext}" for t in times]
        jobs.append(Job(scene, name, times, outputs, references.get(stem),
                        out / f"{name}_diff.png"))
    return jobs


# -- the worker side ----------------------------------------------------------------------

_renderer = None


def _worker_renderer(device: str | None) -> object:
    """This process's ``Renderer``, created once and closed when the process exits."""
    global _renderer
    if _renderer is None:
        import atexit
        from multiprocessing import util

        from .api import Renderer

        _renderer = Renderer(device)
        # Pool workers leave through multiprocessing's exit path, the main process
        # through atexit: both close the renderer (the validation layer checks it).
        util.Finalize(_renderer, _renderer.close, exitpriority=10)
        atexit.register(_renderer.close)
    return _renderer


def run_job(job: Job, options: dict, device: str | None, size: tuple[int, int] | None
            ) -> Outcome:
    """Render ``job`` with this process's renderer (and compare it); never raises for a
    bad scene: its error is in the ``Outcome``."""
    from .api import write_image

    result = Outcome(job.name)
    log = _validation_log()
    before = len(log.messages) if log is not None else 0
    try:
        r = _worker_renderer(device)
        scene = r.load(job.scene)
        t0 = _time.perf_counter()
        for t, out, pixels in zip(job.times, job.outputs,
                                  r.frames(scene, job.times, size, **options), strict=True):
            write_image(out, pixels)
            result.seconds.append(_time.perf_counter() - t0)
            t0 = _time.perf_counter()
            if job.reference is not None and t == job.times[0]:
                _compare(job, scene, pixels, result)
    except EngineError as exc:
        result.error = str(exc)
    except Exception as exc:
        if not is_vulkan_error(exc):
            raise
        result.error = f"{job.scene}: Vulkan error {type(exc).__name__}"
    log = _validation_log()
    if log is not None:
        result.validation = len(log.messages) - before
    return result


def _compare(job: Job, scene: object, pixels: object, result: Outcome) -> None:
    from .compare import client_area, measure, passes, read_image, side_by_side, thresholds_for

    ref, _ = client_area(read_image(job.reference), pixels.shape[1], pixels.shape[0])
    m = measure(pixels, ref)
    result.mae, result.iou = m.mae(), m.iou()
    result.passed = passes(result.mae, result.iou, *thresholds_for(scene))
    if not result.passed:
        side_by_side(job.diff, pixels, ref, ("render", f"reference {job.reference.name}",
                                             f"difference (MAE {result.mae:.2f}, IoU "
                                             f"{result.iou:.3f})"))


def _validation_log() -> object:
    mod = sys.modules.get("vkengine.gpu.context")
    return None if mod is None else mod.validation_log


# -- the command ------------------------------------------------------------------------------

def run_jobs(jobs: list[Job], options: dict, device: str | None,
             size: tuple[int, int] | None, workers: int) -> list[Outcome]:
    """Every job's ``Outcome``, in the order of ``jobs``; ``workers`` > 1 spreads them over
    that many processes (spawned: a Vulkan context must not be forked)."""
    from .api import progress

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
        outcomes: list[Outcome | None] = [None] * len(jobs)
        for f in progress(as_completed(futures), len(jobs), "scenes"):
            outcomes[futures[f]] = f.result()
    return outcomes


def table(jobs: list[Job], outcomes: list[Outcome]) -> list[str]:
    """The summary: one row per scene (renders, their total ms with the scene's set-up,
    the comparison, or the error)."""
    compared = any(j.reference is not None for j in jobs)
    width = max([len(j.name) for j in jobs] + [5])
    head = f"{'scene':<{width}}  {'renders':>7}  {'ms':>6}"
    if compared:
        head += f"  {'MAE':>6}  {'IoU':>6}"
    rows = [head + "  result"]
    for j, o in zip(jobs, outcomes, strict=True):
        ms = f"{1000 * sum(o.seconds):6.0f}" if o.seconds else f"{'-':>6}"
        row = f"{j.name:<{width}}  {len(o.seconds):>7}  {ms}"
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
    from .cli import _nonneg_float

    try:
        return [_nonneg_float(t) for t in text.split(",") if t.strip()] or [0.0]
    except argparse.ArgumentTypeError as exc:
        raise argparse.ArgumentTypeError(f"--time {text!r}: {exc}") from None


def build_parser() -> argparse.ArgumentParser:
    from .cli import _Parser, _positive_int, _size

    p = _Parser(
        prog="vkengine batch", description="Render many scenes (and time samples) with one "
        "renderer per worker process, and print a summary table. Exit 1 if any scene "
        "failed (or any comparison with --compare).")
    p.add_argument("inputs", nargs="+", metavar="LIST_OR_GLOB",
                   help="scene files, directories, quoted glob patterns or list files")
    p.add_argument("--out", required=True, metavar="DIR", help="folder for the images "
                   "(made if missing, but its parent must exist)")
    p.add_argument("--time", type=_times, action="append", metavar="T[,T...]",
                   help="scene time(s) in seconds (repeatable; default 0)")
    p.add_argument("--jobs", type=_positive_int, default=1, metavar="N",
                   help="worker processes (default 1; lavapipe already draws on every core)")
    p.add_argument("--compare", metavar="REFDIR", help="compare each render with the "
                   "REFDIR/**/<scene stem>.png reference as 'vkengine compare' does")
    p.add_argument("--format", default="png", choices=("png", "jpg", "bmp", "tif", "webp"),
                   help="image format (default png)")
    p.add_argument("--size", type=_size, metavar="WxH", help="image size (default: each "
                   "scene's window)")
    p.add_argument("--axes", action=argparse.BooleanOptionalAction, default=None,
                   help="draw the axes (default: off; on with --compare, as the course)")
    p.add_argument("--shading", choices=("phong", "gouraud"),
                   help="default phong; gouraud with --compare, as the course")
    p.add_argument("--polygon", choices=("fill", "line", "point"))
    p.add_argument("--msaa", type=_positive_int, metavar="N")
    p.add_argument("--device", metavar="NAME", help="Vulkan device (as for vkengine)")
    return p


def main(argv: list[str]) -> int:
    from .api import check_output_folder, make_output_folder
    from .cli import _validation_exit

    args = build_parser().parse_args(argv)
    times = [t for group in (args.time or [[0.0]]) for t in group]
    try:
        check_output_folder(args.out, "--out")
    except EngineError as exc:
        print(f"vkengine batch: {exc}", file=sys.stderr)
        return 2
    scenes, problems = expand(args.inputs)
    for line in problems:
        print(f"vkengine batch: {line}", file=sys.stderr)
    if not scenes:
        print("vkengine batch: no scenes to render", file=sys.stderr)
        return 2
    refdir = Path(args.compare) if args.compare else None
    if refdir is not None and not refdir.is_dir():
        print(f"vkengine batch: --compare {refdir}: not a directory", file=sys.stderr)
        return 2
    course = refdir is not None
    options = {"axes": course if args.axes is None else args.axes,
               "shading": args.shading or ("gouraud" if course else "phong"),
               "polygon": args.polygon, "samples": args.msaa}
    jobs = plan(scenes, Path(args.out), times, f".{args.format}", refdir)
    try:
        make_output_folder(args.out, "--out")
    except EngineError as exc:
        print(f"vkengine batch: {exc}", file=sys.stderr)
        return 2
    t0 = _time.perf_counter()
    try:
        outcomes = run_jobs(jobs, options, args.device, args.size, args.jobs)
    except KeyboardInterrupt:
        print("vkengine batch: interrupted", file=sys.stderr)
        return 130
    wall = _time.perf_counter() - t0
    print("\n".join(table(jobs, outcomes)))
    failed = sum(o.error is not None for o in outcomes)
    mismatched = sum(o.passed is False for o in outcomes)
    renders = sum(len(o.seconds) for o in outcomes)
    print(f"{len(jobs)} scenes, {renders} renders in {wall:.2f} s to {args.out}; "
          f"{failed} failed" + (f", {mismatched} did not match" if course else ""))
    validation = sum(o.validation for o in outcomes)
    if validation:
        print(f"vkengine batch: the validation layer reported {validation} message(s) in "
              "the workers", file=sys.stderr)
        return 3
    return _validation_exit(1 if failed or mismatched or problems else 0)
