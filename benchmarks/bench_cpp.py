"""This engine beside another engine's program, in one private Xvfb, interleaved.

    .venv/bin/python benchmarks/bench_cpp.py --engine PATH [--cwd DIR]
        [--title REGEX] [--seconds S] [--rounds R] [--gouraud]
        [--other-env LABEL:VAR=V,VAR=V] NAME=OURS.xml:THEIRS.xml ...

For a same-machine, same-moment comparison with a course engine built elsewhere (issue
15 compares with hhtomaswt11/CG-24_25's Fase4 engine, built with cmake in a scratch
folder: this project ships none of it). Each round runs, for every scene, the other
engine (``PATH THEIRS.xml`` from ``--cwd``, its frames/s read from its window title with
``--title``, the median of the readings after the first 3 s of ``--seconds``), then
this engine on the system's Mesa (``VKENGINE_SYSTEM_MESA=1``) and on the one ``make``
fetched, at the scene's window size, its frames/s read from its own title bar the same way
(``--measure summary``: from the line that ``--frames`` frames print instead, a rate that
counts the first frames and the pipelines' compilation), default settings (and with
``--gouraud`` once more with per-vertex lighting, the fixed-function look).
``--drivers private`` leaves the system-Mesa runs out; ``--before DIR`` runs this engine
once more per round from another checkout (``git archive OLD | tar -x -C DIR``), for a
same-moment before/after. ``--other-env`` runs the other engine once more per round with
those variables (another OpenGL driver, say: Mesa 25's unpacked into a folder,
``LD_LIBRARY_PATH`` and ``LIBGL_DRIVERS_PATH`` pointing at it). Figures are medians over
the rounds; every run is listed; each round starts one run later than the one before (the
order rotates), after a pause of 1 s between runs. Each engine reads models in its own
format, so each scene is named twice: ``OURS.xml`` with this project's models,
``THEIRS.xml`` (relative to ``--cwd``) with the other's.

    bench_cpp.py --engine ~/cg/Fase4/build/engine --cwd ~/cg/test_files_phase_4 \\
        test_4_6=/tmp/t46/test_4_6.xml:test_4_6.xml --rounds 3 --gouraud
"""

from __future__ import annotations

import argparse
import os
import re
import statistics
import subprocess
import sys
import time
from collections.abc import Callable
from functools import partial
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "tests"))

from bench_frame import parse_env  # noqa: E402
from bench_window import SUMMARY, driver_env, window_size  # noqa: E402
from helpers.xvfb import start_xvfb, stop_xvfb  # noqa: E402

WARM_UP = 3.0   # seconds of the other engine's title readings left out
PAUSE = 1.0     # seconds between two runs
OUR_TITLE = r"- (\d+) frames/s, "   # this engine's title bar (window/title.py)


def title_rate(cmd: list[str], cwd: str | None, env: dict[str, str], pattern: str,
               seconds: float) -> float:
    """The median frames/s that a program's window title shows (group 1 of ``pattern``),
    read twice a second from ``WARM_UP`` s after its start to ``seconds``."""
    proc = subprocess.Popen(cmd, cwd=cwd, env=env, stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL)
    title = re.compile(pattern)
    readings, t0 = [], time.monotonic()
    try:
        while time.monotonic() - t0 < seconds:
            time.sleep(0.5)
            # Every window's title (the program is the server's only client now).
            names = subprocess.run(["xdotool", "search", "--name", ".", "getwindowname",
                                    "%@"], env=env, capture_output=True, text=True,
                                   timeout=30).stdout
            found = title.findall(names)
            if found and time.monotonic() - t0 > WARM_UP:
                readings.append(float(found[-1]))
    finally:
        proc.kill()
        proc.wait()
    if not readings:
        raise SystemExit(f"bench_cpp: no frames/s in the window title of {' '.join(cmd)} "
                         f"(pattern {pattern!r})")
    return statistics.median(readings)


def theirs(args: argparse.Namespace, xml: str, env: dict[str, str]) -> float:
    """The other engine's median frames/s from its window title."""
    return title_rate([args.engine, xml], args.cwd, env, args.title, args.seconds)


def ours(args: argparse.Namespace, xml: str, env: dict[str, str], extra: tuple[str, ...] = (),
         tree: str | None = None) -> float:
    """This engine's frames/s; ``tree``: the checkout (another commit's) to run it from.

    ``--measure title`` (the default) reads its window title as the other engine's is read
    (the same warm-up left out, the same seconds); ``summary`` takes the line ``--frames``
    prints, whose rate counts every frame from the first, pipeline compilation included.
    """
    cmd = [sys.executable, "-m", "vkengine", xml, "--size", window_size(Path(xml)), *extra]
    if args.measure == "title":
        return title_rate(cmd, tree, env, OUR_TITLE, args.seconds)
    done = subprocess.run([*cmd, "--frames", str(args.frames)], env=env, capture_output=True,
                          text=True, timeout=600, cwd=tree)
    m = SUMMARY.search(done.stdout)
    if done.returncode != 0 or m is None:
        raise SystemExit(f"bench_cpp: {xml} failed (exit {done.returncode})\n{done.stderr}")
    return float(m[2])


