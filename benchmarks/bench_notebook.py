"""The notebook view's frame rate, drag-to-frame latency and bytes per frame.

    .venv/bin/python benchmarks/bench_notebook.py [--size 800x500] [--frames N]
        [--no-browser] [SCENE ...]

Kernel side, for each scene (default: examples/10_solar_system.xml and, where
../shared/reference is there, the course's test_3_2, test_4_1 and test_4_6): a
``ViewSession`` at ``--size`` turned by one drag step a frame, each frame rendered, read
back and compressed as jupyter_rfb sends it (JPEG at quality 80; the lossless PNG it sends
0.3 s after the last move is listed too). Prints frames/s (1 / mean time of drag + render
+ encode), mean and p95 ms, and kB per frame.

Browser side (unless ``--no-browser``): JupyterLab on 127.0.0.1 and headless Chromium
(as tests/notebook/test_notebook_browser.py), a notebook with ``view(SCENE, size)`` of the first
scene. Measured in the page, with ``performance.now()``: the latency from a pointer move
(a drag step by Selenium, then a pause) to the next frame shown (the ``load`` of the view's
image), the frames shown per second during a continuous drag, and while playing.

The machine this runs on is shared: the figures move with its load; run it a few times.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))

import nbformat  # noqa: E402
from jupyter_rfb._utils import array2compressed  # noqa: E402

from vkengine.notebook.session import ViewSession  # noqa: E402

COURSE = ("phase3/test_3_2", "phase4/test_4_1", "phase4/test_4_6")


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


def kernel_side(scene: Path, size: tuple[int, int], frames: int) -> dict:
    s = ViewSession(scene, size)
    try:
        s.clock.paused = True
        for _ in range(5):
            s.drag("left", 4, 1)
            array2compressed(s.frame(), 80)
        times, sizes = [], []
        for _ in range(frames):
            t0 = time.perf_counter()
            s.drag("left", 4, 1)
            _, data = array2compressed(s.frame(), 80)
            times.append(time.perf_counter() - t0)
            sizes.append(len(data))
        _, png = array2compressed(s.last, 100)
    finally:
        s.close()
    mean = statistics.fmean(times)
    return {"fps": 1 / mean, "mean_ms": mean * 1000,
            "p95_ms": sorted(times)[int(0.95 * len(times))] * 1000,
            "jpeg_kb": statistics.fmean(sizes) / 1000, "png_kb": len(png) / 1000}


INSTRUMENT = """
const img = document.querySelector('img.renderview-view');
window.__vk = {loads: [], moves: []};
img.addEventListener('load', () => window.__vk.loads.push(performance.now()));
img.parentElement.addEventListener('pointermove',
    () => window.__vk.moves.push(performance.now()), true);
