"""Windowed frame rate on the phase-4 reference scenes and empty windows, under a private Xvfb.

    .venv/bin/python benchmarks/bench_window.py [--frames N] [--present MODE ...]
        [--images N ...] [--path auto|wsi|shm ...] [--driver default|private|system|both]
        [--rounds R] [SCENE ...]

Runs ``vkengine SCENE --frames N --present MODE --msaa 1`` for each scene (a fresh process
each, at the scene's window size, no validation layer) and prints frames/s, mean and p99
frame time and Python CPU ms per frame from the engine's summary line, and "CPU ms": the
CPU time per frame of the engine process (all threads) plus Xvfb's, less that of a 20-frame
run of the same scene and driver (start-up) in the same round; it is steadier than frames/s
when the machine is busy. A scene named
``empty:WxH`` is an empty window of that size: its frame time is the present's own cost;
a name ending in ``.xml`` is that scene file (its models made, e.g. by ``vkengine models``).

``--driver both`` compares the private Mesa that ``make`` fetched (``private``) with the
system's (``system``, via ``VKENGINE_SYSTEM_MESA=1``); ``--images`` sets the swapchain's
image count (``VKENGINE_SWAPCHAIN_IMAGES``); ``--path`` how frames reach the X server
(``VKENGINE_PRESENT``: ``shm`` shared memory, ``wsi`` the Vulkan swapchain, ``auto`` what
the engine picks). Every combination runs once per round, the
rounds one after another, so that a slow phase of this shared machine hits all of them
alike; the figures are medians over the rounds, every run is listed.

    bench_window.py test_4_6 empty:512x512 empty:1900x900 --driver both --rounds 5
    bench_window.py test_4_1 test_4_6 empty:512x512 empty:1900x900 --path shm wsi --rounds 3
    bench_window.py empty:512x512 empty:1900x900 --present fifo mailbox immediate \\
        --images 3 4 --shading phong --rounds 5

Target: test_4_6 at 250 frames/s or more. The C++/GL column is the course's C++ engine on
this machine kind (issue 15: Mesa 22.3's llvmpipe, Xvfb), where it was measured.
"""

from __future__ import annotations

import argparse
import itertools
import os
import re
import resource
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
# The checkout itself too: tests/generator/ would otherwise be taken for the generator
# package (a namespace portion wins over an editable install's finder).
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "tests"))

from helpers.xvfb import start_xvfb, stop_xvfb  # noqa: E402

SCENES = ("test_4_1", "test_4_2", "test_4_3", "test_4_4", "test_4_6")
TARGET = ("test_4_6", 250.0)
BASE_FRAMES = 20  # the short run whose CPU time stands for start-up
SUMMARY = re.compile(r"(\d+) frames, ([\d.]+) frames/s, mean ([\d.]+) ms, p99 ([\d.]+) ms, "
                     r"Python CPU ([\d.]+) ms/frame \((.*), (\d+x\d+)\)")
# The C++/GLUT course engine's frames/s (issue 15), by (scene, shading).
CPP = {("test_4_1", "phong"): 1016.0, ("test_4_6", "phong"): 243.0,
       ("test_4_6", "gouraud"): 231.0, ("empty:512x512", ""): 2757.0,
       ("empty:1900x900", ""): 601.0}
# What each --driver name adds to the engine's environment.
DRIVERS = {"default": {}, "private": {}, "system": {"VKENGINE_SYSTEM_MESA": "1"}}
LOADER_VARS = ("VK_DRIVER_FILES", "VK_ICD_FILENAMES", "VK_ADD_DRIVER_FILES")


def empty_scene(width: int, height: int) -> str:
    """The XML of a scene with nothing in it, in a ``width`` x ``height`` window."""
    return (f'<world><window width="{width}" height="{height}"/><camera><position x="0" y="0" '
            'z="5"/><lookAt x="0" y="0" z="0"/></camera><lights><light type="point" posx="0" '
            'posy="1" posz="0"/></lights><group></group></world>')


def driver_env(base: dict[str, str], name: str) -> dict[str, str]:
    """``base`` for a run on driver ``name``: the engine then picks that driver itself.

    ``default`` keeps ``base`` as it is (the user's choice, if any). Otherwise the loader
    variables are dropped (a user's, or the engine's own from choosing the private Mesa
    in this process), so that the child decides afresh.
    """
    if name == "default":
        return dict(base)
    env = {k: v for k, v in base.items() if k not in (*LOADER_VARS, "VKENGINE_SYSTEM_MESA")}
    env.update(DRIVERS[name])
    return env


