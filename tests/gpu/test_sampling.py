"""The faster texture filtering the engine asks of Mesa's software rasterisers.

``vkengine.gpu.driver.tune_sampling`` sets ``GALLIVM_PERF`` (brilinear, approximate level
of detail) unless the user set it. These tests check the variable in the engine's own
process and that the course's textured scene stays close to exact trilinear filtering.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from helpers.reference import prepare_scene
from PIL import Image

from vkengine.gpu import driver

pytestmark = pytest.mark.vulkan

ROOT = Path(__file__).resolve().parents[2]
ENV = {**os.environ, "PYTHONPATH": str(ROOT), "PYTHONWARNINGS": "error"}


def test_tune_sampling_sets_the_default_and_keeps_the_users() -> None:
    env: dict[str, str] = {}
    driver.tune_sampling(env)
    assert env == {driver.SAMPLING_VAR: driver.SAMPLING}
    for own in ("no_brilinear", ""):   # empty: the user wants exact trilinear
        env = {driver.SAMPLING_VAR: own}
        driver.tune_sampling(env)
        assert env == {driver.SAMPLING_VAR: own}


def _engine_value(env: dict[str, str]) -> str:
    """The variable as the driver sees it: the engine chooses the driver when it makes its
    first instance (not at import), and the value must be in place by then."""
    code = ("import os; from vkengine.gpu.instance import create_instance; "
            "from vkengine.gpu.vk import vk; "
            "instance, keep = create_instance(False, []); "
            f"print(repr(os.environ.get({driver.SAMPLING_VAR!r}))); "
            "vk.vkDestroyInstance(instance, None)")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          env=env, timeout=60, check=True)
    return done.stdout.strip()


def test_engine_process_sets_it_before_the_driver_loads() -> None:
    env = {k: v for k, v in ENV.items() if k != driver.SAMPLING_VAR}
    assert _engine_value(env) == repr(driver.SAMPLING)
    assert _engine_value({**env, driver.SAMPLING_VAR: ""}) == repr("")


def _render(scene: Path, out: Path, env: dict[str, str]) -> np.ndarray:
    done = subprocess.run([sys.executable, "-m", "vkengine", str(scene), "--output", str(out),
                           "--shading", "gouraud"], capture_output=True, text=True,
                          env=env, timeout=120)
    assert done.returncode == 0, done.stderr
    return np.asarray(Image.open(out).convert("RGB")).astype(np.int16)


def test_textured_scene_stays_close_to_exact_trilinear(reference: Path, gpu,
                                                       tmp_path: Path) -> None:
    scene = prepare_scene(reference / "phase4" / "test_4_6.xml", tmp_path)
    env = {k: v for k, v in ENV.items() if k != driver.SAMPLING_VAR}
    tuned = _render(scene, tmp_path / "tuned.png", env)
    exact = _render(scene, tmp_path / "exact.png", {**env, driver.SAMPLING_VAR: ""})
    diff = np.abs(tuned - exact)
    # Measured 0.54 mean; where it differs most (grass far away) a blend weight moved.
    assert diff.mean() < 1.0, diff.mean()
    if "llvmpipe" in gpu.device_name:   # other drivers ignore the variable
        assert diff.mean() > 0.05, "GALLIVM_PERF did not reach the driver"