return true;
"""


def browser_side(scene: Path, size: tuple[int, int], work: Path, buffered: int | None
                 ) -> dict:
    from helpers.chromium import browser
    from helpers.jupyter import jupyterlab
    from selenium.webdriver.common.action_chains import ActionChains
    from selenium.webdriver.common.by import By

    nb = nbformat.v4.new_notebook()
    nb.cells = [nbformat.v4.new_code_cell(
        f"import vkengine.notebook as vn\nv = vn.view({str(scene)!r}, size={size!r})\n"
        + ("" if buffered is None else f"v.canvas.max_buffered_frames = {buffered}\n")
        + "v")]
    nb.metadata["kernelspec"] = {"name": "python3", "display_name": "Python 3",
                                 "language": "python"}
    nbformat.write(nb, work / "bench.ipynb")
    with tempfile.TemporaryDirectory() as profile, jupyterlab(work, work / "lab") as lab:
        driver = browser(Path(profile), "1400,1000")
        try:
            driver.get(lab.page("bench.ipynb"))
            _wait(lambda: driver.execute_script(
                "const a = window.jupyterapp; const w = a && a.shell.currentWidget;"
                "return !!(w && w.sessionContext && w.sessionContext.session &&"
                " w.sessionContext.session.kernel && w.sessionContext.session.kernel"
                ".connectionStatus === 'connected');"))
            driver.execute_script("window.jupyterapp.commands.execute("
                                  "'notebook:run-all-cells')")
            _wait(lambda: driver.execute_script(
                "const i = document.querySelector('img.renderview-view');"
                "return i && i.complete && i.naturalWidth > 0"))
            time.sleep(2)
            driver.execute_script(INSTRUMENT)
            img = driver.find_element(By.CSS_SELECTOR, "img.renderview-view")
            shown = (int(img.get_attribute("naturalWidth")),
                     int(img.get_attribute("naturalHeight")))
            # Latency: one drag step, then a pause longer than a frame.
            latencies = []
            for _ in range(15):
                driver.execute_script("window.__vk.loads = []; window.__vk.moves = [];")
                ActionChains(driver, duration=0).move_to_element(img).click_and_hold() \
                    .move_by_offset(8, 0).release().perform()
                time.sleep(0.25)
                vk = driver.execute_script("return window.__vk")
                if vk["moves"] and vk["loads"]:
                    after = [t for t in vk["loads"] if t > vk["moves"][-1]]
                    if after:
                        latencies.append(after[0] - vk["moves"][-1])
                time.sleep(0.3)   # past the lossless frame
            # A continuous drag: frames shown per second while it lasts.
            driver.execute_script("window.__vk.loads = []; window.__vk.moves = [];")
            chain = ActionChains(driver, duration=20).move_to_element(img).click_and_hold()
            for i in range(100):
                chain.move_by_offset(3 if i < 50 else -3, 0)
            chain.release().perform()
            vk = driver.execute_script("return window.__vk")
            drag_fps = _rate(vk["loads"], vk["moves"])
            # Playing: the clock runs, a new frame as soon as the browser took the last.
            play = driver.find_element(By.CSS_SELECTOR, ".vkengine-play")
            play.click()
            time.sleep(1)
            driver.execute_script("window.__vk.loads = [];")
            time.sleep(5)
            loads = driver.execute_script("return window.__vk.loads")
            play.click()
            play_fps = (len(loads) - 1) / ((loads[-1] - loads[0]) / 1000) if len(loads) > 1 \
                else 0.0
            status = driver.find_element(By.CSS_SELECTOR, ".vkengine-status").text
        finally:
            driver.quit()
    return {"size": shown, "latency_ms": latencies, "drag_fps": drag_fps,
            "play_fps": play_fps, "status": status}


def _rate(loads: list[float], moves: list[float]) -> float:
    """Frames shown per second between the first and the last pointer move."""
    if len(moves) < 2:
        return 0.0
    inside = [t for t in loads if moves[0] <= t <= moves[-1] + 50]
    return len(inside) / ((moves[-1] - moves[0]) / 1000)


def _wait(check: object, timeout: float = 120.0) -> None:
    deadline = time.monotonic() + timeout
    while not check():   # type: ignore[operator]
        if time.monotonic() > deadline:
            raise SystemExit("bench_notebook: timed out waiting for JupyterLab")
        time.sleep(0.25)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("scenes", nargs="*", type=Path)
    ap.add_argument("--size", default="800x500")
    ap.add_argument("--frames", type=int, default=120)
    ap.add_argument("--no-browser", action="store_true")
    ap.add_argument("--buffered", type=int, default=None,
                    help="jupyter_rfb's max_buffered_frames (frames in flight; default the "
                    "view's, vkengine.notebook.widget.FRAMES_AHEAD)")
    args = ap.parse_args()
    w, h = (int(v) for v in args.size.split("x"))
    with tempfile.TemporaryDirectory(prefix="vkengine-bench-nb-") as tmp:
        work = Path(tmp)
        todo = [p.resolve() for p in args.scenes] or scenes(work)
        print(f"kernel side, {w}x{h}, {args.frames} drag steps (render + read-back + JPEG):")
        for scene in todo:
            r = kernel_side(scene, (w, h), args.frames)
            print(f"  {scene.name:24s} {r['fps']:6.1f} frames/s  mean {r['mean_ms']:5.1f} ms"
                  f"  p95 {r['p95_ms']:5.1f} ms  JPEG {r['jpeg_kb']:5.1f} kB/frame"
                  f"  (lossless PNG {r['png_kb']:.0f} kB)")
        if not args.no_browser:
            b = browser_side(todo[0], (w, h), work, args.buffered)
            from vkengine.notebook.widget import FRAMES_AHEAD

            inflight = FRAMES_AHEAD if args.buffered is None else args.buffered
            lat = sorted(b["latency_ms"])
            print(f"browser side (JupyterLab, headless Chromium), {todo[0].name} at "
                  f"{b['size'][0]}x{b['size'][1]}, {inflight} frames in flight:")
            if lat:
                print(f"  drag to frame shown: median {statistics.median(lat):.0f} ms, "
                      f"min {lat[0]:.0f}, max {lat[-1]:.0f} ({len(lat)} steps)")
            print(f"  frames shown during a continuous drag: {b['drag_fps']:.1f} frames/s")
            print(f"  frames shown while playing: {b['play_fps']:.1f} frames/s")
            print(f"  the widget's status line: {b['status']}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
