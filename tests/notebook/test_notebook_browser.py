"""The example notebook as a person uses it: JupyterLab on the loopback address, the
notebook opened in headless Chromium (Selenium; tests/helpers/chromium.py), every cell
run, then the solar system's view looked at, dragged and its time slider moved, each
checked on the pixels the browser shows. Everything the test started is stopped at the
end (the kernel, the server, the browser)."""

from __future__ import annotations

import io
import re
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest
from conftest import ARTIFACTS, ROOT
from helpers.chromium import browser
from helpers.jupyter import jupyterlab
from PIL import Image

pytestmark = pytest.mark.vulkan

#: How long the page, the kernel and the frames may take on a loaded machine.
WAIT = 120.0


#: The solar system's cell brought into sight (a notebook lays out only the cells in sight),
#: and its view's image.
SOLAR_VIEW = """
const done = arguments[arguments.length - 1];
(async () => {
  const nb = window.jupyterapp.shell.currentWidget.content;
  const i = nb.widgets.findIndex(c => c.model.sharedModel.getSource().startsWith('solar ='));
  if (nb.scrollToItem) { await nb.scrollToItem(i, 'start'); }
  nb.widgets[i].node.scrollIntoView({block: 'start'});
  await new Promise(r => setTimeout(r, 500));
  done(nb.widgets[i].node.querySelector('.vkengine-view img.renderview-view'));
})();
"""


def wait_for(what: str, check: Callable[[], object], timeout: float = WAIT) -> object:
    deadline = time.monotonic() + timeout
    while True:
        got = check()
        if got:
            return got
        if time.monotonic() > deadline:
            raise AssertionError(f"timed out waiting for {what}")
        time.sleep(0.25)


def pixels(element: object) -> np.ndarray:
    """What the browser shows of ``element``, as (H, W, 3) uint8."""
    png = element.screenshot_as_png   # type: ignore[attr-defined]
    return np.asarray(Image.open(io.BytesIO(png)).convert("RGB"))


def drawn(img: np.ndarray) -> float:
    return float((img.max(axis=2) > 24).mean())


def differs(a: np.ndarray, b: np.ndarray) -> float:
    """The share of pixels that changed clearly (more than a JPEG's noise)."""
    if a.shape != b.shape:
        return 1.0
    return float((np.abs(a.astype(int) - b.astype(int)).max(axis=2) > 60).mean())


def settled(element: object, quiet: float = 1.0, timeout: float = 30.0) -> np.ndarray:
    """The element's pixels once they stopped changing for ``quiet`` seconds (the widget
    sends a lossless frame 0.3 s after the last JPEG one)."""
    last, since = pixels(element), time.monotonic()
    deadline = since + timeout
    while time.monotonic() < deadline:
        time.sleep(0.25)
        now = pixels(element)
        if not np.array_equal(now, last):
            last, since = now, time.monotonic()
        elif time.monotonic() - since >= quiet:
            break
    return last


def test_the_notebook_in_jupyterlab_in_chromium(tmp_path: Path) -> None:
    from selenium.webdriver.common.action_chains import ActionChains
    from selenium.webdriver.common.by import By

    from vkengine.commands.examples import copy_examples

    folder = tmp_path / "examples"
    copy_examples(folder, ROOT / "examples")
    with tempfile.TemporaryDirectory(prefix="vkengine-chromium-") as profile, \
            jupyterlab(folder, tmp_path / "lab") as lab:
        driver = browser(Path(profile), "1400,1000")
        try:
            driver.get(lab.page("notebook.ipynb"))
            wait_for("JupyterLab and the notebook's kernel", lambda: driver.execute_script(
                "const a = window.jupyterapp; const w = a && a.shell.currentWidget;"
                "return !!(w && w.sessionContext && w.sessionContext.session &&"
                " w.sessionContext.session.kernel &&"
                " w.sessionContext.session.kernel.connectionStatus === 'connected');"))
            driver.execute_script("window.jupyterapp.commands.execute("
                                  "'notebook:run-all-cells')")
            wait_for("the three views", lambda: len(driver.find_elements(
                By.CSS_SELECTOR, ".vkengine-view img.renderview-view")) >= 3)
            img = driver.execute_async_script(SOLAR_VIEW)
            # Cells out of sight may be left unlaid (JupyterLab 4.2 and later): the view
            # gets its size, and the kernel its first frame for it, once it is in sight.
            wait_for("the solar system's view in sight", lambda: driver.execute_script(
                "const i = arguments[0], r = i.getBoundingClientRect();"
                "return r.width > 0 && i.complete && i.naturalWidth > 1", img))
            box = driver.execute_script("return arguments[0].closest('.vkengine-view')", img)
            status = box.find_element(By.CSS_SELECTOR, ".vkengine-status")
            # The scene is there: the Sun, the planets and the stars on black.
            start = settled(img)
            assert start.shape[:2] == (500, 666), start.shape   # 800x600 fitted to 800x500
            assert 0.01 < drawn(start) < 0.6, drawn(start)
            # The frames are rendered at the size the widget reports (its box less borders).
            assert abs(int(img.get_attribute("naturalWidth")) - start.shape[1]) <= 4
            # Drag: the view turns.
            ActionChains(driver).move_to_element(img).click_and_hold() \
                .move_by_offset(60, 0).move_by_offset(60, 20).release().perform()
            wait_for("the view to turn", lambda: differs(pixels(img), start) > 0.002)
            turned = settled(img)
            assert differs(turned, start) > 0.002
            # The status line: the frame rate (idle once nothing moves), size, bytes a frame.
            assert re.match(r"(\d+\.\d frames/s|idle) · \d+x\d+ · \d+ kB/frame",
                            status.text), status.text
            # The time slider: the planets move on their orbits.
            handle = box.find_element(By.CSS_SELECTOR, ".vkengine-time .noUi-handle")
            readout = box.find_element(By.CSS_SELECTOR, ".vkengine-time .widget-readout")
            before = readout.text
            ActionChains(driver).click_and_hold(handle).move_by_offset(60, 0).release() \
                .perform()
            wait_for("the slider's time", lambda: readout.text != before, 30)
            wait_for("the picture at the new time",
                     lambda: differs(pixels(img), turned) > 0.0005)
            later = settled(img)
            assert differs(later, turned) > 0.0005
            ARTIFACTS.mkdir(exist_ok=True)
            driver.save_screenshot(str(ARTIFACTS / "notebook_lab.png"))
            Image.fromarray(later).save(ARTIFACTS / "notebook_view.png")
        except BaseException:
            ARTIFACTS.mkdir(exist_ok=True)   # what the page showed when it failed
            driver.save_screenshot(str(ARTIFACTS / "notebook_lab_failed.png"))
            raise
        finally:
            driver.quit()
    log = (tmp_path / "lab" / "jupyterlab.log").read_text()
    assert "Traceback" not in log, log[-3000:]
