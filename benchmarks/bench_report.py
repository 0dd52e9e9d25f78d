"""What ``vkengine batch --report DIR`` adds to the batch's time, on a class of groups.

    .venv/bin/python benchmarks/bench_report.py [--groups 20] [--repeat 3] [--jobs 1]

The course's reference scenes (../shared/reference: the 15 scenes, their models generated
as tests/rendering/test_conformance.py does) are copied ``--groups`` times as
``submissions/g01/phase1/test_1_1.xml``...; then the whole command

    vkengine batch submissions --out OUT --compare ../shared/reference [--report REPORT]

runs ``--repeat`` times without and with ``--report``, interleaved (without, with, with,
without, ...: drift in the machine's load falls on both alike). Prints each run's wall
time and CPU time (the command's user + system time, its threads included: steadier than
the wall time on a shared machine), the medians and the overhead (median with / median
without - 1; the target is at most 10 %). Validation is off.
With ``--graded`` it measures what grading adds instead, in the teacher's flow of
docs/usage.md: references made from the scenes by ``vkengine batch master --references
REFS``, then ``vkengine batch submissions --out OUT`` (render only) against ``vkengine
batch submissions --out OUT --compare REFS --report REPORT`` (each scene compared in the
references' look, object by object, and reported), interleaved likewise; it prints the
added milliseconds per scene, and the time of the objects' regions pass alone
(``compare_regions.object_regions``, in this process, per scene).
"""

from __future__ import annotations

import argparse
import os
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from reference_bench import REFERENCE, parse_args, prepare_scene


def make_class(work: Path, groups: int) -> Path:
    """``work/submissions/gNN/phaseK/*.xml`` (with models and textures) for each group."""
    master = work / "master"
    for xml in sorted(REFERENCE.glob("phase*/*.xml")):
        prepare_scene(xml, master / xml.parent.name)
    for png in master.glob("phase*/test_*.png"):   # the references stay in REFERENCE
        png.unlink()
    root = work / "submissions"
    for g in range(1, groups + 1):
        shutil.copytree(master, root / f"g{g:02d}")
    return root


def run(root: Path, out: Path, report: Path | None, jobs: int,
        refs: Path | None = REFERENCE) -> tuple[float, float]:
    cmd = [sys.executable, "-m", "vkengine", "batch", str(root), "--out", str(out),
           "--jobs", str(jobs)]
    if refs is not None:
        cmd += ["--compare", str(refs)]
    if report is not None:
        cmd += ["--report", str(report)]
    r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    done = subprocess.run(cmd, capture_output=True, text=True,
                          env=dict(os.environ, VKENGINE_VALIDATION="0"))
    wall = time.perf_counter() - t0
    r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = r1.ru_utime - r0.ru_utime + r1.ru_stime - r0.ru_stime
    if done.returncode not in (0, 1):
        raise SystemExit(f"bench_report: the batch failed ({done.returncode}):\n"
                         f"{done.stdout[-2000:]}{done.stderr[-2000:]}")
    return wall, cpu


def regions_ms(master: Path) -> float:
    """The objects' regions pass alone: milliseconds per scene of the master copy (each
    scene's regions found once to warm up, then timed)."""
    import vkengine
    from vkengine.commands.compare_regions import object_regions

    with vkengine.Renderer() as r:
        loaded = []
        for xml in sorted(master.rglob("*.xml")):
            try:
                loaded.append((xml, r.load(xml)))
            except vkengine.EngineError:
                continue   # test_1_6: its model is missing, by design
        for xml, sc in loaded:
            object_regions(xml, sc.width, sc.height, 0.0, r)
        t0 = time.perf_counter()
        for xml, sc in loaded:
            object_regions(xml, sc.width, sc.height, 0.0, r)
    return 1000 * (time.perf_counter() - t0) / len(loaded)


def graded(args: argparse.Namespace) -> int:
    """``--graded``: plain batch against graded batch (see the docstring)."""
    with tempfile.TemporaryDirectory(prefix="bench-graded-") as tmp:
        work = Path(tmp)
        root = make_class(work, args.groups)
        scenes = len(list(root.rglob("*.xml")))
        refs = work / "refs"
        made = subprocess.run([sys.executable, "-m", "vkengine", "batch", str(work / "master"),
                               "--references", str(refs)], capture_output=True, text=True)
        if made.returncode not in (0, 1):   # 1: test_1_6 fails to load, by design
            raise SystemExit(f"bench_report: the references failed:\n{made.stderr[-2000:]}")
        print(f"{args.groups} groups, {scenes} scenes; --jobs {args.jobs}; references by "
              f"--references")
        run(root, work / "warm", None, args.jobs, None)
        times: dict[bool, list[tuple[float, float]]] = {False: [], True: []}
        for r in range(args.repeat):
            for grade in ((False, True) if r % 2 == 0 else (True, False)):
                wall, cpu = run(root, work / f"out{r}{int(grade)}",
                                work / f"rep{r}" if grade else None, args.jobs,
                                refs if grade else None)
                times[grade].append((wall, cpu))
                print(f"  run {r + 1}: {'graded' if grade else 'render only'} {wall:7.2f} s "
                      f"wall, {cpu:7.2f} s CPU", flush=True)
        for i, what in enumerate(("wall", "CPU")):
            a = statistics.median(t[i] for t in times[False])
            b = statistics.median(t[i] for t in times[True])
            print(f"median {what} time render only {a:.2f} s, graded {b:.2f} s: "
                  f"+{1000 * (b - a) / scenes:.0f} ms a scene ({100 * (b / a - 1):+.0f} %)")
        print(f"the objects' regions pass alone: {regions_ms(work / 'master'):.0f} ms a "
              "scene (in this process)")
    return 0


def main() -> int:
    args = parse_args(__doc__, "bench_report", (("--groups", 20),), ("--graded",))
    if args is None:
        return 2
    if args.graded:
        return graded(args)
    with tempfile.TemporaryDirectory(prefix="bench-report-") as tmp:
        work = Path(tmp)
        root = make_class(work, args.groups)
        scenes = len(list(root.rglob("*.xml")))
        print(f"{args.groups} groups, {scenes} scenes; --jobs {args.jobs}")
        run(root, work / "warm", None, args.jobs)   # disk cache, shader cache, imports
        times: dict[bool, list[tuple[float, float]]] = {False: [], True: []}
        for r in range(args.repeat):
            order = (False, True) if r % 2 == 0 else (True, False)
            for with_report in order:
                folder = work / f"report{r}" if with_report else None
                wall, cpu = run(root, work / f"out{r}{int(with_report)}", folder, args.jobs)
                times[with_report].append((wall, cpu))
                print(f"  run {r + 1}: {'with' if with_report else 'without'} --report "
                      f"{wall:7.2f} s wall, {cpu:7.2f} s CPU", flush=True)
        size = sum(f.stat().st_size for f in (work / "report0").rglob("*") if f.is_file())
        for i, what in enumerate(("wall", "CPU")):
            a = statistics.median(t[i] for t in times[False])
            b = statistics.median(t[i] for t in times[True])
            print(f"median {what} time without --report {a:.2f} s, with {b:.2f} s: overhead "
                  f"{100 * (b / a - 1):+.1f} % (target <= 10 %)")
        print(f"the report is {size / 2**20:.1f} MiB")
    return 0


if __name__ == "__main__":
    sys.exit(main())
