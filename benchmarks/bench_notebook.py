"""The notebook view's frame rate, drag-to-frame latency and bytes per frame.

    .venv/bin/python benchmarks/bench_notebook.py [--size 800x500] [--frames N]
        [--no-browser] [--no-kernel] [--browser-scenes N] [--rounds R]
        [--compare REV] [--buffered N] [--quiet-moves] [SCENE ...]

Kernel side, for each scene (default: examples/10_solar_system.xml and, where
../shared/reference is there, the course's test_3_2, test_4_1 and test_4_6): a
``ViewSession`` at ``--size`` turned by one drag step a frame, each frame rendered, read
back and compressed as jupyter_rfb sends it (JPEG at quality 80; the lossless PNG it sends
0.3 s after the last move is listed too), and the same at the reduced size and quality a
view uses while the pointer is down (``widget.MOVING_SCALE``, at the same quality).
Prints frames/s (1 / mean time of drag + render + encode), mean and p95 ms, kB per frame.

Browser side (unless ``--no-browser``): JupyterLab on 127.0.0.1 and headless Chromium
(as tests/notebook/test_notebook_browser.py), one notebook cell showing ``view(SCENE, size)`` of
each of the first ``--browser-scenes`` scenes in turn. The pointer is driven as a mouse
would be, through Chromium's input (DevTools ``Input.dispatchMouseEvent``), and timed in
the page (``performance.now()``) and in the kernel (a recorder wrapped around the view's
canvas): the latency from a single drag step to the next frame shown, the frames shown a
second during a continuous drag at 60 pointer moves a second (and where the time of each
frame went: render and read-back, JPEG, kernel to page, decode, the page's
acknowledgement back to the kernel; the latency from the pointer move a frame shows to
its being shown), the bytes a frame, and the frames shown a second while playing.
``--compare REV`` runs each scene also with the notebook package of git revision ``REV``
(copied into the temporary folder as a package of its own), interleaved with today's,
``--rounds`` times: an A/B on the same server, browser and kernel. Each run prints the
machine's load average beside it. First, once: the CPU the processes spend on pointer
moves over the view with no button held (each a message to the kernel, nothing drawn)
and beside it (no message), and the page alone showing JPEGs with no kernel at all.
``--quiet-moves`` (an experiment) adds each view in a kernel that publishes no busy/idle
status around pointer events.

The machine this runs on is shared: the figures move with its load; run it a few times.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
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

import nbformat  # noqa: E402
from jupyter_rfb._utils import array2compressed  # noqa: E402
from notebook_page import (  # noqa: E402
    INSTRUMENT,
    KERNEL_HOOK,
    PAGE_ALONE,
    VIEW_IMG,
    Page,
    cpu_seconds,
    load,
    pids,
)

from vkengine.notebook.session import ViewSession  # noqa: E402

COURSE = ("phase4/test_4_1", "phase4/test_4_6", "phase3/test_3_2")


def scenes(work: Path) -> list[Path]:
    from vkengine.commands import models
    from vkengine.commands.examples import copy_examples

    copy_examples(work / "examples", ROOT / "examples")
    solar = work / "examples" / "10_solar_system.xml"
    models.run(solar)
    found = [solar]
    ref = ROOT.parent / "shared" / "reference"
    if (ref / "README.md").is_file():
        from helpers.reference import prepare_scene

        for name in COURSE:
            found.append(prepare_scene(ref / f"{name}.xml", work / name.replace("/", "_")))
    return found


def kernel_side(scene: Path, size: tuple[int, int], frames: int, scale: float = 1.0,
                quality: int = 80) -> dict:
    s = ViewSession(scene, size)
    try:
        s.clock.paused = True
        for _ in range(5):
            s.drag("left", 4, 1)
            array2compressed(s.frame(scale), quality)
        times, sizes = [], []
        for _ in range(frames):
            t0 = time.perf_counter()
            s.drag("left", 4, 1)
            _, data = array2compressed(s.frame(scale), quality)
            times.append(time.perf_counter() - t0)
            sizes.append(len(data))
        _, png = array2compressed(s.frame(), 100)
    finally:
        s.close()
    mean = statistics.fmean(times)
    return {"fps": 1 / mean, "mean_ms": mean * 1000,
            "p95_ms": sorted(times)[int(0.95 * len(times))] * 1000,
            "jpeg_kb": statistics.fmean(sizes) / 1000, "png_kb": len(png) / 1000}


# -- the browser side ---------------------------------------------------------------------

def open_view(page: Page, package: str, scene: Path, size: tuple[int, int],
              buffered: int | None = None) -> object:
    page.run_cell(f"try:\n    v.close()\nexcept NameError:\n    pass\n"
                  f"import {package} as vn\nv = hook(vn.view({str(scene)!r}, size={size!r}))"
                  + ("" if buffered is None else f"\nv.canvas.max_buffered_frames = {buffered}")
                  + "\nv")
    img = _wait(lambda: page.js(VIEW_IMG))
    time.sleep(1.5)   # past its lossless frame
    return img


def measure(page: Page, img: object, drag_s: float, play_s: float,
            pids: dict[str, list[int]]) -> dict:
    from selenium.webdriver.common.by import By

    page.js(INSTRUMENT, img)
    r = page.js("const r = arguments[0].getBoundingClientRect();"
                "return [r.left + r.width / 2, r.top + r.height / 2];", img)
    x, y = r   # type: ignore[misc]
    latencies = []
    for _ in range(8):   # single drag steps, each let settle
        page.js("window.__vk.loads = []; window.__vk.moves = [];")
        page.drag(x, y, 0, 8)
        time.sleep(0.7)
        vk = page.js("return window.__vk")
        if vk["moves"]:   # type: ignore[index]
            after = [t for t in vk["loads"] if t > vk["moves"][-1]]   # type: ignore
            if after:
                latencies.append(after[0] - vk["moves"][-1])   # type: ignore[index]
    page.kernel("dump()")
    page.js("for (const k of ['loads', 'moves', 'blobs']) window.__vk[k] = [];")
    cpu0, main0 = cpu_seconds(pids), page.main_thread()
    sent = page.drag(x, y, drag_s, 4)
    cpu1, main1 = cpu_seconds(pids), page.main_thread()
    time.sleep(0.5)
    vk = page.js("return window.__vk")
    kt = json.loads(page.kernel("dump()"))
    drag = drag_figures(vk, kt)   # type: ignore[arg-type]
    frames = max(drag["frames"], 1)
    drag["cpu_ms"] = {k: (cpu1[k] - cpu0[k]) * 1000 / frames for k in cpu0}
    drag["cpu_ms"]["page main thread"] = (main1["TaskDuration"] - main0["TaskDuration"]) \
        * 1000 / frames
    drag["dispatched_per_s"] = sent
    box = page.js("return arguments[0].closest('.vkengine-view')", img)
    play = box.find_element(By.CSS_SELECTOR, ".vkengine-play")   # type: ignore[attr-defined]
    play.click()
    time.sleep(1)
    page.js("window.__vk.loads = [];")
    time.sleep(play_s)
    loads = page.js("return window.__vk.loads")
    play.click()
    play_fps = (len(loads) - 1) / ((loads[-1] - loads[0]) / 1000) \
        if len(loads) > 1 else 0.0   # type: ignore[arg-type,index]
    return {"latency_ms": statistics.median(latencies) if latencies else float("nan"),
            "play_fps": play_fps, **drag}


def drag_figures(vk: dict, kt: dict) -> dict:
    """The continuous drag's figures from the page's and the kernel's records."""
    moves, loads = vk["moves"], vk["loads"]
    span = (moves[-1] - moves[0]) / 1000 if len(moves) > 1 else float("nan")
    t0, t1 = moves[0] / 1000, moves[-1] / 1000 + 0.05
    inside = [t for t in loads if t0 * 1000 <= t <= t1 * 1000]
    sends = [s for s in kt["send"] if t0 <= s[0] <= t1 and "jpeg" in s[2]]
    draws = [d for d in kt["draw"] if t0 <= d[0] <= t1]
    events = [e for e in kt["ev"] if e[1] == "pointer_move" and t0 <= e[0] <= t1]
    stages: dict[str, list[float]] = {k: [] for k in (
        "render", "encode", "to_page", "decode", "ack", "shown_after_move")}
    for d in draws:
        stages["render"].append(d[1] - d[0])
    for s in sends:
        stages["encode"].append(s[0] - s[4])
    matched = pair_frames(vk["blobs"], sends, loads)
    for send, blob_t, load_t in matched:
        stages["to_page"].append(blob_t / 1000 - send[0])
        stages["decode"].append((load_t - blob_t) / 1000)
        shown = [e for e in kt["ev"] if e[1] == "pointer_move" and e[0] <= send[4]]
        if shown and shown[-1][2] is not None:   # the move the frame shows, page clock
            stages["shown_after_move"].append(load_t / 1000 - (vk["origin"] / 1000
                                                               + shown[-1][2]))
    by_index = {s[1]: s for s in sends}
    for f in kt["fb"]:
        if f[1] in by_index and f[2]:
            stages["ack"].append(f[0] - f[2])
    ms = {k: statistics.median(v) * 1000 if v else float("nan") for k, v in stages.items()}
    return {"drag_fps": len(inside) / span, "frames": len(inside), "moves_per_s": len(moves) / span,
            "events_per_s": len(events) / span, "renders_per_s": len(draws) / span,
            "kb": statistics.fmean(s[3] for s in sends) / 1000 if sends else float("nan"),
            "width": statistics.median(d[2] for d in draws if d[2]) if draws else 0,
            **{f"{k}_ms": v for k, v in ms.items()}}


