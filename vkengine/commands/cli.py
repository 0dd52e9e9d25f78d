"""``vkengine SCENE.xml``: a window when there is a display, or ``--output OUT.png``;
``vkengine COMMAND ...`` runs one of ``SUBCOMMANDS`` (``vkengine --help`` lists them).

Output paths follow one rule in every command (and in the generator):

* An output FILE (``vkengine -o``, ``vkengine demo --output``, ``vkengine compare --out``,
  the generator's OUT) must be in a folder that exists: no folder is made for it. A missing
  one is refused before anything is rendered, in one line naming the folder, with the
  command's error status (1; ``compare``, whose 1 means a failed comparison, 2).
* An output FOLDER (``vkengine batch --out DIR``, the window's ``--screenshots DIR``) is made
  when missing, as ``mkdir`` without ``-p`` makes it: its parent must exist, else one line
  naming the parent (``batch``: exit 2, before any render; the window: exit 1, before it
  opens). The only folder made for a file is the demo's default ``out/``.
"""

from __future__ import annotations

import argparse
import os
import sys
import time as _time
from pathlib import Path
from typing import TYPE_CHECKING

from ..errors import EngineError, SceneError, is_vulkan_error, printable
from ..keys import KEYS
from ..log import cli_output
from ..modes import POLYGON_MODES, PRESENT_MODES, SHADINGS, choice
from .common import (
    IMAGE_EXTENSIONS,
    Parser,
    frame_count,
    frame_rate,
    nonneg_float,
    positive_int,
    validation_exit,
    window_size,
)

if TYPE_CHECKING:
    from ..rendering.offscreen import OffscreenRenderer
    from ..rendering.renderer import RenderOptions
    from ..scene import Scene

# Subcommands: ``vkengine NAME ...`` runs ``main(argv)`` of the module named here (each
# module owns its own parser and --help); anything else is a scene file for the renderer.
SUBCOMMANDS = {
    "check": "vkengine.commands.check",
    "models": "vkengine.commands.models",
    "compare": "vkengine.commands.compare",
    "batch": "vkengine.commands.batch",
    "demo": "vkengine.commands.demo",
    "examples": "vkengine.commands.examples",
}

# One line each for ``vkengine --help`` (written here: printing the help imports none of
# the modules, whose imports take numpy, Pillow or the scene loader).
SUBCOMMAND_HELP = {
    "check": "list every error and warning of scene files (file:line:col), no rendering",
    "models": "make the models a scene names that are missing or stale (the generator)",
    "compare": "compare a scene's render or an image with a reference image (MAE, IoU)",
    "batch": "render many scenes and time samples into a folder, with a summary table",
    "demo": "the solar-system demo: a window, or out/solar_system.png offscreen",
    "examples": "copy the example scenes into a folder, to render or edit them",
}

def _epilog() -> str:
    width = max(map(len, SUBCOMMANDS))
    commands = "\n".join(f"  {name:<{width}}  {SUBCOMMAND_HELP[name]}" for name in SUBCOMMANDS)
    return f"""\
commands (each has its own --help, e.g. 'vkengine check --help'):
{commands}

output formats (-o OUT.EXT, by the extension):
  images {IMAGE_EXTENSIONS} (with --frames N: OUT_0000.EXT ...,
  or one animated .gif), .mp4 a video through ffmpeg (when it is installed)
output folders: the folder of -o OUT must exist (none is made); a --screenshots DIR
  that is missing is made, but its parent must exist

{KEYS}"""


def version() -> str:
    """The installed distribution's version (its metadata), or "unknown" for a copy that
    was never installed."""
    from importlib.metadata import PackageNotFoundError
    from importlib.metadata import version as installed

    try:
        return installed("vkengine")
    except PackageNotFoundError:
        return "unknown (not installed)"


class _Version(argparse.Action):
    """``--version``: the version read only when asked (``--help`` stays fast)."""

    def __call__(self, parser: argparse.ArgumentParser, namespace: argparse.Namespace,
                 values: object, option_string: str | None = None) -> None:
        print(f"vkengine {version()} (Python {sys.version.split()[0]})")
        parser.exit()


