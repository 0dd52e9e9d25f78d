"""Offscreen rendering speed: frames/s and Python CPU per frame.

    .venv/bin/python benchmarks/bench_render.py [--frames N]

Frames are rendered and waited for (two in flight), only the last is read back.
"Python ms/frame" is the CPU time of the main thread (Python plus the driver calls it
makes); lavapipe rasterises on its own threads. Each phase-4 reference scene is run
the course's way (Gouraud, no MSAA, as the OpenGL engines compared with have none)
and with the defaults (Phong, MSAA 4). Targets are from the issue; the comparison
figures are a C++/OpenGL course engine on llvmpipe on this machine.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
# The checkout itself too: tests/generator/ would otherwise be taken for the generator
# package (a namespace portion wins over an editable install's finder).
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "tests"))

from conftest import REFERENCE  # noqa: E402
from helpers.reference import prepare_scene  # noqa: E402

from generator import box, cone, sphere, write_model  # noqa: E402
from vkengine.gpu.context import create_context  # noqa: E402
from vkengine.rendering.offscreen import OffscreenRenderer  # noqa: E402
from vkengine.rendering.renderer import RenderOptions  # noqa: E402
from vkengine.scene import load_scene  # noqa: E402

TARGETS = {"test_4_6": ">= 300 (C++/GL 211)", "test_4_1": ">= 1000 (C++/GL 1040)"}


def measure(xml: Path, opts: RenderOptions, frames: int, size: tuple[int, int] | None = None
            ) -> tuple[float, float, int]:
    """(frames/s, main-thread CPU ms per frame, MSAA samples used)."""
    scene = load_scene(xml)
    w, h = size or (scene.width, scene.height)
    ctx, _ = create_context(validation=False)
    try:
        with OffscreenRenderer(ctx, scene, w, h, opts) as off:
            for i in range(10):   # warm-up: pipelines compiled, caches hot
                off.draw(i / 60)
            off.finish()
            cpu0, t0 = time.thread_time(), time.perf_counter()
            for i in range(frames - 1):
                off.draw(i / 60)
            off.draw((frames - 1) / 60, read=True)
            wall, cpu = time.perf_counter() - t0, time.thread_time() - cpu0
            return frames / wall, cpu / frames * 1000, off.renderer.samples
    finally:
        ctx.destroy()


def many_instances(tmp: Path, n: int = 10_000) -> Path:
    """n animated instances of three meshes (timed rotation + Catmull-Rom orbit each)."""
    for name, mesh in (("s.3d", sphere(1, 8, 6)), ("b.3d", box(1, 1)), ("c.3d", cone(1, 2, 6, 1))):
        write_model(tmp / name, mesh)
    groups = []
    for i in range(n):
        r = 5 + (i % 100) * 0.4
        pts = "".join(f'<point x="{r * c:.3f}" y="{(i % 7) * 0.3:.2f}" z="{r * s:.3f}"/>'
                      for c, s in ((1, 0), (0, 1), (-1, 0), (0, -1)))
        groups.append(
            f'<group><transform><translate time="{20 + i % 13}">{pts}</translate>'
            f'<rotate time="{3 + i % 5}" x="0" y="1" z="0"/><scale x="0.2" y="0.2" z="0.2"/>'
            f'</transform><models><model file="{"sbc"[i % 3]}.3d"/></models></group>')
    xml = tmp / "many.xml"
    xml.write_text('<world><window width="512" height="512"/><camera><position x="0" y="40" '
                   'z="60"/><lookAt x="0" y="0" z="0"/></camera><lights><light type="point" '
                   f'posx="0" posy="10" posz="0"/></lights><group>{"".join(groups)}</group>'
                   "</world>")
    return xml


def first_frame(tmp: Path) -> tuple[float, float]:
    """Best-of-3 wall time of ``vkengine big.xml --output`` for a 1M-vertex sphere."""
    write_model(tmp / "big.3d", sphere(1, 1000, 1000))
    xml = tmp / "big.xml"
    xml.write_text('<world><window width="512" height="512"/><camera><position x="0" y="1" '
                   'z="3"/><lookAt x="0" y="0" z="0"/></camera><lights><light '
                   'type="directional" dirx="1" diry="1" dirz="1"/></lights><group><models>'
                   '<model file="big.3d"/></models></group></world>')
    times = {}
    for msaa in ("1", "4"):
        best = float("inf")
        for _ in range(3):
            t0 = time.perf_counter()
            subprocess.run([sys.executable, "-m", "vkengine", str(xml), "--output",
                            str(tmp / "big.png"), "--msaa", msaa], check=True,
                           capture_output=True)
            best = min(best, time.perf_counter() - t0)
        times[msaa] = best
    return times["1"], times["4"]


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=300)
    args = parser.parse_args()
    rows = []
    with tempfile.TemporaryDirectory() as tmp_name:
        tmp = Path(tmp_name)
        for xml in sorted((REFERENCE / "phase4").glob("test_4_*.xml")):
            scene = prepare_scene(xml, tmp / xml.stem)
            for label, opts in (("gouraud, no MSAA", RenderOptions(shading="gouraud",
                                                                   samples=1)),
                                ("phong, MSAA 4", RenderOptions(samples=4))):
                fps, cpu, _ = measure(scene, opts, args.frames)
                target = TARGETS.get(xml.stem, "") if label.startswith("gouraud") else ""
                rows.append((f"{xml.stem} 512x512", label, fps, cpu, target))
        many = many_instances(tmp)
        fps, cpu, _ = measure(many, RenderOptions(samples=1), 100)
        rows.append(("10,000 animated instances", "phong, no MSAA", fps, cpu,
                     "Python <= 5 ms/frame"))
        one, four = first_frame(tmp)
    print(f"{'scene':28s} {'mode':18s} {'frames/s':>9s} {'Python ms/frame':>16s}  target")
    for name, label, fps, cpu, target in rows:
        print(f"{name:28s} {label:18s} {fps:9.0f} {cpu:16.3f}  {target}")
    print(f"\nfirst frame of a 1M-vertex sphere from process start (best of 3): "
          f"{one:.2f} s without MSAA, {four:.2f} s with MSAA 4 (target <= 0.6 s; "
          "C++/GL 3.2 s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
