"""Portability (MoltenVK) and the validation layer's extra checks, decided at instance and
device creation (gpu/instance.py, gpu/device.py).

The decisions are pure functions, tested here with made-up extension lists (no Mac needed);
on lavapipe the instance is created with them, the layer silent, and synchronization
validation is shown to be on (a deliberate hazard is reported).
"""

from __future__ import annotations

import pytest

from vkengine.errors import DeviceError
from vkengine.gpu.device import PORTABILITY_SUBSET, required_extensions
from vkengine.gpu.instance import (
    API_VERSION,
    DEBUG_UTILS,
    ENUMERATE_PORTABILITY,
    FEATURES_VAR,
    PORTABILITY_ENUMERATION,
    PROPERTIES2,
    instance_choice,
    validation_features,
)

pytestmark = pytest.mark.cpu

V1_0 = 1 << 22
V1_1 = (1 << 22) | (1 << 12)
SURFACE = ["VK_KHR_surface", "VK_EXT_metal_surface"]


def test_portability_enumeration_is_enabled_with_its_flag_where_offered() -> None:
    # A macOS loader with MoltenVK: portability drivers are listed only with the flag.
    exts, flags = instance_choice([*SURFACE, PORTABILITY_ENUMERATION, PROPERTIES2],
                                  API_VERSION, SURFACE)
    assert exts == [*SURFACE, PORTABILITY_ENUMERATION]
    assert flags == ENUMERATE_PORTABILITY == 0x1


def test_no_portability_enumeration_without_the_loader_offering_it() -> None:
    # An older loader (before 1.3.216) does not know the extension: asking would fail.
    exts, flags = instance_choice(SURFACE, API_VERSION, SURFACE)
    assert (exts, flags) == (SURFACE, 0)


def test_properties2_only_on_an_instance_older_than_1_1() -> None:
    offered = [PORTABILITY_ENUMERATION, PROPERTIES2]
    assert instance_choice(offered, V1_0) == ([PORTABILITY_ENUMERATION, PROPERTIES2], 1)
    assert instance_choice(offered, V1_1) == ([PORTABILITY_ENUMERATION], 1)
    assert instance_choice([PORTABILITY_ENUMERATION], V1_0) == ([PORTABILITY_ENUMERATION], 1)


def test_wanted_extensions_keep_their_order_and_are_not_repeated() -> None:
    wanted = ["VK_KHR_surface", "VK_KHR_xcb_surface", PORTABILITY_ENUMERATION]
    exts, _ = instance_choice([PORTABILITY_ENUMERATION], V1_1, wanted)
    assert exts == wanted


def test_portability_subset_is_enabled_where_the_device_offers_it() -> None:
    moltenvk = {"VK_KHR_swapchain", PORTABILITY_SUBSET, "VK_EXT_line_rasterization"}
    assert required_extensions(moltenvk, ["VK_KHR_swapchain"]) == ["VK_KHR_swapchain",
                                                                    PORTABILITY_SUBSET]
    assert required_extensions(moltenvk, [PORTABILITY_SUBSET]) == [PORTABILITY_SUBSET]
    lavapipe = {"VK_KHR_swapchain", "VK_EXT_line_rasterization"}
    assert required_extensions(lavapipe, ["VK_KHR_swapchain"]) == ["VK_KHR_swapchain"]
    assert required_extensions(lavapipe, []) == []


@pytest.mark.parametrize("value, wanted", [("", []), ("sync", [4]), ("best-practices", [2]),
                                           ("sync,best-practices", [4, 2]),
                                           (" SYNC  sync ", [4])])
def test_validation_features_words(value: str, wanted: list[int]) -> None:
    assert validation_features(value) == wanted


def test_an_unknown_validation_feature_is_one_line() -> None:
    with pytest.raises(DeviceError) as err:
        validation_features("sync,gpu")
    assert str(err.value) == (f"{FEATURES_VAR}='sync,gpu': 'gpu' is not one of "
                              "sync, best-practices")


def test_the_tests_run_with_synchronization_validation() -> None:
    import os

    assert os.environ[FEATURES_VAR] == "" or "sync" in os.environ[FEATURES_VAR].split(",")


@pytest.mark.vulkan
def test_the_instance_is_created_with_the_loaders_choice_and_the_layer_silent() -> None:
    from vkengine.gpu import instance as inst
    from vkengine.gpu.context import create_context
    from vkengine.gpu.instance import validation_log
    from vkengine.gpu.vk import vk

    offered = inst._instance_extensions()
    exts, flags = instance_choice(offered, min(inst._instance_version(), API_VERSION))
    # Debian 12's loader (1.3.239) offers portability enumeration: lavapipe is still found.
    assert (PORTABILITY_ENUMERATION in exts) == (PORTABILITY_ENUMERATION in offered)
    assert flags == (ENUMERATE_PORTABILITY if PORTABILITY_ENUMERATION in offered else 0)
    ctx, _ = create_context(validation=True)
    try:
        assert ctx.info.name
        assert PORTABILITY_SUBSET not in ctx.extensions   # lavapipe is no portability driver
        assert DEBUG_UTILS in {inst.text_of(e.extensionName) for e in
                               vk.vkEnumerateInstanceExtensionProperties(None)}
    finally:
        ctx.destroy()
    assert validation_log.messages == []


@pytest.mark.vulkan
def test_synchronization_validation_reports_a_hazard(monkeypatch: pytest.MonkeyPatch) -> None:
    """The check the sync setting relies on: two writes with no barrier between them."""
    from vkengine.gpu.context import create_context
    from vkengine.gpu.instance import validation_log
    from vkengine.gpu.memory import create_buffer
    from vkengine.gpu.vk import vk

    monkeypatch.setenv(FEATURES_VAR, "sync")
    ctx, _ = create_context(validation=True)
    validation_log.echo = False
    try:
        buf = create_buffer(ctx, 256, vk.VK_BUFFER_USAGE_TRANSFER_DST_BIT)
        try:
            def record(cmd: object) -> None:
                vk.vkCmdFillBuffer(cmd, buf.handle, 0, 256, 1)
                vk.vkCmdFillBuffer(cmd, buf.handle, 0, 256, 2)

            ctx.submit_once(record)
        finally:
            buf.destroy()
        assert any("SYNC-HAZARD-WRITE-AFTER-WRITE" in m for m in validation_log.messages), \
            validation_log.messages
    finally:
        validation_log.echo = True
        validation_log.clear()
        ctx.destroy()