def driver_line(env: dict[str, str]) -> str:
    """What ``vkengine --list-devices`` says about the driver under ``env``."""
    out = subprocess.run([sys.executable, "-m", "vkengine", "--list-devices"], env=env,
                         capture_output=True, text=True, timeout=60)
    first = out.stdout.splitlines()[:1]
    return first[0].split(": ", 2)[-1] if first else f"unknown ({out.stderr.strip()})"


def check_private() -> None:
    """Exit with one line unless ``make`` fetched a private Mesa for this interpreter."""
    from vkengine.gpu import driver

    if not (driver.MESA_DIR / driver.MANIFEST).is_file():
        raise SystemExit(f"bench_window: no private Mesa in {driver.MESA_DIR} to compare "
                         "(run 'make test' on Debian 12 first)")


def scene_file(name: str, tmp: Path) -> Path:
    """The XML to run for ``name``: a prepared phase-4 reference scene, an empty window,
    or a scene file of its own (``path/to/scene.xml``, its models already made)."""
    if name.endswith(".xml"):
        if not Path(name).is_file():
            raise SystemExit(f"bench_window: {name}: no such scene file")
        return Path(name).resolve()
    if name.startswith("empty:"):
        m = re.fullmatch(r"empty:(\d+)x(\d+)", name)
        if m is None:
            raise SystemExit(f"bench_window: {name!r}: write an empty window as empty:WxH")
        path = tmp / f"empty_{m[1]}x{m[2]}.xml"
        path.write_text(empty_scene(int(m[1]), int(m[2])))
        return path
    from conftest import REFERENCE
    from helpers.reference import prepare_scene

    return prepare_scene(REFERENCE / "phase4" / f"{name}.xml", tmp / name)


def window_size(xml: Path) -> str:
    """``WxH`` of the scene's <window>."""
    from vkengine.scene import load_scene

    scene = load_scene(xml)
    return f"{scene.width}x{scene.height}"


def cpu_seconds(pid: int) -> float:
    """User + system CPU time of process ``pid``, all its threads, from /proc."""
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def children_cpu() -> float:
    """User + system CPU time of this process's finished children."""
    use = resource.getrusage(resource.RUSAGE_CHILDREN)
    return use.ru_utime + use.ru_stime


def run_once(xml: Path, args: argparse.Namespace, shading: str, present: str,
             env: dict[str, str], xvfb_pid: int, frames: int) -> tuple[re.Match, float]:
    """The engine's summary line, and the CPU seconds of the engine (all threads) and Xvfb
    together over the whole run."""
    cmd = [sys.executable, "-m", "vkengine", str(xml), "--frames", str(frames),
           "--present", present, "--msaa", args.msaa]
    if shading:
        cmd += ["--shading", shading]
    # Exactly the scene's size: the engine would shrink a window the screen barely holds.
    cmd += ["--size", window_size(xml)]
    cpu0 = children_cpu() + cpu_seconds(xvfb_pid)
    done = subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=600)
    cpu = children_cpu() + cpu_seconds(xvfb_pid) - cpu0
    m = SUMMARY.search(done.stdout)
    if done.returncode != 0 or m is None:
        raise SystemExit(f"bench_window: {xml.name} failed (exit {done.returncode})\n"
                         f"{done.stdout}{done.stderr}")
    return m, cpu


def parse_args() -> argparse.Namespace:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=1000)
    ap.add_argument("--present", nargs="+", default=["immediate"],
                    choices=("immediate", "mailbox", "fifo"))
    ap.add_argument("--images", nargs="+", type=int, default=[0],
                    help="swapchain image counts to try (0: the engine's default)")
    ap.add_argument("--path", nargs="+", default=["auto"], choices=("auto", "wsi", "shm"),
                    help="how frames reach the X server (VKENGINE_PRESENT)")
    ap.add_argument("--msaa", default="1")
    ap.add_argument("--shading", nargs="+", default=["phong", "gouraud"],
                    help="phong is the engine's default; gouraud is per-vertex lighting, "
                    "what the fixed-function OpenGL engines compared with do")
    ap.add_argument("--driver", default="default", choices=(*DRIVERS, "both"))
    ap.add_argument("--rounds", type=int, default=1)
    ap.add_argument("scenes", nargs="*", default=list(SCENES))
    args = ap.parse_args()
    if args.frames <= 2 * BASE_FRAMES:
        ap.error(f"--frames must be over {2 * BASE_FRAMES}")
    return args


Runs = dict[tuple, list[tuple[re.Match, float]]]


