"""The solar-system demo (``make demo``): a window when there is a display, else PNGs.

    python -m vkengine.demo                      # window, or out/solar_system.png
    python -m vkengine.demo --frames 120 --fps 30   # out/solar_system_0000.png ... (+ mp4)

The models the scene names are generated on first use from the commands listed in
the scene's header comment; the textures are committed (scenes/textures/*.png, made by
scenes/textures/make_textures.py).
"""

from __future__ import annotations

import argparse
import os
import re
import shutil
import subprocess
import sys
import time
from pathlib import Path

from .errors import EngineError

ROOT = Path(__file__).resolve().parents[1]
SCENE = ROOT / "scenes" / "solar_system.xml"
OUT = ROOT / "out"
_MODEL_LINE = re.compile(r"^\s*(models/\S+\.3d)\s+generator\s+(.+?)\s*$", re.MULTILINE)


def ensure_models(scene: Path = SCENE) -> list[Path]:
    """Generate every model listed in the scene's header comment that is missing or older
    than the scene file or the generator's code (an update of the project remakes them)."""
    import generator
    from generator.cli import main as generator_main

    made = []
    text = scene.read_text(encoding="utf-8")
    sources = [scene, *Path(generator.__file__).parent.glob("*.py")]
    newest = max(p.stat().st_mtime for p in sources)
    for rel, command in _MODEL_LINE.findall(text):
        target = scene.parent / rel
        if target.exists() and target.stat().st_mtime >= newest:
            continue
        target.parent.mkdir(parents=True, exist_ok=True)
        argv = command.split()
        # Paths in the commands are relative to the scene's folder.
        argv = [str(scene.parent / a) if "/" in a else a for a in argv]
        if generator_main(argv) != 0:
            raise EngineError(f"{scene}: could not generate {rel} ({command})")
        made.append(target)
    return made


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="python -m vkengine.demo", description=__doc__.split(
        "\n")[0])
    p.add_argument("--frames", type=int, help="offscreen: render N frames as a PNG sequence")
    p.add_argument("--fps", type=float, default=30.0, help="scene frames per second (30)")
    p.add_argument("--time", type=float, default=12.0, help="scene time of the (first) frame")
    p.add_argument("--size", default="1920x1080", help="offscreen image size (1920x1080)")
    p.add_argument("--output", default=str(OUT / "solar_system.png"), help="PNG path")
    p.add_argument("--window", action="store_true", help="force the window (needs DISPLAY)")
    p.add_argument("--offscreen", action="store_true", help="render PNGs even with a display")
    return p


def main(argv: list[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    try:
        made = ensure_models()
        if made:
            print(f"demo: generated {len(made)} model(s): " + ", ".join(p.name for p in made))
        has_display = bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))
        if (has_display and not args.offscreen) or args.window:
            return _window()
        return _offscreen(args)
    except EngineError as exc:
        print(f"demo: {exc}", file=sys.stderr)
        return 1


def _window() -> int:
    from .cli import main as engine_main

    print(f"demo: opening {SCENE.name} in a window (orbit camera around the Sun)")
    return engine_main([str(SCENE)])


def _offscreen(args: argparse.Namespace) -> int:
    from .api import write_png
    from .cli import write_sequence
    from .gpu.context import create_context
    from .rendering.offscreen import OffscreenRenderer
    from .rendering.renderer import RenderOptions
    from .rendering.resources import ModelPrefetch
    from .scene import load_scene

    w, h = (int(v) for v in args.size.lower().split("x"))
    t0 = time.perf_counter()
    scene = load_scene(SCENE)
    prefetch = ModelPrefetch(scene.model_files)
    ctx, _ = create_context()
    out = Path(args.output)
    try:
        with OffscreenRenderer(ctx, scene, w, h, RenderOptions(), prefetch) as off:
            if not args.frames:
                write_png(out, off.draw(args.time, read=True))
                print(f"demo: no display, so rendered {scene.name} offscreen at {w}x{h}, "
                      f"t = {args.time:g} s, on {ctx.device_name} in "
                      f"{time.perf_counter() - t0:.1f} s")
                print(f"demo: wrote {out}")
                return 0
            paths = write_sequence(off, out, args.frames, args.fps, args.time)
            print(f"demo: wrote {paths[0]} .. {paths[-1]}")
            _encode_video(out, args.fps)
    finally:
        ctx.destroy()
    return 0


def _encode_video(out: Path, fps: float) -> None:
    """An mp4 of the sequence when ffmpeg is installed (it is optional)."""
    ffmpeg = shutil.which("ffmpeg")
    if ffmpeg is None:
        print("demo: (install ffmpeg to get a video of the sequence too)")
        return
    video = out.with_suffix(".mp4")
    cmd = [ffmpeg, "-y", "-loglevel", "error", "-framerate", f"{fps:g}", "-i",
           str(out.with_name(f"{out.stem}_%04d.png")), "-pix_fmt", "yuv420p", str(video)]
    if subprocess.run(cmd).returncode == 0:
        print(f"demo: wrote {video}")


if __name__ == "__main__":
    sys.exit(main())