def pair_frames(blobs: list, sends: list, loads: list) -> list[tuple]:
    """(kernel send, page arrival, page shown) for the frames found in both records, in
    order, by their byte counts."""
    out, j = [], 0
    for blob_t, size in blobs:
        k = j
        while k < len(sends) and sends[k][3] != size:
            k += 1
        if k == len(sends):
            continue
        j = k + 1
        after = [t for t in loads if t >= blob_t]
        if after:
            out.append((sends[k], blob_t, after[0]))
    return out


def old_package(rev: str, work: Path) -> str:
    """The notebook package of git revision ``rev`` as package ``vkengine_notebook_old``
    under ``work`` (its relative imports of the engine made absolute)."""
    name = "vkengine_notebook_old"
    (work / name).mkdir()
    listing = subprocess.run(["git", "-C", str(ROOT), "ls-tree", "--name-only", rev,
                              "vkengine/notebook/"], capture_output=True, text=True,
                             check=True).stdout.split()
    for path in listing:
        if path.endswith(".py"):
            text = subprocess.run(["git", "-C", str(ROOT), "show", f"{rev}:{path}"],
                                  capture_output=True, text=True, check=True).stdout
            (work / name / Path(path).name).write_text(text.replace("from ..", "from vkengine."))
    return name


#: ``--quiet-moves``, an experiment: the kernel publishes no busy/idle status around the
#: pointer events it handles (jupyter-rfb's custom comm messages; the acknowledgements,
#: state changes, keep theirs: ipywidgets waits for their idle). Not for use: the page
#: keeps each such message's future, waiting for its idle.
QUIET = """
_k = get_ipython().kernel
_loud = _k._publish_status
def _quiet(status, channel, parent=None):
    p = parent or _k.get_parent(channel) or {}
    data = (p.get("content") or {}).get("data") or {}
    if p.get("header", {}).get("msg_type") == "comm_msg" and data.get("method") == "custom":
        return
    _loud(status, channel, parent)
"""


