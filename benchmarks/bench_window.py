"""Windowed frame rate on the phase-4 reference scenes, under a private Xvfb.

    .venv/bin/python benchmarks/bench_window.py [--frames N] [--present MODE] [--msaa N]

Runs ``vkengine SCENE --frames N --present immediate --msaa 1`` for each scene (a fresh
process each, at the scene's window size, no validation layer) and prints frames/s, mean
and p99 frame time and Python CPU ms per frame from the engine's summary line.
Target: test_4_6 at 250 frames/s or more.
"""

from __future__ import annotations

import argparse
import os
import re
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))

from xvfb import start_xvfb, stop_xvfb  # noqa: E402

SCENES = ("test_4_1", "test_4_2", "test_4_3", "test_4_4", "test_4_6")
TARGET = ("test_4_6", 250.0)
SUMMARY = re.compile(r"(\d+) frames, ([\d.]+) frames/s, mean ([\d.]+) ms, p99 ([\d.]+) ms, "
                     r"Python CPU ([\d.]+) ms/frame \((.*), (\d+x\d+)\)")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=1000)
    ap.add_argument("--present", default="immediate", choices=("immediate", "mailbox", "fifo"))
    ap.add_argument("--msaa", default="1")
    ap.add_argument("--shading", nargs="+", default=["phong", "gouraud"],
                    help="phong is the engine's default; gouraud is per-vertex lighting, "
                    "what the fixed-function OpenGL engines compared with do")
    ap.add_argument("scenes", nargs="*", default=list(SCENES))
    args = ap.parse_args()

    from conftest import REFERENCE
    from test_conformance import prepare_scene

    xvfb, display = start_xvfb()
    env = {k: v for k, v in os.environ.items() if k not in ("WAYLAND_DISPLAY",
                                                            "VKENGINE_VALIDATION")}
    env["DISPLAY"] = display
    rows = []
    try:
        with tempfile.TemporaryDirectory(prefix="bench_window_") as tmp:
            for name in args.scenes:
                xml = prepare_scene(REFERENCE / "phase4" / f"{name}.xml", Path(tmp) / name)
                for shading in args.shading:
                    cmd = [sys.executable, "-m", "vkengine", str(xml), "--frames",
                           str(args.frames), "--present", args.present, "--msaa", args.msaa,
                           "--shading", shading]
                    done = subprocess.run(cmd, capture_output=True, text=True, env=env,
                                          timeout=600)
                    m = SUMMARY.search(done.stdout)
                    if done.returncode != 0 or m is None:
                        print(f"{name}: failed (exit {done.returncode})\n{done.stdout}"
                              f"{done.stderr}", file=sys.stderr)
                        return 1
                    rows.append((f"{name} {shading}", float(m[2]), float(m[3]), float(m[4]),
                                 float(m[5]), m[7], m[6]))
    finally:
        stop_xvfb(xvfb)

    print(f"vkengine windowed: --frames {args.frames} --present {args.present} "
          f"--msaa {args.msaa}, Xvfb {display}, device {rows[0][6]}")
    print(f"{'scene':<18} {'size':>8} {'frames/s':>9} {'mean ms':>8} {'p99 ms':>8} "
          f"{'py CPU ms':>10}")
    for name, fps, mean, p99, cpu, size, _ in rows:
        print(f"{name:<18} {size:>8} {fps:9.1f} {mean:8.2f} {p99:8.2f} {cpu:10.3f}")
    for name, fps, *_ in rows:
        if name.split()[0] == TARGET[0]:
            ok = fps >= TARGET[1]
            print(f"target {name} >= {TARGET[1]:.0f} frames/s: "
                  f"{'met' if ok else 'MISSED'} ({fps:.1f})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
