"""The fragment shader's cost, term by term: rasteriser CPU time per pixel of a full-window plane.

    .venv/bin/python benchmarks/bench_fragment.py [--size WxH] [--frames N] [--rounds R]
        [--counts 0 1 3 8] [--kinds directional point spot] [--only REGEX]
        [--env LABEL:VAR=V,VAR=V ...] [--shading phong|gouraud]

One textured or untextured plane fills the window (two triangles, so vertex shading and
binning are nothing), lit by 0, 1, 3 or 8 lights of one kind, with a diffuse-only or a
specular material (specular white, shininess 32), untextured, with a 64x64 texture
magnified ~8x ("mag") or a 4096x4096 one minified ~8x ("min", the mip chain read). Each
configuration is one offscreen renderer (MSAA off) that draws ``--frames`` frames after 10
warm-up frames; the figure is the CPU time of lavapipe's rasteriser threads
("llvmpipe-N", from /proc/self/task/*/schedstat) per frame divided by the pixels: nanoseconds
of CPU per pixel. CPU time counts only what those threads ran, so the machine's other load
disturbs it much less than wall time (it still does through caches and frequency). Every
configuration runs once per round, the rounds one after another, each round in a fresh
process (``--env`` configurations, e.g. ``system:VKENGINE_SYSTEM_MESA=1`` for Debian's
Mesa 22.3 or ``exact:GALLIVM_PERF=``, run in their own processes in the same round);
figures are medians over the rounds.

    bench_fragment.py --rounds 3
    bench_fragment.py --rounds 3 --counts 0 1 8 --env system:VKENGINE_SYSTEM_MESA=1
    bench_fragment.py --only 'point' --env noquad:GALLIVM_PERF=brilinear,rho_approx,no_quad_lod
"""

from __future__ import annotations

import argparse
import json
import os
import re
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from bench_frame import parse_env  # noqa: E402

TEXTURES = {"mag": 64, "min": 4096}


def rasteriser_ns() -> dict[int, int]:
    """tid -> nanoseconds on a CPU of each of lavapipe's rasteriser threads ("llvmpipe-N"),
    from /proc/self/task/*/schedstat (finer than stat's clock ticks)."""
    out = {}
    for tid in os.listdir("/proc/self/task"):
        try:
            name = Path(f"/proc/self/task/{tid}/comm").read_text().strip()
            ran = int(Path(f"/proc/self/task/{tid}/schedstat").read_text().split()[0])
        except OSError:   # the thread ended meanwhile
            continue
        if name.startswith("llvmpipe"):
            out[int(tid)] = ran
    return out


def light_xml(kind: str, i: int, n: int) -> str:
    """The i-th of n lights of ``kind``, spread over the plane so each lights part of it."""
    x = -1.0 + 2.0 * (i + 0.5) / max(n, 1)
    if kind == "directional":
        return f'<light type="directional" dirx="{x:.3f}" diry="1" dirz="0.3"/>'
    if kind == "point":
        return f'<light type="point" posx="{x:.3f}" posy="0.6" posz="0.2"/>'
    return (f'<light type="spotlight" posx="{x:.3f}" posy="1" posz="0" dirx="0" diry="-1" '
            'dirz="0" cutoff="80"/>')


def scene_xml(kind: str, count: int, texture: str, specular: bool, size: tuple[int, int]
              ) -> str:
    """A plane of side 4 seen from above at 1.5: it fills a 60-degree view."""
    lights = "".join(light_xml(kind, i, count) for i in range(count))
    tex = f'<texture file="tex_{texture}.png"/>' if texture != "none" else ""
    spec = ('<specular R="255" G="255" B="255"/><shininess value="32"/>' if specular
            else '<specular R="0" G="0" B="0"/><shininess value="0"/>')
    return (f'<world><window width="{size[0]}" height="{size[1]}"/><camera>'
            '<position x="0" y="1.5" z="0.0001"/><lookAt x="0" y="0" z="0"/>'
            '<up x="0" y="1" z="0"/><projection fov="60" near="0.5" far="10"/></camera>'
            f'<lights>{lights}</lights><group><models><model file="plane.3d">{tex}'
            f'<color><diffuse R="200" G="200" B="200"/><ambient R="50" G="50" B="50"/>{spec}'
            '</color></model></models></group></world>')


