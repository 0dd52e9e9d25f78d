"""The swapchain's image count: the default and the ``VKENGINE_SWAPCHAIN_IMAGES`` knob.

The knob exists so that ``benchmarks/bench_window.py --images`` can measure the present's
cost per image count; a count outside the surface's range is clamped, never an error.
"""

from __future__ import annotations

from collections.abc import Iterator

import pytest

from vkengine.gpu.context import create_context
from vkengine.gpu.swapchain import (
    IMAGES_VAR,
    SwapchainFns,
    create_swapchain,
    surface_extent,
    surface_format,
)
from vkengine.gpu.vk import ffi, vk

# Windows on an X server of the module's own, with a Vulkan surface each.
pytestmark = [pytest.mark.vulkan, pytest.mark.window]


@pytest.fixture(scope="module")
def present_display() -> Iterator[str]:
    """An Xvfb of this module's own, with a small screen."""
    from helpers.xvfb import xvfb_fixture

    yield from xvfb_fixture(screen="256x256x24")


@pytest.fixture
def surface(present_display: str, monkeypatch: pytest.MonkeyPatch) -> Iterator[tuple]:
    """(context, surface) for a hidden 64x64 GLFW window on a private Xvfb."""
    import glfw

    from vkengine.gpu import driver

    xdisplay = present_display
    monkeypatch.setenv("DISPLAY", xdisplay)
    driver.select()   # as the window does, before GLFW's first loader scan
    assert glfw.init(), f"glfw.init() failed on {xdisplay}: {glfw.get_error()}"
    glfw.window_hint(glfw.CLIENT_API, glfw.NO_API)
    glfw.window_hint(glfw.VISIBLE, glfw.FALSE)
    window = glfw.create_window(64, 64, "test_present", None, None)

    def make(instance: object) -> object:
        out = ffi.new("VkSurfaceKHR*")
        assert glfw.create_window_surface(instance, window, None, out) == 0
        return out[0]

    ctx, surf = create_context(validation=True,
                               instance_extensions=glfw.get_required_instance_extensions(),
                               surface_factory=make)
    try:
        yield ctx, surf
    finally:
        vk.vkGetInstanceProcAddr(ctx.instance, "vkDestroySurfaceKHR")(ctx.instance, surf, None)
        ctx.destroy()
        glfw.destroy_window(window)
        glfw.terminate()


@pytest.mark.parametrize("wanted", ["", "5", "1"])
def test_image_count(surface: tuple, wanted: str, monkeypatch: pytest.MonkeyPatch) -> None:
    ctx, surf = surface
    monkeypatch.setenv(IMAGES_VAR, wanted)
    caps, _, _ = surface_extent(ctx, surf)
    low, high = caps.minImageCount, caps.maxImageCount or 64
    expected = {"": low + 1, "5": 5, "1": low}[wanted]  # 1 is below any surface's minimum
    sc = create_swapchain(ctx, SwapchainFns.load(ctx), surf, surface_format(ctx, surf),
                          64, 64, "immediate")
    try:
        assert len(sc.images) == min(max(expected, low), high)
    finally:
        sc.destroy()