def build_parser() -> argparse.ArgumentParser:
    p = Parser(
        prog="vkengine", usage="vkengine [options] SCENE.xml\n       vkengine COMMAND [...]",
        description="Draw a course XML scene with Vulkan: in a window, or offscreen to an "
        "image\nor video file with --output; or run one of the commands listed below.",
        epilog=_epilog(), formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("scene", nargs="?", metavar="SCENE.xml", help="the scene's XML file")
    p.add_argument("-o", "--output", metavar="OUT", help="render offscreen to this file: "
                   f"an image ({IMAGE_EXTENSIONS}) or .mp4 (through ffmpeg), by its "
                   "extension; its folder must exist")
    p.add_argument("--time", type=nonneg_float, default=0.0, metavar="T",
                   help="scene time in seconds: of the --output image, or where the "
                   "window's clock starts (default 0)")
    p.add_argument("--size", type=window_size, metavar="WxH", help="image or window size "
                   "(default: the scene's window)")
    p.add_argument("--axes", action="store_true", help="draw the X, Y, Z axes (red, green, "
                   "blue)")
    p.add_argument("--paths", action="store_true", help="draw the Catmull-Rom paths")
    p.add_argument("--normals", action="store_true", help="draw vertex normals")
    p.add_argument("--polygon", choices=POLYGON_MODES,
                   help="polygon mode (default: fill for lit scenes and unlit ones with "
                   "textures or colours, line for the others)")
    p.add_argument("--shading", choices=SHADINGS, default="phong",
                   help="per-fragment (phong, default) or per-vertex (gouraud) lighting")
    p.add_argument("--lod", choices=("on", "off"), default="on",
                   help="level of detail: far or small objects drawn from simplified "
                   "meshes, within a screen error budget (default on; off: full meshes)")
    p.add_argument("--msaa", type=positive_int, metavar="N",
                   help="multisample count: the nearest the device supports, with a notice "
                   "when it differs (lavapipe: 1 or 4; default 4 on a GPU, 1 = off on "
                   "lavapipe, where MSAA costs 3-8x the frame time)")
    p.add_argument("--stats", action="store_true", help="print GPU resource and draw counts")
    p.add_argument("--frames", type=frame_count, metavar="N",
                   help="draw N frames and exit, printing timings; with --output, an image "
                   "sequence OUT_0000.EXT ..., an animated .gif or an .mp4")
    p.add_argument("--fps", type=frame_rate, default=30.0, metavar="F",
                   help="scene frames per second for --output with --frames, and the "
                   "step of the window's [ and ] keys (default 30)")
    p.add_argument("--screenshots", metavar="DIR", default=".",
                   help="folder for the window's S screenshots (default: the current one; "
                   "made if missing, but its parent must exist)")
    p.add_argument("--present", choices=PRESENT_MODES, default="fifo",
                   help="window present mode (default fifo; with X shared memory, see "
                   "VKENGINE_PRESENT in docs/usage.md, each frame is shown at once)")
    p.add_argument("--device", metavar="NAME", help="Vulkan device: its index in "
                   "--list-devices or part of its name (also VKENGINE_DEVICE); default "
                   "the first discrete GPU, else integrated, virtual, CPU (lavapipe)")
    p.add_argument("--version", action=_Version, nargs=0,
                   help="print the installed version of vkengine and exit")
    p.add_argument("--list-devices", action="store_true",
                   help="list Vulkan devices, best first (type, Vulkan version, driver, "
                   "device-local memory), the one that would be used and why, and exit")
    return p


def main(argv: list[str] | None = None, *, offscreen_hint: str | None = None) -> int:
    """``vkengine ARGV``'s exit status. ``offscreen_hint``: what a user without a display is
    told to run instead (``vkengine demo`` names its own ``--offscreen``)."""
    _printable_streams()
    try:
        with cli_output(printable):   # the library's warnings as "vkengine: warning: ..."
            return _main(argv, offscreen_hint)
    except BrokenPipeError as exc:
        if exc.filename is not None:
            raise
        return 0   # stdout's reader went away (`vkengine s.xml --frames 99 | head -1`)
    finally:
        try:
            sys.stdout.flush()
        except BrokenPipeError:
            # Only then: importing the generator package costs --help 25 ms.
            from generator.errors import flush_stdout

            flush_stdout()   # stdout to /dev/null, so Python's exit flush stays quiet


def _printable_streams() -> None:
    """A name that is not UTF-8 (Python carries its bytes as surrogate escapes) never ends
    a command with UnicodeEncodeError when printed: a stream that would refuse it
    (``errors="strict"``, e.g. PYTHONIOENCODING=utf-8) shows it backslash-escaped."""
    for stream in (sys.stdout, sys.stderr):
        if getattr(stream, "errors", None) == "strict" and hasattr(stream, "reconfigure"):
            stream.reconfigure(errors="backslashreplace")


def _main(argv: list[str] | None, offscreen_hint: str | None = None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    if argv and argv[0] in SUBCOMMANDS and not Path(argv[0]).is_file():
        import importlib

        try:
            module = importlib.import_module(SUBCOMMANDS[argv[0]])
        except ModuleNotFoundError as exc:
            if exc.name != SUBCOMMANDS[argv[0]]:
                raise
            print(f"vkengine: error: the command '{argv[0]}' is missing from this "
                  "installation of vkengine (reinstall it)", file=sys.stderr)
            return 2
        return module.main(argv[1:])
    misspelt = _misspelt_command(argv[0], argv[1:]) if argv else None
    if misspelt is not None:
        from generator.errors import quote  # numpy with it: only for the message

        print(f"vkengine: error: unknown command {quote(argv[0])}: {misspelt} "
              "(see 'vkengine --help')", file=sys.stderr)
        return 2
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        code = _run(parser, args, offscreen_hint)
    except SceneError as exc:
        print(printable(f"vkengine: {exc}"), file=sys.stderr)
        if not _models_hint(args.scene, str(exc)):
            _more_problems_hint(args.scene)
        code = 1
    except EngineError as exc:
        print(printable(f"vkengine: {exc}"), file=sys.stderr)
        code = 1
    except KeyboardInterrupt:
        code = 130
    except Exception as exc:
        # The Vulkan binding raises one class per VkResult (out of memory, device lost...):
        # the user gets its name and the request, not a traceback.
        if not is_vulkan_error(exc):
            raise
        print(f"vkengine: Vulkan error {type(exc).__name__} "
              f"({args.scene}, {args.size or 'scene size'})", file=sys.stderr)
        code = 1
    return validation_exit(code)


#: Words a newcomer puts before the scene (``vkengine render scene.xml -o x.png``): the
#: renderer takes the scene with no command word.
_DRAW_WORDS = frozenset({"render", "draw", "view", "show", "open", "run", "play", "display"})


def _misspelt_command(first: str, rest: list[str] | None = None) -> str | None:
    """"did you mean 'check'?" when ``first`` is close to a command's name and is no scene:
    not an existing file or folder and not a name ending in .xml; "did you mean 'vkengine
    scene.xml -o x.png'?" for a word such as ``render`` before a scene (None otherwise)."""
    import difflib

    if first.startswith("-") or first.lower().endswith(".xml") or os.path.exists(first):
        return None
    rest = rest or []
    scene_follows = any(a.lower().endswith(".xml") or os.path.isfile(a) for a in rest)
    if first.lower() in _DRAW_WORDS and scene_follows:
        import shlex

        return (f"did you mean 'vkengine {shlex.join(rest)}'? (a scene is drawn with no "
                "command word before it)")
    close = difflib.get_close_matches(first, list(SUBCOMMANDS), n=1, cutoff=0.6)
    if close:
        return f"did you mean {close[0]!r}?"
    if scene_follows:   # argparse would say "unrecognized arguments: scene.xml"
        return (f"it is no command (the commands: {', '.join(SUBCOMMANDS)}) and no file; "
                "a scene is drawn with 'vkengine SCENE.xml'")
    return None


def _models_hint(scene: str | None, error: str) -> bool:
    """After "model file not found": one line saying that ``vkengine models`` makes the
    scene's missing models, when its comments say how (``<!-- generator ... -->``), and
    whether it did."""
    if not scene or "model file not found" not in error or not os.path.isfile(scene):
        return False
    from .models_infer import scene_comments

    try:
        recipes = scene_comments(Path(scene))
    except (OSError, ValueError, EngineError):
        return False
    missing = [p for p in recipes if not p.exists()]
    if not missing:
        return False
    import shlex

    print(f"vkengine: (the scene's comments say how to make {len(missing)} missing "
          f"model{'s' if len(missing) > 1 else ''}: run 'vkengine models "
          f"{shlex.quote(scene)}' to make {'them' if len(missing) > 1 else 'it'})",
          file=sys.stderr)
    return True


def _more_problems_hint(scene: str | None) -> None:
    """After the first error of a scene that cannot be rendered: one line saying that
    ``vkengine check`` lists the rest, when the scene has more problems than that one
    (the loader stops at the first error and its warnings die with it)."""
    if not scene or not os.path.isfile(scene):
        return
    from ..scene.loader import check_scene

    try:
        diag = check_scene(scene, open_files=False)
    except (EngineError, OSError):
        return
    more = diag.errors + diag.warnings - (1 if diag.errors else 0)
    if more > 0:
        import shlex

        print(f"vkengine: (the scene has {more} more problem{'s' if more > 1 else ''}: run "
              f"'vkengine check {shlex.quote(scene)}' to list every problem in the scene)",
              file=sys.stderr)


def _run(parser: argparse.ArgumentParser, args: argparse.Namespace,
         offscreen_hint: str | None = None) -> int:
    if args.list_devices:
        return _list_devices(args.device)
    if not args.scene:
        parser.error("the scene's XML file is required")
    from ..io import check_output_file, check_output_folder
    from ..rendering.renderer import RenderOptions
    from ..scene import load_scene

    if args.output:
        check_output_file(args.output, "--output")
    else:
        check_output_folder(args.screenshots, "--screenshots")
    t0 = _time.perf_counter()
    scene = load_scene(args.scene)
    if args.output:
        from ..io import check_not_input

        check_not_input(args.output, [args.scene, *scene.file_lines], "--output")
    scene.log_warnings()   # printed by the handler main() installs
    # The modes argparse checked against the same tuples, as their Literal types.
    polygon = (None if args.polygon is None
               else choice(args.polygon, POLYGON_MODES, f"--polygon {args.polygon}"))
    opts = RenderOptions(shading=choice(args.shading, SHADINGS, f"--shading {args.shading}"),
                         axes=args.axes, paths=args.paths, normals=args.normals,
                         polygon=polygon, samples=args.msaa, lod=args.lod == "on")
    if args.output:
        return _offscreen(scene, args, opts, t0)
    hint = offscreen_hint or (f"render to a file with --output OUT.png, e.g. 'vkengine "
                              f"{args.scene} --output out.png'")
    if not os.environ.get("DISPLAY") and not os.environ.get("WAYLAND_DISPLAY"):
        print(f"vkengine: no display available (DISPLAY is not set); {hint}",
              file=sys.stderr)
        return 2
    if args.size:
        # The offscreen path checks in OffscreenRenderer; a window needs its size first.
        from ..gpu.device import check_size_before_opening

        width, height = args.size   # window_size's (width, height)
        check_size_before_opening(width, height, "window size", args.device)
    from ..window import WindowOptions, run_window

    settings = WindowOptions(
        size=args.size, present=choice(args.present, PRESENT_MODES, f"--present {args.present}"),
        device=args.device, frames=args.frames,
        stats=args.stats, time=args.time, fps=args.fps, screenshots=args.screenshots,
        overlay_seconds=0.0 if args.frames else 4.0)
    if offscreen_hint:
        settings.offscreen_hint = offscreen_hint
    return run_window(scene, opts, settings)


def _list_devices(device: str | None = None) -> int:
    """One line per device, best first (the order a default choice takes; the number is
    the loader's index, what --device takes), then the one chosen and why, then the
    driver."""
    from ..gpu import driver
    from ..gpu.device import device_order, explain_choice, list_devices
    from ..gpu.instance import create_instance
    from ..gpu.vk import ffi, vk

    named_by = "--device" if device else "VKENGINE_DEVICE"
    wanted = device or os.environ.get("VKENGINE_DEVICE") or None
    instance, _keep = create_instance(False, [])
    try:
        devices = list_devices(instance)
        for d in device_order(devices):
            gib = d.local_memory / 2**30
            print(f"{d.index}: {d.name} ({d.kind_name}): {driver.describe(vk, ffi, d.handle)}"
                  f", device-local heap {gib:.1f} GiB")
        if devices:
            chosen, why = explain_choice(devices, wanted, named_by)
            print(f"chosen: {chosen.index}: {chosen.name}: {why}")
        else:
            print("chosen: none (no Vulkan device found)")
    finally:
        vk.vkDestroyInstance(instance, None)
    print(f"driver: {driver.select().line()}")
    return 0


def _offscreen(scene: Scene, args: argparse.Namespace, opts: RenderOptions, t0: float
               ) -> int:
    from ..api import Renderer
    from ..io import check_image_size, check_output, write_image
    from ..provenance import look_of_renderer
    from .common import check_frame_rate

    kind = check_output(args.output)   # an unwritable format fails before any rendering
    check_frame_rate(args.fps, args.output)
    check_image_size(args.output, *(args.size or (scene.width, scene.height)))
    with Renderer(args.device) as r, r.target(scene, args.size, opts) as off:
        frames = args.frames or 1
        if frames > 1 or kind != "image":
            paths = write_sequence(off, args.output, frames, args.fps, args.time)
            what = (f"{frames} frames at {args.fps:g} frames/s from t={args.time:g} s"
                    if frames > 1 else f"1 frame, t={args.time:g} s")
            shown = f"{paths[0]} .. {paths[-1]}" if len(paths) > 1 else f"{paths[0]}"
            print(f"vkengine: wrote {shown} ({off.width}x{off.height}, {what}, "
                  f"{_time.perf_counter() - t0:.1f} s, {r.device_name})")
        else:
            out = write_image(args.output, off.draw(args.time, read=True),
                              look_of_renderer(scene.path, args.time,
                                               (off.width, off.height), opts,
                                               off.renderer.samples).text())
            print(f"vkengine: wrote {out} ({off.width}x{off.height}, t={args.time:g} s, "
                  f"{(_time.perf_counter() - t0) * 1000:.0f} ms, {r.device_name})")
        if args.stats:
            for line in off.renderer.stats().lines():
                print(f"  {line}")
    return 0


def write_sequence(off: OffscreenRenderer, output: str | Path, frames: int, fps: float,
                   start: float = 0.0, prog: str = "vkengine") -> list[Path]:
    """Render ``frames`` frames at ``fps`` scene frames/s from time ``start``.

    By ``output``'s extension: ``.gif`` an animated GIF, ``.mp4`` a video through ffmpeg
    (one file each), else still images OUT_0000.EXT, OUT_0001.EXT ... next to ``output``,
    as one set (``sequence.write_frames``: an earlier run's frames never mixed in).
    Returns the paths written.
    """
    from ..io import check_output, write_gif, write_video
    from ..provenance import look_of_renderer
    from .common import progress

    base = Path(output)
    kind = check_output(base)
    pixels = (off.draw(start + k / fps, read=True) for k in range(frames))
    if kind == "gif":
        return [write_gif(base, progress(pixels, frames, base.name), fps)[0]]
    if kind == "video":
        return [write_video(base, progress(pixels, frames, base.name), fps)[0]]
    from .sequence import write_frames

    def look(k: int) -> dict[str, str]:   # each frame says how it was made, at its time
        return look_of_renderer(off.renderer.scene.path, start + k / fps,
                                (off.width, off.height), off.renderer.options,
                                off.renderer.samples).text()

    return write_frames(base, progress(pixels, frames, base.name), prog, text=look)
