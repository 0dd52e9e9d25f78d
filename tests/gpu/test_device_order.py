"""Which device the engine takes among several (gpu/device.py ``device_order``,
``explain_choice``), with made-up device lists: no GPU needed; and what ``--list-devices``
prints of it on this machine."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest

from vkengine.errors import DeviceError
from vkengine.gpu.device import DeviceInfo, choose_device, device_order, explain_choice
from vkengine.gpu.vk import vk

pytestmark = pytest.mark.vulkan

DISCRETE = vk.VK_PHYSICAL_DEVICE_TYPE_DISCRETE_GPU
INTEGRATED = vk.VK_PHYSICAL_DEVICE_TYPE_INTEGRATED_GPU
VIRTUAL = vk.VK_PHYSICAL_DEVICE_TYPE_VIRTUAL_GPU
CPU = vk.VK_PHYSICAL_DEVICE_TYPE_CPU
OTHER = vk.VK_PHYSICAL_DEVICE_TYPE_OTHER


def _devices(*kinds: tuple[str, int]) -> list[DeviceInfo]:
    return [DeviceInfo(None, name, kind, i) for i, (name, kind) in enumerate(kinds)]


def _names(devices: list[DeviceInfo]) -> list[str]:
    return [d.name for d in devices]


def test_discrete_then_integrated_then_virtual_then_cpu_then_other() -> None:
    devices = _devices(("odd", OTHER), ("llvmpipe", CPU), ("virgl", VIRTUAL),
                       ("Intel UHD", INTEGRATED), ("RTX 4070", DISCRETE))
    assert _names(device_order(devices)) == ["RTX 4070", "Intel UHD", "virgl", "llvmpipe",
                                             "odd"]
    chosen, why = explain_choice(devices, None)
    assert chosen.name == "RTX 4070" and choose_device(devices, None) is chosen
    assert why == ("the first discrete GPU (preferred: discrete GPU, integrated GPU, "
                   "virtual GPU, CPU, other)")


def test_the_loaders_order_among_devices_of_one_type() -> None:
    devices = _devices(("llvmpipe", CPU), ("GPU B", DISCRETE), ("GPU A", DISCRETE))
    assert _names(device_order(devices)) == ["GPU B", "GPU A", "llvmpipe"]


def test_a_laptop_takes_the_integrated_gpu_over_lavapipe() -> None:
    devices = _devices(("llvmpipe", CPU), ("AMD Radeon 780M", INTEGRATED))
    chosen, why = explain_choice(devices, None)
    assert chosen.name == "AMD Radeon 780M" and why.startswith("the first integrated GPU")


def test_the_only_device() -> None:
    chosen, why = explain_choice(_devices(("llvmpipe", CPU)), None)
    assert (chosen.name, why) == ("llvmpipe", "the only device (CPU)")


@pytest.mark.parametrize("wanted, name, how", [("2", "llvmpipe", "index"),
                                               ("llvm", "llvmpipe", "name part"),
                                               ("intel", "Intel UHD", "name part")])
def test_a_named_device_overrides_the_order(wanted: str, name: str, how: str) -> None:
    devices = _devices(("RTX 4070", DISCRETE), ("Intel UHD", INTEGRATED), ("llvmpipe", CPU))
    chosen, why = explain_choice(devices, wanted, "VKENGINE_DEVICE")
    assert chosen.name == name
    assert why == f"named by VKENGINE_DEVICE: {how} {wanted}"


def test_a_named_device_that_is_not_there_is_an_error() -> None:
    with pytest.raises(DeviceError, match="no Vulkan device matches"):
        explain_choice(_devices(("llvmpipe", CPU)), "nvidia")


def test_list_devices_shows_order_memory_and_the_choice() -> None:
    env = {k: v for k, v in os.environ.items() if k != "VKENGINE_DEVICE"}
    done = subprocess.run([sys.executable, "-m", "vkengine", "--list-devices"],
                          capture_output=True, text=True, timeout=60, env=env)
    assert done.returncode == 0, done.stderr
    lines = done.stdout.splitlines()
    devices = [line for line in lines if line[:1].isdigit()]
    assert devices, done.stdout
    for line in devices:
        assert ", Vulkan 1." in line and "device-local heap " in line and " GiB" in line
    chosen = [line for line in lines if line.startswith("chosen: ")]
    assert len(chosen) == 1 and chosen[0].startswith("chosen: " + devices[0].split(" (")[0])
    assert lines[-1].startswith("driver: ")


def test_list_devices_says_which_device_is_named() -> None:
    done = subprocess.run([sys.executable, "-m", "vkengine", "--list-devices", "--device",
                           "0"], capture_output=True, text=True, timeout=60)
    assert done.returncode == 0, done.stderr
    assert "named by --device: index 0" in done.stdout