def measure(args: argparse.Namespace, drivers: list[str]) -> tuple[Runs, str, dict[str, str]]:
    """Every combination once per round under a private Xvfb: the runs, the display and
    each driver's line."""
    xvfb, display = start_xvfb("2048x1536x24")
    base = {k: v for k, v in os.environ.items() if k not in ("WAYLAND_DISPLAY",
                                                             "VKENGINE_VALIDATION")}
    base["DISPLAY"] = display
    runs: Runs = {}
    try:
        with tempfile.TemporaryDirectory(prefix="bench_window_") as tmp:
            files = {name: scene_file(name, Path(tmp)) for name in args.scenes}
            combos = []
            for name in args.scenes:
                # An empty window has no lighting to choose.
                shadings = [""] if name.startswith("empty:") else args.shading
                combos += itertools.product([name], shadings, args.present, args.images,
                                            drivers, args.path)
            lines = {d: driver_line(driver_env(base, d)) for d in drivers}
            for _ in range(max(args.rounds, 1)):
                # The CPU of start-up and a few frames, once per scene and driver in each
                # round: taken off each run's CPU, the rest is the frames' own.
                start = {}
                for name, shading, _p, _i, drv, path in combos:
                    if (name, shading, drv, path) not in start:
                        env = {**driver_env(base, drv), "VKENGINE_PRESENT": path}
                        start[name, shading, drv, path] = run_once(
                            files[name], args, shading, "immediate", env, xvfb.pid,
                            BASE_FRAMES)[1]
                for combo in combos:
                    name, shading, present, images, drv, path = combo
                    env = driver_env(base, drv)
                    env["VKENGINE_PRESENT"] = path
                    if images:
                        env["VKENGINE_SWAPCHAIN_IMAGES"] = str(images)
                    m, cpu = run_once(files[name], args, shading, present, env, xvfb.pid,
                                      args.frames)
                    per_frame = (cpu - start[name, shading, drv, path]) * 1000.0 / (
                        args.frames - BASE_FRAMES)
                    runs.setdefault(combo, []).append((m, per_frame))
    finally:
        stop_xvfb(xvfb)
    return runs, display, lines


def report(args: argparse.Namespace, drivers: list[str], runs: Runs, display: str,
           lines: dict[str, str]) -> None:
    print(f"vkengine windowed: --frames {args.frames} --msaa {args.msaa}, Xvfb {display}, "
          f"{max(args.rounds, 1)} interleaved round(s), medians")
    for d in drivers:
        print(f"  driver {d}: {lines[d]}")
    print(f"{'scene':<22} {'present':>9} {'img':>3} {'driver':>7} {'path':>4} {'size':>9} "
          f"{'frames/s':>9} "
          f"{'ms/frame':>8} {'p99 ms':>7} {'py ms':>6} {'CPU ms':>6} {'C++/GL':>7}  "
          "runs (frames/s)")
    medians: dict[tuple, float] = {}
    for combo, results in runs.items():
        name, shading, present, images, drv, path = combo
        ms = [m for m, _ in results]
        fps = statistics.median(float(m[2]) for m in ms)
        medians[combo] = fps
        p99 = statistics.median(float(m[4]) for m in ms)
        cpu = statistics.median(float(m[5]) for m in ms)
        total = statistics.median(c for _, c in results)
        cpp = CPP.get((name, shading))
        label = f"{Path(name).name if name.endswith('.xml') else name} {shading}".strip()
        print(f"{label:<22} {present:>9} {images or 'def':>3} {drv:>7} {path:>4} {ms[0][7]:>9} "
              f"{fps:9.1f} {1000 / fps:8.3f} {p99:7.2f} {cpu:6.3f} {total:6.2f} "
              f"{f'{cpp:.0f}' if cpp else '':>7}  {' '.join(f'{float(m[2]):.0f}' for m in ms)}")
    if len(drivers) == 2:
        for combo, fps in medians.items():
            if combo[4] == "private":
                other = medians[(*combo[:4], "system", combo[5])]
                label = f"{combo[0]} {combo[1]}".strip()
                print(f"private / system: {label} {combo[2]}: {fps / other:.2f}x")
    for combo, fps in medians.items():
        # The engine's default lighting, on the driver it picks by itself.
        if combo[:2] == (TARGET[0], "phong") and combo[4] in ("default", "private"):
            ok = fps >= TARGET[1]
            print(f"target {TARGET[0]} phong --present {combo[2]} >= {TARGET[1]:.0f} "
                  f"frames/s: {'met' if ok else 'MISSED'} ({fps:.1f})")


def main() -> int:
    args = parse_args()
    drivers = ["private", "system"] if args.driver == "both" else [args.driver]
    if "private" in drivers:
        check_private()
    runs, display, lines = measure(args, drivers)
    report(args, drivers, runs, display, lines)
    return 0


if __name__ == "__main__":
    sys.exit(main())
