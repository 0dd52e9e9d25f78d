"""The solar-system demo (``vkengine demo``, ``make demo``): a window when there is a
display, else an image.

    vkengine demo                            # a window, or out/solar_system.png
    vkengine demo --frames 120 --fps 30      # out/solar_system_0000.png ... (+ an mp4)
    vkengine demo --offscreen -o demo.webp --size 960x540 --time 20

``python -m vkengine.commands.demo`` is the same command. The scene is the engine's own
(``data_dir("scenes") / "solar_system.xml"``). The models it names are generated on first
use from the commands listed in the scene's header comment; the textures are committed
(scenes/textures/*.png, made by scenes/textures/make_textures.py). Where the scene's folder
cannot be written (an installed package), the scene, its textures and the generator's
inputs are copied into a per-user cache, ``$XDG_CACHE_HOME/vkengine/demo/`` (default
``~/.cache/vkengine/demo/``), the models are made there, and that copy is drawn.

The default output is ``out/solar_system.png`` in the current folder (``out/`` is made); an
``--output`` of your own must be in a folder that exists (see ``vkengine.commands.cli``).
"""

from __future__ import annotations

import argparse
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from ..data import data_dir, is_packaged
from ..errors import EngineError

SCENE_NAME = "solar_system.xml"
DEFAULT_OUTPUT = Path("out") / "solar_system.png"   # relative to the current folder
DEFAULT_TIME = 12.0
_MODEL_LINE = re.compile(r"^\s*(models/\S+\.3d)\s+generator\s+(.+?)\s*$", re.MULTILINE)


def demo_scene() -> Path:
    """The demo's scene file where the engine's data is (an ``EngineError`` when the
    installation lacks it)."""
    scene = data_dir("scenes") / SCENE_NAME
    if not scene.is_file():
        raise EngineError(f"{scene}: the demo's scene is missing; reinstall vkengine")
    return scene


try:
    SCENE = demo_scene()
except EngineError:   # a broken installation: ``main`` says so in one line
    SCENE = Path(__file__).resolve().parents[1] / "scenes" / SCENE_NAME


def _model_commands(scene: Path) -> list[tuple[str, str]]:
    """(model path relative to the scene's folder, generator arguments) per model."""
    return _MODEL_LINE.findall(scene.read_text(encoding="utf-8"))


def _newest_source(scene: Path) -> float:
    import generator

    sources = [scene, *Path(generator.__file__).parent.glob("*.py")]
    return max(p.stat().st_mtime for p in sources)


def stale_models(scene: Path = SCENE) -> list[str]:
    """The models (relative paths) of the scene's header that are missing or older than the
    scene file or the generator's code."""
    newest = _newest_source(scene)
    out = []
    for rel, _command in _model_commands(scene):
        target = scene.parent / rel
        if not (target.exists() and target.stat().st_mtime >= newest):
            out.append(rel)
    return out


def ensure_models(scene: Path = SCENE) -> list[Path]:
    """Generate every model listed in the scene's header comment that is missing or older
    than the scene file or the generator's code (an update of the project remakes them)."""
    from generator.cli import main as generator_main

    made = []
    stale = set(stale_models(scene))
    for rel, command in _model_commands(scene):
        if rel not in stale:
            continue
        target = scene.parent / rel
        target.parent.mkdir(parents=True, exist_ok=True)
        argv = command.split()
        # Paths in the commands are relative to the scene's folder.
        argv = [str(scene.parent / a) if "/" in a else a for a in argv]
        if generator_main(argv) != 0:
            raise EngineError(f"{scene}: could not generate {rel} ({command})")
        made.append(target)
    return made


def cache_dir() -> Path:
    """``$XDG_CACHE_HOME/vkengine/demo`` (an absolute XDG_CACHE_HOME only, as the XDG
    specification says), else ``~/.cache/vkengine/demo``."""
    base = os.environ.get("XDG_CACHE_HOME", "")
    root = Path(base) if base and os.path.isabs(base) else Path.home() / ".cache"
    return root / "vkengine" / "demo"


def _writable(folder: Path) -> bool:
    """Whether files can be made in ``folder`` (or in the nearest folder above it that
    exists, where it is missing): tried, since permissions are not the whole story (a
    read-only mount, a package folder owned by root)."""
    while not folder.exists() and folder.parent != folder:
        folder = folder.parent
    try:
        with tempfile.TemporaryFile(dir=folder, prefix=".vkengine-demo-"):
            return True
    except OSError:
        return False


