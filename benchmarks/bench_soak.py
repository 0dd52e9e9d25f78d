"""Renderers created, used once and dropped without ``close()``: the process's memory, open
file descriptors and threads stay flat (issue 32 §16, where 100 of them held 1.37 GB, 106
open files and 602 threads).

Run: .venv/bin/python benchmarks/bench_soak.py [--count 2000] [--warm-up 50] [--close]
     [--json]

Each round makes a ``vkengine.Renderer``, renders a 32 x 32 sphere with it (so that it has
a Vulkan context: instance, device, caches, a target) and drops it; its finalizer
(``weakref.finalize``) destroys the context. The resident set size (VmRSS), open
descriptors (/proc/self/fd) and threads (/proc/self/task) are read after the warm-up
rounds (the allocator's and the driver's first allocations) and then every tenth of the
count; the figure is the growth from the warm-up to the end. ``--close`` calls ``close()``
instead, for comparison. ``--json`` prints one JSON object (tests/api/test_dropped_renderers.py
runs a smaller count this way). Set VKENGINE_VALIDATION=0 to time it without the layer.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time
from pathlib import Path

SCENE = """<world><window width="32" height="32"/><camera><position x="0" y="0" z="3"/>
<lookAt x="0" y="0" z="0"/><up x="0" y="1" z="0"/><projection fov="60" near="1" far="10"/>
</camera><lights><light type="directional" dirx="0" diry="0" dirz="1"/></lights>
<group><models><model file="sphere.3d"/></models></group></world>"""


def usage() -> tuple[float, int, int]:
    """(resident set in MiB, open descriptors, threads) of this process."""
    with open("/proc/self/status") as f:
        rss = next(int(line.split()[1]) for line in f if line.startswith("VmRSS:"))
    return rss / 1024, len(os.listdir("/proc/self/fd")), len(os.listdir("/proc/self/task"))


def soak(scene: Path, count: int, warm_up: int, close: bool, quiet: bool) -> dict:
    import vkengine

    rows = []
    step = max(1, count // 10)
    t0 = time.perf_counter()
    for i in range(1, count + 1):
        r = vkengine.Renderer()
        r.render(scene)
        if close:
            r.close()
        del r
        if i in (warm_up, count) or (i > warm_up and (i - warm_up) % step == 0):
            rss, fds, threads = usage()
            rows.append((i, rss, fds, threads, time.perf_counter() - t0))
            if not quiet:
                print(f"{i:6d} renderers  RSS {rss:8.1f} MiB  fds {fds:4d}  threads "
                      f"{threads:4d}  {rows[-1][4]:7.1f} s", flush=True)
    seconds = time.perf_counter() - t0
    first, last = rows[0], rows[-1]
    return {"count": count, "warm_up": warm_up, "close": close, "seconds": seconds,
            "ms_per_renderer": 1000 * seconds / count,
            "rss_mib": [first[1], last[1]], "fds": [first[2], last[2]],
            "threads": [first[3], last[3]], "rss_growth_mib": last[1] - first[1],
            "rows": rows}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--count", type=int, default=2000)
    ap.add_argument("--warm-up", type=int, default=50)
    ap.add_argument("--close", action="store_true", help="close() each one instead")
    ap.add_argument("--json", action="store_true", help="print one JSON object only")
    args = ap.parse_args()
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
    from generator import sphere, write_model

    with tempfile.TemporaryDirectory() as tmp:
        scene = Path(tmp) / "scene.xml"
        scene.write_text(SCENE)
        write_model(Path(tmp) / "sphere.3d", sphere(1, 16, 8))
        result = soak(scene, args.count, min(args.warm_up, args.count), args.close,
                      args.json)
    if args.json:
        print(json.dumps(result))
    else:
        print(f"{args.count} renderers in {result['seconds']:.1f} s "
              f"({result['ms_per_renderer']:.0f} ms each); from renderer {args.warm_up} "
              f"on: RSS {result['rss_growth_mib']:+.1f} MiB, fds {result['fds'][0]} -> "
              f"{result['fds'][1]}, threads {result['threads'][0]} -> "
              f"{result['threads'][1]}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
