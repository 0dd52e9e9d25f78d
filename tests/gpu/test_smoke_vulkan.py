"""The driver chain: instance and device on lavapipe (or a GPU) under validation."""

from __future__ import annotations

import subprocess
import sys

import pytest

from vkengine.gpu.context import create_context
from vkengine.gpu.instance import VALIDATION_LAYER, validation_log
from vkengine.gpu.vk import vk

pytestmark = pytest.mark.cpu


@pytest.mark.vulkan
def test_instance_device_and_empty_submit(report) -> None:
    ctx, _ = create_context(validation=True)
    try:
        assert ctx.validation
        assert ctx.messenger is not None
        recorded = []
        ctx.submit_once(recorded.append)
        assert len(recorded) == 1
        name = ctx.device_name
        assert name
    finally:
        ctx.destroy()
    report(f"vulkan smoke: instance + device on '{name}' ({ctx.info.kind_name}), "
           f"{VALIDATION_LAYER} active, empty command buffer submitted and waited for")


@pytest.mark.vulkan
def test_messenger_catches_a_leak() -> None:
    """The check the whole suite relies on: a leaked object is reported."""
    ctx, _ = create_context(validation=True)
    vk.vkCreateFence(ctx.device, vk.VkFenceCreateInfo(), None)
    validation_log.echo = False
    try:
        ctx.destroy()
        assert any("VUID-vkDestroyDevice-device-00378" in m for m in validation_log.messages)
    finally:
        validation_log.echo = True
        validation_log.clear()


def test_no_driver_gives_one_line() -> None:
    """With no ICD the user is told which package to install, without a traceback."""
    code = (
        "import sys\n"
        "from vkengine.errors import EngineError\n"
        "from vkengine.gpu.context import create_context\n"
        "try:\n    create_context(validation=False)\n"
        "except EngineError as e:\n    print(e); sys.exit(2)\n"
    )
    env = {"VK_ICD_FILENAMES": "/nonexistent.json", "VK_DRIVER_FILES": "/nonexistent.json",
           "PATH": "/usr/bin:/bin"}
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True,
                         timeout=60)
    assert out.returncode == 2, out.stderr
    assert "mesa-vulkan-drivers" in out.stdout
    assert "Traceback" not in out.stderr
