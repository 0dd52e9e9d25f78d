"""The notebook page in headless Chromium for ``bench_notebook.py``: its one cell, its
kernel, a mouse driven through Chromium's input (DevTools ``Input.dispatchMouseEvent``),
the page's and the kernel's records of each frame, and the CPU time of the processes."""

from __future__ import annotations

import os
import time
from pathlib import Path


def load() -> str:
    return Path("/proc/loadavg").read_text().split()[0] if Path("/proc/loadavg").is_file() \
        else "?"


#: Run in the kernel once: ``hook(view)`` records, in wall-clock seconds (the page's
#: clocks are read as the same), each event the canvas gets, each frame drawn, each frame
#: sent and each acknowledgement from the page; ``dump()`` prints and clears them.
KERNEL_HOOK = """
import json as _json, time as _time
_T = {"ev": [], "draw": [], "send": [], "fb": []}
def hook(v):
    c = v.canvas
    he, gf, sd = c.handle_event, c.get_frame, c.send
    def handle_event(e):
        _T["ev"].append((_time.time(), e.get("type"), e.get("timestamp")))
        he(e)
    def get_frame():
        t0 = _time.time(); a = gf()
        _T["draw"].append((t0, _time.time(), None if a is None else int(a.shape[1])))
        return a
    def send(content, buffers=None):
        if isinstance(content, dict) and content.get("type") == "framebufferdata":
            _T["send"].append((_time.time(), content["index"], content["mimetype"],
                               len(buffers[0]) if buffers else 0, content["timestamp"]))
        sd(content, buffers)
    c.handle_event, c.get_frame, c.send = handle_event, get_frame, send
    c.observe(lambda ch: _T["fb"].append((_time.time(), ch["new"].get("index"),
                                          ch["new"].get("localtime"))),
              names="_frame_feedback")
    return v
def dump():
    print(_json.dumps(_T))
    for k in _T: _T[k].clear()
"""

#: The page's clock (ms since the epoch) for each frame that reaches the view (the
#: object URL the widget makes of it), each image shown (``load``) and each pointer move.
INSTRUMENT = """
const img = arguments[0];
const now = () => performance.timeOrigin + performance.now();
if (!window.__vkURL) {
  window.__vkURL = URL.createObjectURL;
  URL.createObjectURL = (b) => { if (window.__vk && b && b.size !== undefined)
    window.__vk.blobs.push([now(), b.size]); return window.__vkURL(b); };
}
window.__vk = {loads: [], moves: [], blobs: [], origin: performance.timeOrigin};
img.addEventListener('load', () => window.__vk.loads.push(now()));
img.addEventListener('pointermove', () => window.__vk.moves.push(now()), true);
return true;
"""

RUN_CELL = """
const done = arguments[arguments.length - 1];
(async () => {
  const nb = window.jupyterapp.shell.currentWidget.content;
  nb.widgets[0].model.sharedModel.setSource(arguments[0]);
  nb.activeCellIndex = 0;
  await window.jupyterapp.commands.execute('notebook:run-cell');
  done(true);
})();
"""

KERNEL_EXEC = """
const done = arguments[arguments.length - 1];
const k = window.jupyterapp.shell.currentWidget.sessionContext.session.kernel;
const f = k.requestExecute({code: arguments[0], store_history: false});
let out = '';
f.onIOPub = (m) => { if (m.header.msg_type === 'stream') out += m.content.text;
                     if (m.header.msg_type === 'error') out += 'ERROR ' + m.content.evalue; };
f.done.then(() => done(out), (e) => done('ERROR ' + e));
"""

#: Frames shown with no kernel at all: two JPEGs of ``arguments[1]`` pixels wide (drawn on
#: a canvas, quality 0.8) set in turn as the view's image, each once the last has loaded,
#: for ``arguments[2]`` seconds; [frames shown, ms, bytes of one].
PAGE_ALONE = """
const done = arguments[arguments.length - 1];
const img = arguments[0], w = arguments[1], secs = arguments[2];
(async () => {
  const c = document.createElement('canvas');
  c.width = w; c.height = Math.round(w * 5 / 8);
  const g = c.getContext('2d');
  const blobs = [];
  for (let k = 0; k < 2; k++) {
    g.fillStyle = k ? '#123' : '#321'; g.fillRect(0, 0, c.width, c.height);
    for (let i = 0; i < 300; i++) {
      g.fillStyle = `hsl(${(i * 7 + k * 90) % 360},80%,50%)`; g.beginPath();
      g.arc((i * 97) % c.width, (i * 61) % c.height, 3 + (i % 20), 0, 7); g.fill();
    }
    blobs.push(await new Promise((r) => c.toBlob(r, 'image/jpeg', 0.8)));
  }
  let n = 0; const t0 = performance.now();
  const step = () => {
    const ms = performance.now() - t0;
    if (ms > secs * 1000) { done([n, ms, blobs[0].size]); return; }
    const u = URL.createObjectURL(blobs[n % 2]);
    img.onload = () => { URL.revokeObjectURL(u); n++; requestAnimationFrame(step); };
    img.src = u;
  };
  requestAnimationFrame(step);
})();
"""