def configs(args: argparse.Namespace) -> list[tuple[str, int, str, bool]]:
    out = []
    for texture in ("none", "mag", "min"):
        for specular in (False, True):
            out.append(("none", 0, texture, specular))
            for kind in args.kinds:
                out += [(kind, n, texture, specular) for n in args.counts if n > 0]
    name = re.compile(args.only) if args.only else None
    return [c for c in out if name is None or name.search(label(c))]


def label(c: tuple[str, int, str, bool]) -> str:
    kind, n, texture, specular = c
    return f"{n} {kind:<11} tex {texture:<4} {'spec' if specular else 'diff'}"


def prepare(folder: Path) -> None:
    """The plane model and the two textures."""
    import numpy as np
    from PIL import Image

    subprocess.run([sys.executable, "-m", "generator", "plane", "4", "1",
                    str(folder / "plane.3d")], check=True, capture_output=True)
    rng = np.random.default_rng(1)
    for name, side in TEXTURES.items():
        img = rng.integers(0, 256, (side, side, 3), dtype=np.uint8)
        Image.fromarray(img).save(folder / f"tex_{name}.png")


def child(args: argparse.Namespace) -> None:
    """One round of every configuration in this process; prints one JSON line."""
    from vkengine.gpu.context import create_context
    from vkengine.rendering.offscreen import OffscreenRenderer
    from vkengine.rendering.renderer import RenderOptions
    from vkengine.scene import load_scene

    w, h = map(int, args.size.split("x"))
    result = {}
    ctx, _ = create_context(validation=False)
    try:
        with tempfile.TemporaryDirectory() as tmp:
            folder = Path(tmp)
            prepare(folder)
            for c in configs(args):
                xml = folder / "scene.xml"
                xml.write_text(scene_xml(*c, (w, h)))
                scene = load_scene(xml)
                opts = RenderOptions(shading=args.shading, samples=1)
                with OffscreenRenderer(ctx, scene, w, h, opts) as off:
                    for i in range(10):
                        off.draw(i / 60)
                    off.finish()
                    before = rasteriser_ns()
                    for i in range(args.frames - 1):
                        off.draw(1 + i / 60)
                    off.draw(2, read=True)
                    after = rasteriser_ns()
                spent = sum(ns - before.get(tid, 0) for tid, ns in after.items())
                result[label(c)] = spent / args.frames / (w * h)
    finally:
        ctx.destroy()
    print(json.dumps(result))


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--size", default="512x512")
    ap.add_argument("--frames", type=int, default=60)
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--counts", type=int, nargs="+", default=[0, 1, 3, 8])
    ap.add_argument("--kinds", nargs="+", default=["directional", "point", "spot"],
                    choices=["directional", "point", "spot"])
    ap.add_argument("--only", help="a regular expression: only configurations it finds")
    ap.add_argument("--shading", default="phong", choices=("phong", "gouraud"))
    ap.add_argument("--env", nargs="*", default=[], metavar="LABEL:VAR=V,...")
    ap.add_argument("--child", action="store_true", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if not re.fullmatch(r"\d+x\d+", args.size) or args.frames < 2 or args.rounds < 1:
        ap.error("--size is WxH, --frames at least 2, --rounds at least 1")
    if args.child:
        child(args)
        return 0
    envs = [("base", {})] + [parse_env(s, "bench_fragment: --env") for s in args.env]
    argv = [sys.executable, __file__, "--child", "--size", args.size, "--frames",
            str(args.frames), "--shading", args.shading, "--counts",
            *map(str, args.counts), "--kinds", *args.kinds]
    argv += ["--only", args.only] if args.only else []
    runs: dict[str, list[dict[str, float]]] = {lbl: [] for lbl, _ in envs}
    for _ in range(args.rounds):
        for lbl, extra in envs:
            env = {**os.environ, "VKENGINE_VALIDATION": "0", **extra}
            done = subprocess.run(argv, env=env, capture_output=True, text=True, timeout=900)
            if done.returncode != 0:
                last = (done.stderr.strip().splitlines() or ["no output"])[-1]
                raise SystemExit(f"bench_fragment: run {lbl!r} failed: {last}")
            runs[lbl].append(json.loads(done.stdout.strip().splitlines()[-1]))
    print(f"rasteriser CPU ns per pixel, {args.size}, {args.shading}, {args.frames} frames, "
          f"medians of {args.rounds} round(s); columns: " + ", ".join(runs))
    for name in runs["base"][0]:
        cells = [f"{statistics.median(r[name] for r in runs[lbl]):7.2f}" for lbl in runs]
        print(f"{name}  " + " ".join(cells))
    return 0


if __name__ == "__main__":
    sys.exit(main())
