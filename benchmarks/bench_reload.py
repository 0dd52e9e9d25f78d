"""What a live reload that changes the lights costs: a new renderer and its first frame.

    .venv/bin/python benchmarks/bench_reload.py [--scene test_4_6] [--rounds R]

The window's reload (``WindowApp.reload``) loads the scene again and builds a new renderer,
whose pipelines (specialised to the light counts and the materials) are compiled when it
is built or first drawn. Here, offscreen at the scene's size, the scene is drawn, then
reloaded ``--rounds`` times with its lights changed each time (one light of each kind
added in turn, so each reload needs pipelines no earlier one built): the figures are the
milliseconds from loading the file to the first frame read back (wall, and the CPU time
of all the process's threads, which the machine's load disturbs less), and the number of
pipelines the new renderer built, medians and every run. A 60 frames/s window shows a
reload as one long frame of that length.

    bench_reload.py --rounds 6
"""

from __future__ import annotations

import argparse
import re
import statistics
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "tests"))

EXTRA = ('<light type="directional" dirx="1" diry="1" dirz="{k}"/>',
         '<light type="point" posx="{k}" posy="1" posz="1"/>',
         '<light type="spotlight" posx="0" posy="2" posz="{k}" dirx="0" diry="-1" dirz="0" '
         'cutoff="40"/>')


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scene", default="test_4_6")
    ap.add_argument("--rounds", type=int, default=6)
    args = ap.parse_args()
    from conftest import REFERENCE
    from test_conformance import prepare_scene

    from vkengine.gpu.context import create_context
    from vkengine.rendering.offscreen import OffscreenRenderer
    from vkengine.rendering.renderer import RenderOptions
    from vkengine.scene import load_scene

    ctx, _ = create_context(validation=False)
    times, cpus, built = [], [], []
    try:
        with tempfile.TemporaryDirectory() as tmp:
            xml = prepare_scene(REFERENCE / "phase4" / f"{args.scene}.xml", Path(tmp))
            text = xml.read_text()
            scene = load_scene(xml)
            opts = RenderOptions(samples=1)
            with OffscreenRenderer(ctx, scene, scene.width, scene.height, opts) as off:
                off.draw(0.0, read=True)
            added = ""
            for k in range(args.rounds):
                added += EXTRA[k % 3].format(k=k + 1)
                xml.write_text(re.sub(r"<lights>", "<lights>" + added, text, count=1))
                t0, c0 = time.perf_counter(), time.process_time()
                scene = load_scene(xml)
                with OffscreenRenderer(ctx, scene, scene.width, scene.height, opts) as off:
                    off.draw(0.0, read=True)
                    times.append((time.perf_counter() - t0) * 1000)
                    cpus.append((time.process_time() - c0) * 1000)
                    built.append(len(off.renderer.pipelines._pipelines))
    finally:
        ctx.destroy()
    print(f"{args.scene}: reload with changed lights to first frame, {args.rounds} runs: "
          f"median {statistics.median(times):.0f} ms (" + " ".join(f"{t:.0f}" for t in times)
          + f"); CPU of all threads: median {statistics.median(cpus):.0f} ms ("
          + " ".join(f"{t:.0f}" for t in cpus)
          + f"); pipelines built per renderer: {' '.join(map(str, built))}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
