"""Scene-model benchmark: load and per-frame evaluation of large animated scenes (CPU only).

    .venv/bin/python benchmarks/bench_scene.py [--calls 200]

Scenes, generated in a temporary folder:

* ``wide``: 10,000 animated instances three levels deep (1 root group with a timed rotate,
  100 groups with an aligned Catmull-Rom translate + a timed rotate, each holding 99 groups
  with a Catmull-Rom translate + a timed rotate + a scale); the target is <= 2 ms a frame.
* ``deep``: 10,000 nested groups, each with a timed rotate and a model.
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np

from vkengine.scene import load_scene


def curve(rng: np.random.Generator, align: bool) -> str:
    n = int(rng.integers(4, 9))
    pts = "".join(
        '<point x="{:.3f}" y="{:.3f}" z="{:.3f}"/>'.format(*rng.uniform(-5, 5, 3)) for _ in range(n)
    )
    period = rng.uniform(2, 20)
    return f'<translate time="{period:.3f}" align="{str(align).lower()}">{pts}</translate>'


def rotate(rng: np.random.Generator) -> str:
    x, y, z = rng.normal(size=3)
    return f'<rotate time="{rng.uniform(1, 10):.3f}" x="{x:.3f}" y="{y:.3f}" z="{z:.3f}"/>'


def wide_scene(rng: np.random.Generator, mids: int = 100, leaves: int = 99) -> str:
    parts = ["<world><group><transform>", rotate(rng), "</transform>"]
    for _ in range(mids):
        parts += ["<group><transform>", curve(rng, True), rotate(rng), "</transform>"]
        parts.append('<models><model file="sphere.3d"/></models>')
        for j in range(leaves):
            parts += [
                "<group><transform>",
                curve(rng, j % 2 == 0),
                rotate(rng),
                '<scale x="0.1" y="0.1" z="0.1"/>',
                '</transform><models><model file="box.3d"/></models></group>',
            ]
        parts.append("</group>")
    parts.append("</group></world>")
    return "".join(parts)


def deep_scene(depth: int = 10_000) -> str:
    level = "<group><transform><rotate time='7' z='1'/></transform>"
    level += "<models><model file='box.3d'/></models>"
    return "<world>" + level * depth + "</group>" * depth + "</world>"


def bench(name: str, text: str, folder: Path, calls: int) -> None:
    path = folder / f"{name}.xml"
    path.write_text(text)
    for model in ("sphere.3d", "box.3d"):
        (folder / model).write_text("")
    start = time.perf_counter()
    scene = load_scene(path)
    load_s = time.perf_counter() - start
    scene.evaluate(0.0)  # warm-up
    times = []
    for i in range(calls):
        t = 0.016 * (i + 1)  # a new time every call: nothing is served from a cache
        start = time.perf_counter()
        scene.evaluate(t)
        times.append(time.perf_counter() - start)
    print(
        f"{name:5s}: {scene.instance_count} instances, {len(scene.paths)} curves, "
        f"{scene.program.node_count} animated ops | load {load_s * 1e3:.0f} ms | "
        f"evaluate mean {statistics.fmean(times) * 1e3:.3f} ms, "
        f"best {min(times) * 1e3:.3f} ms over {calls} calls"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--calls", type=int, default=200)
    args = parser.parse_args()
    rng = np.random.default_rng(2024)
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        bench("wide", wide_scene(rng), folder, args.calls)
        bench("deep", deep_scene(), folder, args.calls)


if __name__ == "__main__":
    main()
