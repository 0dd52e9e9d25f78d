"""The solar-system demo's speed, offscreen at 1920x1080 and windowed at 1900x900.

    .venv/bin/python benchmarks/bench_demo.py [--frames N] [--repeat R]

MSAA is off for these figures so they compare with OpenGL engines that have none. The
scene time advances 1/60 s per frame, so every frame is a new evaluation of all 2,024
animated instances (on the GPU: rendering/culling.py). "Python share" is the main thread's
CPU time (Python plus the driver calls it makes) over the wall time of the frames; lavapipe
bins and rasterises on threads of its own. The windowed run starts a private Xvfb and uses
--present immediate.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "tests"))

from bench_window import SUMMARY  # noqa: E402
from xvfb import start_xvfb, stop_xvfb  # noqa: E402

from vkengine.demo import SCENE, ensure_models  # noqa: E402
from vkengine.gpu.context import create_context  # noqa: E402
from vkengine.rendering.offscreen import OffscreenRenderer  # noqa: E402
from vkengine.rendering.renderer import RenderOptions  # noqa: E402
from vkengine.scene import load_scene  # noqa: E402


def offscreen(frames: int) -> tuple[float, float]:
    scene = load_scene(SCENE)
    ctx, _ = create_context(validation=False)
    try:
        with OffscreenRenderer(ctx, scene, 1920, 1080, RenderOptions(samples=1)) as off:
            for i in range(10):
                off.draw(i / 60)
            off.finish()
            cpu0, t0 = time.thread_time(), time.perf_counter()
            for i in range(frames - 1):
                off.draw(10 + i / 60)
            off.draw(10 + frames / 60, read=True)
            wall, cpu = time.perf_counter() - t0, time.thread_time() - cpu0
    finally:
        ctx.destroy()
    return frames / wall, cpu / wall


EMPTY = ('<world><window width="1900" height="900"/><camera><position x="0" y="0" z="5"/>'
         '<lookAt x="0" y="0" z="0"/></camera><lights><light type="point" posx="0" posy="1" '
         'posz="0"/></lights><group></group></world>')


def windowed(frames: int, scene: Path = SCENE) -> tuple[float, float, str]:
    proc, display = start_xvfb("1920x1080x24")
    try:
        env = dict(os.environ, DISPLAY=display)
        env.pop("VKENGINE_VALIDATION", None)
        done = subprocess.run([sys.executable, "-m", "vkengine", str(scene), "--frames",
                               str(frames), "--present", "immediate", "--msaa", "1",
                               "--size", "1900x900"], env=env, capture_output=True,
                              text=True, timeout=600)
    finally:
        stop_xvfb(proc)
    m = SUMMARY.search(done.stdout)
    if done.returncode != 0 or m is None:
        raise SystemExit(f"bench_demo: windowed run failed: {done.stderr.strip()}")
    fps, cpu = float(m[2]), float(m[5])
    return fps, cpu * fps / 1000.0, m[0]


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=300)
    parser.add_argument("--repeat", type=int, default=3,
                        help="runs of each measurement; the best is the figure (the machine "
                        "is shared: the others show its noise)")
    args = parser.parse_args()
    ensure_models()
    scene = load_scene(SCENE)
    print(f"{scene.name}: {scene.instance_count} instances, {len(scene.model_files)} model "
          f"files, {len(scene.materials)} materials")
    runs = max(args.repeat, 1)
    off = sorted(offscreen(args.frames) for _ in range(runs))
    win = sorted(windowed(args.frames) for _ in range(runs))
    (off_fps, off_share), (win_fps, win_share, line) = off[-1], win[-1]
    print(f"{'run (best of ' + str(runs) + ')':32s} {'frames/s':>9s} {'Python share':>13s}  "
          f"{'all runs':>20s}  target")
    print(f"{'offscreen 1920x1080, no MSAA':32s} {off_fps:9.1f} {off_share:12.1%}   "
          f"{' '.join(f'{r[0]:.0f}' for r in off):>20s}  >= 100 frames/s, Python <= 5 %")
    print(f"{'window 1900x900 (Xvfb), no MSAA':32s} {win_fps:9.1f} {win_share:12.1%}   "
          f"{' '.join(f'{r[0]:.0f}' for r in win):>20s}  >= 100 frames/s (C++/GL demo: 81)")
    print(f"  engine summary (best run): {line}")
    # What the window path alone allows: under Xvfb (no DRI3) lavapipe presents by
    # sending every frame through the X socket, so even an empty scene is capped.
    with tempfile.TemporaryDirectory() as tmp:
        empty = Path(tmp) / "empty.xml"
        empty.write_text(EMPTY)
        ceiling, _, _ = windowed(args.frames, empty)
    print(f"{'window 1900x900, empty scene':32s} {ceiling:9.1f}   (the Xvfb present ceiling)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