VIEW_IMG = """
const nb = window.jupyterapp.shell.currentWidget.content;
const i = nb.widgets[0].node.querySelector('img.renderview-view');
return i && i.complete && i.naturalWidth > 1 && i.getBoundingClientRect().width > 0
    ? i : null;
"""


class Page:
    """The notebook page in Chromium: its cell, its kernel and a mouse."""

    def __init__(self, driver: object) -> None:
        self.driver = driver

    def js(self, script: str, *args: object) -> object:
        return self.driver.execute_script(script, *args)   # type: ignore[attr-defined]

    def run_cell(self, code: str) -> None:
        self.driver.execute_async_script(RUN_CELL, code)   # type: ignore[attr-defined]

    def kernel(self, code: str) -> str:
        out = self.driver.execute_async_script(KERNEL_EXEC, code)   # type: ignore
        if str(out).startswith("ERROR"):
            raise SystemExit(f"bench_notebook: the kernel said {out}")
        return str(out)

    def mouse(self, kind: str, x: float, y: float, pressed: bool = True) -> None:
        self.driver.execute_cdp_cmd("Input.dispatchMouseEvent", {   # type: ignore
            "type": kind, "x": x, "y": y, "button": "left" if pressed else "none",
            "buttons": 1 if pressed else 0, "clickCount": 1})

    def drag(self, x: float, y: float, seconds: float, dx: float, hz: float = 60.0
             ) -> float:
        """Press at (x, y), move by ``dx`` at up to ``hz`` moves a second for ``seconds``
        (or one move where 0; back and forth by 60 moves), release; the moves dispatched a
        second (Chromium answers each once its page has taken it)."""
        self.mouse("mousePressed", x, y)
        start = time.perf_counter()
        i = 0
        while i == 0 or time.perf_counter() - start < seconds:
            x += dx if (i // 60) % 2 == 0 else -dx
            ahead = start + (i + 1) / hz - time.perf_counter()
            if ahead > 0:
                time.sleep(ahead)
            self.mouse("mouseMoved", x, y)
            i += 1
        rate = i / (time.perf_counter() - start)
        time.sleep(0.05)   # jupyter_rfb holds a move up to 20 ms: a release before it
        self.mouse("mouseReleased", x, y)   # would reach the kernel first
        return rate

    def main_thread(self) -> dict[str, float]:
        """The page's main-thread seconds so far (DevTools' Performance metrics)."""
        got = self.driver.execute_cdp_cmd("Performance.getMetrics", {})   # type: ignore
        return {m["name"]: m["value"] for m in got["metrics"] if m["name"] in (
            "TaskDuration", "ScriptDuration", "LayoutDuration", "RecalcStyleDuration")}


def cpu_seconds(pids: dict[str, list[int]]) -> dict[str, float]:
    """CPU seconds (user + system) used so far by each group of processes."""
    tick = os.sysconf("SC_CLK_TCK")
    out = {}
    for name, group in pids.items():
        total = 0
        for pid in group:
            try:
                fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
            except OSError:
                continue
            total += int(fields[11]) + int(fields[12])
        out[name] = total / tick
    return out


def descendants(root: int) -> list[int]:
    """``root`` and the processes under it."""
    parent = {}
    for d in Path("/proc").iterdir():
        if d.name.isdigit():
            try:
                parent[int(d.name)] = int((d / "stat").read_text().rsplit(")", 1)[1].split()[1])
            except OSError:
                continue
    found, todo = [root], [root]
    while todo:
        p = todo.pop()
        kids = [c for c, pp in parent.items() if pp == p]
        found += kids
        todo += kids
    return found


def pids(page: Page, driver: object) -> dict[str, list[int]]:
    """The processes whose CPU time a drag is charged: the kernel, the Jupyter server
    (the kernel's parent) and Chromium (the driver's processes)."""
    kernel = int(page.kernel("import os; print(os.getpid())"))
    server = int(Path(f"/proc/{kernel}/stat").read_text().rsplit(")", 1)[1].split()[1])
    chrome = descendants(driver.service.process.pid)   # type: ignore[attr-defined]
    return {"kernel": [kernel], "server": [server], "chromium": chrome}
