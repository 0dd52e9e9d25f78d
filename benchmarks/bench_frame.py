"""Where an offscreen frame's time goes: wall ms and CPU ms per frame of each thread.

    .venv/bin/python benchmarks/bench_frame.py [--scene test_4_6|demo] [--frames N]
        [--rounds R] [--shading gouraud|phong] [--size WxH] [--env LABEL:VAR=V,VAR=V ...]

Each run is a fresh process that renders ``--frames`` frames offscreen (MSAA off, two in
flight, after 20 warm-up frames) and reads /proc/self/task/*/stat before and after: the
CPU time per frame of the engine's own thread ("main"), lavapipe's queue thread (vertex
shading and binning; it inherits the name "python") and its rasteriser threads
("llvmpipe-N"). On this busy 2-core machine the CPU figures vary much less than wall time.

``--env`` runs one configuration per label with those environment variables (an empty
value is kept: ``exact:GALLIVM_PERF=`` gives exact trilinear filtering); ``base`` (the
environment as it is) always runs first. Every configuration runs once per round, the
rounds one after another, so a slow phase of the machine hits all alike; the figures are
medians over the rounds, every run's wall time is listed.

    bench_frame.py --rounds 8 --env exact:GALLIVM_PERF= system:VKENGINE_SYSTEM_MESA=1
    bench_frame.py --scene demo --rounds 4 --env system:VKENGINE_SYSTEM_MESA=1
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "tests"))
TICKS = os.sysconf("SC_CLK_TCK")


def thread_times() -> dict[int, tuple[str, float]]:
    """tid -> (name, CPU seconds) of every thread of this process; "main" for its own."""
    out = {}
    for tid in os.listdir("/proc/self/task"):
        try:
            stat = Path(f"/proc/self/task/{tid}/stat").read_text()
        except OSError:   # the thread ended meanwhile
            continue
        name = stat[stat.index("(") + 1:stat.rindex(")")]
        fields = stat[stat.rindex(")") + 2:].split()
        out[int(tid)] = ("main" if int(tid) == os.getpid() else name,
                         (int(fields[11]) + int(fields[12])) / TICKS)
    return out


def child(args: argparse.Namespace) -> None:
    """One run in this process; prints one JSON line."""
    from vkengine.gpu.context import create_context
    from vkengine.rendering.offscreen import OffscreenRenderer
    from vkengine.rendering.renderer import RenderOptions
    from vkengine.scene import load_scene

    with tempfile.TemporaryDirectory() as tmp:
        if args.scene == "demo":
            from vkengine.commands.demo import SCENE, ensure_models
            ensure_models()
            xml, size = SCENE, (1920, 1080)
        else:
            from conftest import REFERENCE
            from helpers.reference import prepare_scene
            xml = prepare_scene(REFERENCE / "phase4" / f"{args.scene}.xml", Path(tmp))
            size = None
        scene = load_scene(xml)
        w, h = (map(int, args.size.split("x")) if args.size
                else size or (scene.width, scene.height))
        shading = args.shading or ("gouraud" if args.scene != "demo" else "phong")
        ctx, _ = create_context(validation=False)
        try:
            with OffscreenRenderer(ctx, scene, w, h, RenderOptions(shading=shading,
                                                                   samples=1)) as off:
                for i in range(20):
                    off.draw(i / 60)
                off.finish()
                before, t0 = thread_times(), time.perf_counter()
                for i in range(args.frames - 1):
                    off.draw(10 + i / 60)
                off.draw(10 + args.frames / 60, read=True)
                wall, after = time.perf_counter() - t0, thread_times()
        finally:
            ctx.destroy()
    per: dict[str, float] = {}
    for tid, (name, cpu) in after.items():
        spent = cpu - before.get(tid, (name, 0.0))[1]
        per[name] = per.get(name, 0.0) + spent * 1000 / args.frames
    print(json.dumps({"wall": wall * 1000 / args.frames, "threads": per}))


def parse_env(spec: str, where: str = "bench_frame: --env") -> tuple[str, dict[str, str]]:
    """``LABEL:VAR=VALUE,VAR=VALUE`` as (label, {VAR: VALUE}); ``where`` names the option
    in the one-line error (bench_cpp.py's --other-env takes the same form)."""
    label, sep, assigns = spec.partition(":")
    if not sep or not label:
        raise SystemExit(f"{where} {spec!r}: expected LABEL:VAR=VALUE[,VAR=VALUE]")
    env = {}
    for item in filter(None, assigns.split(",")):
        var, eq, value = item.partition("=")
        if not eq or not var:
            raise SystemExit(f"{where} {spec!r}: {item!r} is not VAR=VALUE")
        env[var] = value
    return label, env


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scene", default="test_4_6",
                        help="a phase-4 reference scene's name, or demo (1920x1080)")
    parser.add_argument("--frames", type=int, default=400)
    parser.add_argument("--rounds", type=int, default=5)
    parser.add_argument("--shading", choices=("gouraud", "phong"))
    parser.add_argument("--size", help="WxH instead of the scene's own size")
    parser.add_argument("--env", nargs="*", default=[], metavar="LABEL:VAR=V,...")
    parser.add_argument("--child", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.frames < 2 or args.rounds < 1:
        parser.error("--frames must be at least 2 and --rounds at least 1")
    if args.child:
        child(args)
        return 0
    configs = [("base", {})] + [parse_env(s) for s in args.env]
    argv = [sys.executable, __file__, "--child", "--scene", args.scene, "--frames",
            str(args.frames)]
    argv += ["--shading", args.shading] if args.shading else []
    argv += ["--size", args.size] if args.size else []
    runs: dict[str, list[dict]] = {label: [] for label, _ in configs}
    for _ in range(args.rounds):
        for label, extra in configs:
            done = subprocess.run(argv, env={**os.environ, **extra}, capture_output=True,
                                  text=True, timeout=600)
            if done.returncode != 0:
                last = (done.stderr.strip().splitlines() or ["no output"])[-1]
                raise SystemExit(f"bench_frame: run {label!r} failed: {last}")
            runs[label].append(json.loads(done.stdout.strip().splitlines()[-1]))
    print(f"{args.scene}, {args.frames} frames, {args.rounds} rounds; medians, ms per frame")
    for label, results in runs.items():
        names = sorted({n for r in results for n in r["threads"]})
        med = {n: statistics.median(r["threads"].get(n, 0.0) for r in results) for n in names}
        cpu = statistics.median(sum(r["threads"].values()) for r in results)
        walls = " ".join(f"{r['wall']:.2f}" for r in results)
        threads = " ".join(f"{n} {v:.2f}" for n, v in med.items() if v >= 0.005)
        print(f"{label:12s} wall {statistics.median(r['wall'] for r in results):6.2f}  "
              f"CPU {cpu:6.2f}  [{threads}]  (wall of each run: {walls})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