def browser_side(todo: list[Path], size: tuple[int, int], work: Path, args: argparse.Namespace
                 ) -> list[dict]:
    from helpers.chromium import browser
    from helpers.jupyter import jupyterlab

    packages = [("today", "vkengine.notebook", "")]
    if args.compare:
        packages.insert(0, (args.compare, old_package(args.compare, work), ""))
    if args.quiet_moves:
        packages.append(("quiet", "vkengine.notebook", "_k._publish_status = _quiet"))
    nb = nbformat.v4.new_notebook()
    nb.cells = [nbformat.v4.new_code_cell("")]
    nb.metadata["kernelspec"] = {"name": "python3", "display_name": "Python 3",
                                 "language": "python"}
    nbformat.write(nb, work / "bench.ipynb")
    results = []
    os.environ["PYTHONPATH"] = os.pathsep.join(filter(None, [str(work),
                                                              os.environ.get("PYTHONPATH")]))
    with tempfile.TemporaryDirectory() as profile, jupyterlab(work, work / "lab") as lab:
        driver = browser(Path(profile), "1400,1000")
        page = Page(driver)
        try:
            driver.get(lab.page("bench.ipynb"))   # type: ignore[attr-defined]
            _wait(lambda: page.js(
                "const a = window.jupyterapp; const w = a && a.shell.currentWidget;"
                "return !!(w && w.sessionContext && w.sessionContext.session &&"
                " w.sessionContext.session.kernel && w.sessionContext.session.kernel"
                ".connectionStatus === 'connected');"))
            page.kernel(KERNEL_HOOK + QUIET)
            driver.execute_cdp_cmd("Performance.enable", {})   # type: ignore[attr-defined]
            hover(page, open_view(page, "vkengine.notebook", todo[0], size),
                  pids(page, driver))
            for rnd in range(args.rounds):
                for scene in todo:
                    for label, package, setup in packages:
                        avg = load()
                        page.kernel(setup or "_k.__dict__.pop('_publish_status', None)")
                        img = open_view(page, package, scene, size, args.buffered)
                        r = measure(page, img, args.drag, args.play, pids(page, driver))
                        r.update(scene=scene.name, code=label, round=rnd, load=avg)
                        print_run(r)
                        results.append(r)
            page.run_cell("v.close()")
        finally:
            driver.quit()   # type: ignore[attr-defined]
    return results