def round_runs(args: argparse.Namespace, extra: tuple[str, dict[str, str]] | None,
               base: dict[str, str], mine: str, other: str
               ) -> list[tuple[str, Callable[[], float]]]:
    """One round's runs of one scene: (column, what measures it)."""
    todo: list[tuple[str, Callable[[], float]]] = [
        ("other", lambda: theirs(args, other, base))]
    if extra:
        todo.append((f"other {extra[0]}", lambda: theirs(args, other, {**base, **extra[1]})))
    for drv in args.drivers:
        todo.append((drv, partial(ours, args, mine, driver_env(base, drv))))
    if args.before:
        todo.append(("before", lambda: ours(args, mine, driver_env(base, "private"),
                                            (), args.before)))
    if args.gouraud:
        todo.append(("private gouraud", lambda: ours(
            args, mine, driver_env(base, "private"), ("--shading", "gouraud"))))
    return todo


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--engine", required=True, help="the other engine's program")
    ap.add_argument("--cwd", default=".", help="where it runs (its scenes' folder)")
    ap.add_argument("--title", default=r"FPS: ([\d.]+)",
                    help="regex whose group is frames/s in its window title")
    ap.add_argument("--seconds", type=float, default=9.0)
    ap.add_argument("--frames", type=int, default=1500, help="with --measure summary")
    ap.add_argument("--measure", choices=["title", "summary"], default="title",
                    help="this engine's frames/s: from its window title, as the other's "
                         "(default), or from the line --frames prints")
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--gouraud", action="store_true")
    ap.add_argument("--other-env", metavar="LABEL:VAR=V,VAR=V")
    ap.add_argument("--drivers", nargs="+", default=["system", "private"],
                    choices=["system", "private"], help="this engine's runs (default both)")
    ap.add_argument("--before", metavar="DIR",
                    help="also run this engine from the checkout DIR (an earlier commit, "
                         "e.g. from git archive) on the private Mesa: a 'before' column")
    ap.add_argument("scenes", nargs="+", metavar="NAME=OURS.xml:THEIRS.xml")
    args = ap.parse_args()
    pairs = []
    for spec in args.scenes:
        m = re.fullmatch(r"([^=]+)=([^:]+):(.+)", spec)
        if m is None:
            ap.error(f"{spec!r}: write NAME=OURS.xml:THEIRS.xml")
        pairs.append(m.groups())
    extra = parse_env(args.other_env, "bench_cpp: --other-env") if args.other_env else None
    xvfb, display = start_xvfb("2048x1536x24")
    base = {k: v for k, v in os.environ.items() if k not in ("WAYLAND_DISPLAY",
                                                             "VKENGINE_VALIDATION")}
    base["DISPLAY"] = display
    runs: dict[tuple[str, str], list[float]] = {}
    columns = (["other"] + ([f"other {extra[0]}"] if extra else []) + args.drivers
               + (["before"] if args.before else [])
               + (["private gouraud"] if args.gouraud else []))
    try:
        for r in range(args.rounds):
            for name, mine, other in pairs:
                todo = round_runs(args, extra, base, mine, other)
                # Each round starts at another run: whatever a run leaves behind (the X
                # server still busy with the previous window's frames) falls on each alike.
                for col, run in todo[r % len(todo):] + todo[:r % len(todo)]:
                    time.sleep(PAUSE)
                    runs.setdefault((name, col), []).append(run())
    finally:
        stop_xvfb(xvfb)
    print(f"frames/s, medians of {args.rounds} interleaved round(s), Xvfb {display}; "
          f"other: {args.engine}; system / private: this engine on the system's Mesa / "
          "the one make fetched (ratio to other)")
    for name, _, _ in pairs:
        other = statistics.median(runs[name, "other"])
        cells = [f"{name:<14} other {other:8.1f}"]
        for col in columns[1:]:
            v = statistics.median(runs[name, col])
            cells.append(f"{col} {v:8.1f} ({v / other:.2f}x)")
        print("  ".join(cells))
        print("    runs: " + "; ".join(f"{c} " + " ".join(f"{v:.0f}" for v in runs[name, c])
                                       for c in columns))
    return 0


if __name__ == "__main__":
    sys.exit(main())