def _same_file(a: Path, b: Path) -> bool:
    try:
        sa, sb = a.stat(), b.stat()
    except OSError:
        return False
    return sa.st_size == sb.st_size and int(sa.st_mtime) == int(sb.st_mtime)


def copy_to_cache(scene: Path, cache: Path) -> Path:
    """Copy the scene and every file of its folder it may read (textures, the generator's
    inputs such as models/teapot.patch; not the models it lists, nor scripts) into
    ``cache``, keeping their paths relative to the scene, so that its relative texture and
    model names hold. Files already there and unchanged are kept. Returns the copy."""
    from generator import atomic_writer

    source = scene.parent
    generated = {source / rel for rel, _ in _model_commands(scene)}
    try:
        cache.mkdir(parents=True, exist_ok=True)
        for path in sorted(source.rglob("*")):
            if (not path.is_file() or path in generated or path.suffix == ".py"
                    or "__pycache__" in path.parts):
                continue
            target = cache / path.relative_to(source)
            if _same_file(path, target):
                continue
            target.parent.mkdir(parents=True, exist_ok=True)
            with open(path, "rb") as src, atomic_writer(target) as fh:   # never truncated
                shutil.copyfileobj(src, fh)
            shutil.copystat(path, target)   # the time stamp too: ensure_models compares them
    except OSError as exc:
        where = exc.filename or cache
        raise EngineError(f"cannot copy the demo into its cache folder {cache}: {where}: "
                          f"{exc.strerror or exc}") from None
    return cache / scene.name


def prepare(scene: Path) -> tuple[Path, list[Path]]:
    """The scene file to draw and the models made for it: ``scene`` itself when its models
    are up to date or can be made beside it in a checkout, else its copy in ``cache_dir()``.
    An installed engine never writes into its own package (pip would not know the files),
    even where it could."""
    packaged = is_packaged(scene)
    if not packaged and not stale_models(scene):
        return scene, []
    if not packaged and _writable(scene.parent / "models"):
        return scene, ensure_models(scene)
    cache = cache_dir()
    if not packaged:
        print(f"vkengine demo: {scene.parent} cannot be written: making the models in {cache}")
    copy = copy_to_cache(scene, cache)
    return copy, ensure_models(copy)


def build_parser() -> argparse.ArgumentParser:
    from .common import (
        IMAGE_EXTENSIONS,
        Parser,
        frame_count,
        frame_rate,
        nonneg_float,
        window_size,
    )

    p = Parser(prog="vkengine demo", description="The solar-system demo: a window when "
                "there is a display, else rendered offscreen to out/solar_system.png in the "
                "current folder. Its models are generated on first use (into "
                "~/.cache/vkengine/demo when the engine's scenes folder is read-only).")
    p.add_argument("-o", "--output", metavar="OUT", help="offscreen: the file to write, an "
                   f"image ({IMAGE_EXTENSIONS}) or .mp4 (through ffmpeg); its folder must "
                   "exist (default: out/solar_system.png, out/ made in the current folder)")
    p.add_argument("--frames", type=frame_count, metavar="N",
                   help="offscreen: N frames as OUT_0000.EXT ... (and an mp4 of them when "
                   "ffmpeg is installed), one animated .gif or one .mp4; in the window: draw "
                   "N frames and exit, printing timings")
    p.add_argument("--fps", type=frame_rate, default=30.0, metavar="F",
                   help="scene frames per second of --frames (default 30)")
    p.add_argument("--time", type=nonneg_float, metavar="T",
                   help=f"scene time in seconds of the (first) frame (default {DEFAULT_TIME:g} "
                   "offscreen, 0 in the window)")
    p.add_argument("--size", type=window_size, metavar="WxH",
                   help="image or window size (default 1920x1080 offscreen, the scene's "
                   "window otherwise)")
    mode = p.add_mutually_exclusive_group()
    mode.add_argument("--window", action="store_true", help="force the window (needs a "
                      "display)")
    mode.add_argument("--offscreen", action="store_true",
                      help="render to --output even with a display")
    return p


