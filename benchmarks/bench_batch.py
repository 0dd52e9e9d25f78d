"""``vkengine batch`` against one ``vkengine.render()`` per scene, on the course's scenes.

    .venv/bin/python benchmarks/bench_batch.py [--repeat 3] [--jobs 1]

The reference scenes (../shared/reference: those with a screenshot, and test_1_6 if it
loads) get their models generated as tests/rendering/test_conformance.py does. Then, in the course's
look (axes, Gouraud) at each scene's window size:

* single: each scene rendered by one ``vkengine.render()`` call in one Python process (a
  Vulkan context, models, textures and pipelines each time; after one untimed render, so
  imports and first-use costs are not counted): the time of each call, the best of
  ``--repeat`` runs per scene, summed;
* batch: the whole ``vkengine batch SCENES... --out DIR`` command (process start-up and
  imports included), best of ``--repeat``.

Prints both and the ratio batch / sum of singles (the target is <= 1.5). Validation is off.
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from reference_bench import REFERENCE, parse_args, prepare_scene

SINGLE = """
import sys, time, vkengine
vkengine.render(sys.argv[1], axes=True, shading="gouraud")   # imports, first-use costs
for xml in sys.argv[1:]:
    t0 = time.perf_counter()
    vkengine.render(xml, axes=True, shading="gouraud")
    print(f"{time.perf_counter() - t0:.4f}")
"""


def scenes(work: Path) -> list[Path]:
    from vkengine.errors import EngineError
    from vkengine.scene import load_scene

    out = []
    for xml in sorted(REFERENCE.glob("phase*/*.xml")):
        if not xml.with_suffix(".png").exists() and xml.stem != "test_1_6":
            continue
        try:
            path = prepare_scene(xml, work / xml.stem)
            load_scene(path)
        except (EngineError, AssertionError, SystemExit) as exc:
            print(f"  left out {xml.name}: {str(exc).splitlines()[0] if str(exc) else exc}")
            continue
        out.append(path)
    return out


def main() -> int:
    args = parse_args(__doc__, "bench_batch", ())
    if args is None:
        return 2
    with tempfile.TemporaryDirectory(prefix="bench-batch-") as tmp:
        work = Path(tmp)
        print("preparing the reference scenes (generating their models)")
        xmls = scenes(work)
        names = [x.stem for x in xmls]
        print(f"{len(xmls)} scenes: {' '.join(names)}")
        env = dict(os.environ, VKENGINE_VALIDATION="0")
        # A first scene rendered once in a separate process warms the disk cache and
        # lavapipe's shader cache for both sides alike.
        subprocess.run([sys.executable, "-c", SINGLE, str(xmls[0])], env=env, check=True,
                       capture_output=True)
        best = [float("inf")] * len(xmls)
        for _ in range(args.repeat):
            done = subprocess.run([sys.executable, "-c", SINGLE, *map(str, xmls)], env=env,
                                  check=True, capture_output=True, text=True)
            for i, line in enumerate(done.stdout.split()):
                best[i] = min(best[i], float(line))
        batch = float("inf")
        for _ in range(args.repeat):
            t0 = time.perf_counter()
            done = subprocess.run([sys.executable, "-m", "vkengine", "batch", *map(str, xmls),
                                   "--out", str(work / "out"), "--axes", "--shading",
                                   "gouraud", "--jobs", str(args.jobs)], env=env,
                                  capture_output=True, text=True)
            wall = time.perf_counter() - t0
            if done.returncode != 0:
                print(done.stdout + done.stderr)
                return 1
            batch = min(batch, wall)
        summary = done.stdout.strip().splitlines()[-1]
    print(f"{'scene':<10} single render (s)")
    for name, t in zip(names, best, strict=True):
        print(f"{name:<10} {t:8.3f}")
    total = sum(best)
    print("\n".join([
        f"sum of single renders: {total:.2f} s (vkengine.render() per scene, best of "
        f"{args.repeat})",
        f"vkengine batch, whole command: {batch:.2f} s (best of {args.repeat}; its own "
        f"line: {summary})",
        f"ratio batch / sum of singles: {batch / total:.2f} (target <= 1.5)"]))
    return 0


if __name__ == "__main__":
    sys.exit(main())