def hover(page: Page, img: object, group: dict[str, list[int]], seconds: float = 3.0
          ) -> None:
    """The pointer moved over the view with no button held (each move a message to the
    kernel, which draws nothing) and over the notebook beside it (no message): what a
    message to the kernel costs the processes."""
    r = page.js("const r = arguments[0].getBoundingClientRect();"
                "return [r.left + r.width / 2, r.top + r.height / 2, r.height];", img)
    for where, (x, y) in (("over the view", r[:2]),   # type: ignore[index]
                          ("beside it", (r[0], r[1] + r[2] / 2 + 60))):   # type: ignore
        page.kernel("dump()")
        avg, c0 = load(), cpu_seconds(group)
        start, n = time.perf_counter(), 0
        while time.perf_counter() - start < seconds:
            x += 3 if (n // 30) % 2 == 0 else -3
            page.mouse("mouseMoved", x, y, pressed=False)
            n += 1
            time.sleep(max(0.0, start + n / 60 - time.perf_counter()))
        span = time.perf_counter() - start
        c1 = cpu_seconds(group)
        ev = sum(e[1] == "pointer_move" for e in json.loads(page.kernel("dump()"))["ev"])
        print(f"  hover {where}: {n / span:.0f} moves/s dispatched, {ev / span:.1f} messages/s"
              " to the kernel; CPU ms a second: " + ", ".join(
                  f"{k} {(c1[k] - c0[k]) * 1000 / span:.0f}" for k in c0) + f"  (load {avg})",
              flush=True)
    for w in (798, 399):   # frames shown by the page alone, no kernel, no message
        avg, c0 = load(), cpu_seconds(group)
        n, ms, size = page.driver.execute_async_script(   # type: ignore[attr-defined]
            PAGE_ALONE, img, w, seconds)
        c1 = cpu_seconds(group)
        print(f"  the page alone showing {w}-pixel-wide JPEGs ({size / 1000:.0f} kB): "
              f"{n / ms * 1000:.1f} frames/s; CPU ms a frame: " + ", ".join(
                  f"{k} {(c1[k] - c0[k]) * 1000 / max(n, 1):.1f}" for k in c0)
              + f"  (load {avg})", flush=True)
    page.run_cell("v.close()")


def print_run(r: dict) -> None:
    print(f"  {r['scene']:20s} {r['code']:8s} load {r['load']:>5s}  drag "
          f"{r['drag_fps']:5.1f} frames/s (moves {r['moves_per_s']:4.0f}/s, events "
          f"{r['events_per_s']:4.1f}/s, renders {r['renders_per_s']:4.1f}/s, width "
          f"{r['width']:.0f}, {r['kb']:5.1f} kB)  play {r['play_fps']:5.1f}  step latency "
          f"{r['latency_ms']:4.0f} ms | ms: render {r['render_ms']:4.1f} JPEG "
          f"{r['encode_ms']:4.1f} to page {r['to_page_ms']:5.1f} decode {r['decode_ms']:4.1f}"
          f" ack {r['ack_ms']:5.1f} move-to-shown {r['shown_after_move_ms']:5.0f}",
          flush=True)
    print(f"      moves dispatched {r['dispatched_per_s']:4.0f}/s; CPU ms a frame shown: "
          + ", ".join(f"{k} {v:.0f}" for k, v in r["cpu_ms"].items()), flush=True)


def summary(results: list[dict]) -> None:
    print("medians over the rounds:")
    keys = sorted({(r["scene"], r["code"]) for r in results}, key=lambda k: (k[0], k[1]))
    for scene, code in keys:
        rs = [r for r in results if (r["scene"], r["code"]) == (scene, code)]
        m = {k: statistics.median(r[k] for r in rs) for k in (
            "drag_fps", "play_fps", "latency_ms", "shown_after_move_ms", "kb")}
        print(f"  {scene:20s} {code:8s} drag {m['drag_fps']:5.1f} frames/s  play "
              f"{m['play_fps']:5.1f}  step latency {m['latency_ms']:4.0f} ms  move-to-shown "
              f"{m['shown_after_move_ms']:4.0f} ms  {m['kb']:5.1f} kB  (loads "
              f"{', '.join(r['load'] for r in rs)})")


def _wait(check: object, timeout: float = 120.0) -> object:
    deadline = time.monotonic() + timeout
    while True:
        got = check()   # type: ignore[operator]
        if got:
            return got
        if time.monotonic() > deadline:
            raise SystemExit("bench_notebook: timed out waiting for JupyterLab")
        time.sleep(0.25)


def main() -> int:
    from vkengine.notebook.widget import MOVING_SCALE

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("scenes", nargs="*", type=Path)
    ap.add_argument("--size", default="800x500")
    ap.add_argument("--frames", type=int, default=120)
    ap.add_argument("--no-browser", action="store_true")
    ap.add_argument("--no-kernel", action="store_true")
    ap.add_argument("--browser-scenes", type=int, default=3,
                    help="how many of the scenes to open in the browser (default 3)")
    ap.add_argument("--buffered", type=int, default=None,
                    help="jupyter_rfb's max_buffered_frames (frames in flight; default the "
                    "view's, vkengine.notebook.widget.FRAMES_AHEAD)")
    ap.add_argument("--rounds", type=int, default=1)
    ap.add_argument("--drag", type=float, default=3.0, help="seconds of continuous drag")
    ap.add_argument("--play", type=float, default=4.0, help="seconds of playing")
    ap.add_argument("--quiet-moves", action="store_true",
                    help="also today's view with no busy/idle status for pointer events "
                    "(an experiment: what they cost)")
    ap.add_argument("--compare", metavar="REV",
                    help="also the notebook package of git revision REV, interleaved")
    args = ap.parse_args()
    w, h = (int(v) for v in args.size.split("x"))
    with tempfile.TemporaryDirectory(prefix="vkengine-bench-nb-") as tmp:
        work = Path(tmp)
        todo = [p.resolve() for p in args.scenes] or scenes(work)
        if not args.no_kernel:
            print(f"kernel side, {w}x{h}, {args.frames} drag steps (render + read-back + "
                  f"JPEG), load {load()}:")
            for scene in todo:
                for scale, quality in ((1.0, 80), (MOVING_SCALE, 80)):
                    r = kernel_side(scene, (w, h), args.frames, scale, quality)
                    print(f"  {scene.name:22s} x{scale:<4g} q{quality:<3d} {r['fps']:6.1f} "
                          f"frames/s  mean {r['mean_ms']:5.1f} ms  p95 {r['p95_ms']:5.1f} ms"
                          f"  JPEG {r['jpeg_kb']:5.1f} kB/frame  (lossless PNG "
                          f"{r['png_kb']:.0f} kB)")
        if not args.no_browser:
            print(f"browser side (JupyterLab, headless Chromium), {w}x{h} asked:")
            results = browser_side(todo[:args.browser_scenes], (w, h), work, args)
            summary(results)
    return 0


if __name__ == "__main__":
    sys.exit(main())
