"""The validation layer's best-practices checks on a representative set of runs: the
course's reference scenes, the demo offscreen, and a window (Xvfb).

Each run is a subprocess with ``VKENGINE_VALIDATION_FEATURES=sync,best-practices``
(gpu/instance.py chains ``VK_VALIDATION_FEATURE_ENABLE_BEST_PRACTICES_EXT``); every message
the layer prints fails the test unless its message id is in ``ALLOWED`` (each with why it
is acceptable).
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest
from conftest import ROOT
from helpers.scenes import model, scene_file
from helpers.window import LIGHT

pytestmark = pytest.mark.vulkan

ALLOWED = {
    # VK_EXT_debug_utils (and VK_EXT_validation_features) are "special use: debugging"
    # extensions: they are enabled only with VKENGINE_VALIDATION, to receive these very
    # messages; a user's run without validation enables neither.
    "UNASSIGNED-BestPractices-vkCreateInstance-specialuse-extension-debugging",
    # VK_EXT_line_rasterization is marked "special use: CAD support". The engine enables
    # it on purpose, for Bresenham lines that match the course's OpenGL axes and
    # wireframes pixel for pixel (gpu/device.py bresenham_features).
    "UNASSIGNED-BestPractices-vkCreateDevice-specialuse-extension-cadsupport",
    # The one command pool has RESET_COMMAND_BUFFER_BIT: each frame slot's single command
    # buffer is reset on its own (gpu/commands.py). The advice (reset whole pools instead)
    # pays off with many command buffers a frame; with one or two there is nothing to save.
    "UNASSIGNED-BestPractices-vkCreateCommandPool-command-buffer-reset",
}
MESSAGE_ID = re.compile(r"\[ ([A-Za-z0-9_-]+) \]")

# The reference scenes with the conformance tests' options, each at two scene times, in
# one renderer: every model, texture and pipeline kind the course's scenes use.
_REFERENCE = """
import sys, tempfile
from pathlib import Path
sys.path.insert(0, "tests")
from helpers.reference import SCENES, prepare_scene
from conftest import REFERENCE
import vkengine
with tempfile.TemporaryDirectory() as tmp, vkengine.Renderer() as r:
    for name in SCENES:
        scene = prepare_scene(REFERENCE / f"{name}.xml", Path(tmp) / name)
        r.render(scene, axes=True, shading="gouraud")
        r.render(scene, time=1.5)
print("rendered", len(SCENES))
"""


def _env(**more: str) -> dict[str, str]:
    env = {**os.environ, "PYTHONPATH": str(ROOT), "VKENGINE_VALIDATION": "1",
           "VKENGINE_VALIDATION_FEATURES": "sync,best-practices"}
    env.update(more)
    return env


#: Allowed in the X shared-memory window alone: each of its images is an X shared-memory
#: segment imported as host memory (VK_EXT_external_memory_host), which Vulkan binds whole:
#: a VkDeviceMemory of its own per image that no block can hold, one per swapchain image
#: (3), made again on a resize. Everywhere else these fail the test.
SHM_IMPORTS = {
    "UNASSIGNED-BestPractices-vkAllocateMemory-small-allocation",
    "UNASSIGNED-BestPractices-vkBindMemory-small-dedicated-allocation",
}


def _not_allowed(done: subprocess.CompletedProcess, also: frozenset[str] = frozenset()
                 ) -> list[str]:
    """The layer's messages in ``done``'s stderr that neither ``ALLOWED`` nor ``also``
    allows."""
    # The engine exits 3 when the layer spoke (allowed messages included).
    assert done.returncode in (0, 3), done.stderr[-3000:]
    lines = [x for x in done.stderr.splitlines() if x.startswith("vkengine: validation: ")]
    out = []
    for line in lines:
        found = MESSAGE_ID.search(line)
        if found is None or found[1] not in ALLOWED | also:
            out.append(line[:400])
    return out


def test_reference_scenes(reference: Path) -> None:
    done = subprocess.run([sys.executable, "-c", _REFERENCE], capture_output=True, text=True,
                          timeout=300, env=_env(), cwd=ROOT)
    assert done.stdout.startswith("rendered"), done.stderr[-3000:]
    assert _not_allowed(done) == []


def test_demo_offscreen(tmp_path: Path) -> None:
    done = subprocess.run([sys.executable, "-m", "vkengine", "demo", "--offscreen", "--output",
                           str(tmp_path / "demo.png"), "--size", "640x360"],
                          capture_output=True, text=True, timeout=300, env=_env(), cwd=ROOT)
    assert (tmp_path / "demo.png").is_file(), done.stderr[-3000:]
    assert _not_allowed(done) == []


@pytest.mark.window
@pytest.mark.parametrize("present", ["auto", "wsi"])
def test_a_window(xdisplay: str, tmp_path: Path, present: str) -> None:
    # auto: lavapipe on Xvfb presents through X shared memory; wsi: the Vulkan swapchain.
    scene = scene_file(tmp_path, model("sphere.3d"), LIGHT)
    env = _env(DISPLAY=xdisplay, VKENGINE_PRESENT=present)
    env.pop("WAYLAND_DISPLAY", None)
    done = subprocess.run([sys.executable, "-m", "vkengine", str(scene), "--frames", "10"],
                          capture_output=True, text=True, timeout=300, env=env, cwd=ROOT)
    assert "10 frames" in done.stdout, done.stderr[-3000:]
    assert _not_allowed(done, frozenset(SHM_IMPORTS if present == "auto" else ())) == []