def main(argv: list[str] | None = None) -> int:
    from .common import check_frame_rate, guarded

    args = build_parser().parse_args(sys.argv[1:] if argv is None else argv)

    def body() -> int:
        has_display = bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))
        window = args.window or (has_display and not args.offscreen)
        out = None if window else _output(args.output)   # refused before any work
        if out is not None:   # the render command's frame-rate check, before any work
            check_frame_rate(args.fps, out)
        scene, made = prepare(demo_scene())
        if made:
            names = ", ".join(p.name for p in made)
            print(f"vkengine demo: generated {len(made)} model(s): {names}")
        if out is None:
            return _window(scene, args)
        return _offscreen(scene, out, args)

    return guarded("vkengine demo", body, vulkan="rendering the demo's scene")


def _output(given: str | None) -> Path:
    """The offscreen output, checked before anything is made: the user's must be in a
    folder that exists; the default's ``out/`` is made in the current folder."""
    from ..io import check_output, check_output_file

    if given is None:
        out = DEFAULT_OUTPUT
        try:
            out.parent.mkdir(exist_ok=True)
        except OSError as exc:
            raise EngineError(f"cannot create {out.parent} in the current folder "
                              f"({exc.strerror or exc}); give --output OUT") from None
    else:
        out = check_output_file(given, "--output")
    check_output(out)   # a format the engine writes (and ffmpeg for .mp4)
    return out



def _window(scene: Path, args: argparse.Namespace) -> int:
    from .cli import main as engine_main

    argv = [str(scene), "--fps", f"{args.fps!r}"]
    if args.time is not None:
        argv += ["--time", repr(args.time)]
    if args.size is not None:
        argv += ["--size", f"{args.size[0]}x{args.size[1]}"]
    if args.frames is not None:
        argv += ["--frames", str(args.frames)]
    print(f"vkengine demo: opening {scene.name} in a window (orbit camera around the Sun)")
    return engine_main(argv, offscreen_hint="use 'vkengine demo --offscreen' to render "
                       "the demo to out/solar_system.png instead")


def _offscreen(scene_path: Path, out: Path, args: argparse.Namespace) -> int:
    from ..api import Renderer
    from ..io import check_output, write_image
    from ..provenance import look_of_renderer
    from ..rendering.renderer import RenderOptions
    from .cli import write_sequence
    from .common import validation_exit

    t = DEFAULT_TIME if args.time is None else args.time
    w, h = args.size or (1920, 1080)
    kind = check_output(out)
    t0 = time.perf_counter()
    with Renderer() as r:
        scene = r.load(scene_path)
        from ..io import check_not_input

        check_not_input(out, [scene_path, *scene.file_lines], "--output")
        with r.target(scene, (w, h), RenderOptions()) as off:
            if not args.frames and kind == "image":
                paths = [write_image(out, off.draw(t, read=True), look_of_renderer(
                    scene.path, t, (w, h), RenderOptions(), off.renderer.samples).text())]
            else:
                paths = write_sequence(off, out, args.frames or 1, args.fps, t,
                                       "vkengine demo")
        device = r.device_name
    if len(paths) == 1 and not args.frames:
        print(f"vkengine demo: rendered {scene.name} offscreen at {w}x{h}, t = {t:g} s, on "
              f"{device} in {time.perf_counter() - t0:.1f} s")
    print(f"vkengine demo: wrote {paths[0]}" + (f" .. {paths[-1]}" if len(paths) > 1 else ""))
    if kind == "image" and len(paths) > 1:
        _encode_video(out, args.fps)
    return validation_exit(0)


def _encode_video(out: Path, fps: float) -> None:
    """An mp4 of the sequence when ffmpeg is installed (it is optional)."""
    ffmpeg = shutil.which("ffmpeg")
    if ffmpeg is None:
        print("vkengine demo: (install ffmpeg to get a video of the sequence too)")
        return
    video = out.with_suffix(".mp4")
    cmd = [ffmpeg, "-y", "-loglevel", "error", "-framerate", f"{fps:g}", "-i",
           str(out.with_name(f"{out.stem}_%04d{out.suffix}")), "-pix_fmt", "yuv420p",
           "-vf", "pad=ceil(iw/2)*2:ceil(ih/2)*2", str(video)]
    if subprocess.run(cmd).returncode == 0:
        print(f"vkengine demo: wrote {video}")


if __name__ == "__main__":
    sys.exit(main())
