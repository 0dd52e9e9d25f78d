"""Per-frame state (vkengine/rendering/frame.py) and the checked frame loop.

One ``FrameData`` per frame in flight holds its fence, command buffer, semaphores and (once
drawn) the renderer's and the culling pass's buffers for it; ``FRAMES_IN_FLIGHT`` is the
only count. A fence that times out or a device that is lost is a one-line ``VulkanError``,
never a reset and re-record of a command buffer the GPU may still hold.
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest
from helpers.scenes import animated_scene

from vkengine.errors import EngineError
from vkengine.gpu.vk import VulkanError, check, result_name, vk

pytestmark = pytest.mark.cpu

ROOT = Path(__file__).resolve().parents[2]


@pytest.mark.vulkan
def test_check_names_the_result_and_the_call() -> None:
    assert check(vk.VK_SUCCESS, "vkQueueSubmit") == vk.VK_SUCCESS
    assert check(vk.VK_SUBOPTIMAL_KHR, "present", (0, vk.VK_SUBOPTIMAL_KHR)) > 0
    with pytest.raises(VulkanError) as err:
        check(vk.VK_ERROR_DEVICE_LOST, "vkQueueSubmit (frame 1 of 2)")
    assert str(err.value) == ("vkQueueSubmit (frame 1 of 2) failed: VK_ERROR_DEVICE_LOST "
                              "(the GPU device was lost (a driver crash or reset))")
    assert isinstance(err.value, EngineError) and err.value.result == vk.VK_ERROR_DEVICE_LOST
    with pytest.raises(VulkanError, match=r"^x failed: VK_TIMEOUT "):
        check(vk.VK_TIMEOUT, "x")
    assert result_name(vk.VK_ERROR_OUT_OF_DATE_KHR) == "VK_ERROR_OUT_OF_DATE_KHR"
    assert result_name(12345) == "VkResult 12345"


def test_the_number_of_frames_is_defined_once() -> None:
    # No module sets a frame or slot count of its own (SLOTS = 2, slots=2 were two).
    pattern = re.compile(r"\b(SLOTS|slots|frames_in_flight)\s*=\s*\d|FrameLoop\([^)]*\d")
    found = [f"{p.relative_to(ROOT)}:{i}" for p in (ROOT / "vkengine").rglob("*.py")
             for i, line in enumerate(p.read_text().splitlines(), 1) if pattern.search(line)]
    assert found == []
    defined = [p.name for p in (ROOT / "vkengine").rglob("*.py")
               if re.search(r"^FRAMES_IN_FLIGHT\s*=", p.read_text(), re.M)]
    assert defined == ["frame.py"]


@pytest.fixture(scope="module")
def ctx():
    from vkengine.gpu.context import create_context

    c, _ = create_context(validation=True)
    yield c
    c.destroy()


@pytest.mark.vulkan
def test_each_frame_holds_its_own_state(ctx, tmp_path: Path) -> None:
    from vkengine.rendering.frame import FRAMES_IN_FLIGHT
    from vkengine.rendering.offscreen import OffscreenRenderer
    from vkengine.rendering.renderer import RenderOptions
    from vkengine.scene import load_scene

    scene = load_scene(animated_scene(tmp_path))
    with OffscreenRenderer(ctx, scene, 64, 64, RenderOptions(gpu_culling=True)) as off:
        frames = off.loop.frames
        assert len(frames) == len(off.renderer.slots) == FRAMES_IN_FLIGHT
        for i in range(FRAMES_IN_FLIGHT):
            off.draw(i * 0.1)
        off.finish()
        parts = [f.scene for f in frames]
        assert [f.index for f in frames] == list(range(FRAMES_IN_FLIGHT))
        assert parts == off.renderer.slots and all(p.cull is not None for p in parts)
        handles = [(f.fence.handle, f.commands.handle, p.uniforms.handle, p.draws.handle,
                    p.lights.handle, p.cull.input.handle)
                   for f, p in zip(frames, parts, strict=True)]
        flat = [h for row in handles for h in row]
        assert len({int(vk.ffi.cast("uintptr_t", h)) for h in flat}) == len(flat)
        assert not any(f.in_flight for f in frames)   # finish() waited for every one


@pytest.mark.vulkan
def test_window_frames_have_semaphores_and_present_infos(ctx) -> None:
    from vkengine.rendering.frame import FrameLoop

    swapchain = vk.ffi.new("VkSwapchainKHR[1]")
    with FrameLoop(ctx, present=True, swapchain=swapchain) as loop:
        for frame in loop.frames:
            assert frame.submit.pWaitSemaphores[0] == frame.image_ready.handle
            assert frame.present.pSwapchains == swapchain
            assert frame.present.pImageIndices == frame.image_index
            assert frame.submit.pCommandBuffers[0] == frame.commands.handle
    assert loop.frames == []


@pytest.mark.vulkan
def test_a_fence_that_times_out_is_one_line_and_nothing_is_re_recorded(ctx) -> None:
    from vkengine.rendering.frame import FrameLoop

    with FrameLoop(ctx, timeout_ns=50_000_000) as loop:
        frame = loop.current
        begun = []
        real_begin = frame.commands.begin
        frame.commands.begin = lambda: begun.append(1) or real_begin()
        # A submission the GPU never finishes: its fence reset, never to be signalled.
        frame.fence.reset()
        frame.in_flight = True
        with pytest.raises(VulkanError) as err:
            loop.start(frame)
        assert str(err.value) == ("vkWaitForFences (frame 0 of 2) failed: VK_TIMEOUT (the GPU "
                                  "did not finish in time)")
        assert begun == []                 # the command buffer was left alone
        assert not frame.in_flight         # and nothing waits for it again (no hang)


class LostDevice:
    """``vulkan.lib`` whose ``vkQueueSubmit`` reports a lost device."""

    def __init__(self, real: object) -> None:
        self._real = real

    def __getattr__(self, name: str) -> object:
        return getattr(self._real, name)

    def vkQueueSubmit(self, *args: object) -> int:
        return vk.VK_ERROR_DEVICE_LOST


@pytest.mark.vulkan
def test_a_lost_device_at_submit_is_one_line(ctx, tmp_path: Path, monkeypatch) -> None:
    from vkengine.rendering import frame as frame_module
    from vkengine.rendering.offscreen import OffscreenRenderer
    from vkengine.scene import load_scene

    scene = load_scene(animated_scene(tmp_path, 3))
    with OffscreenRenderer(ctx, scene, 64, 64) as off:
        monkeypatch.setattr(frame_module, "lib", LostDevice(frame_module.lib))
        with pytest.raises(VulkanError) as err:
            off.draw(0.0, read=True)
        assert str(err.value) == ("vkQueueSubmit (frame 0 of 2) failed: VK_ERROR_DEVICE_LOST "
                                  "(the GPU device was lost (a driver crash or reset))")
        assert not off.loop.current.in_flight
        monkeypatch.undo()
        # Never submitted, so the frame is recorded again and drawn, without waiting.
        assert off.draw(0.0, read=True).any()


@pytest.mark.vulkan
@pytest.mark.window
@pytest.mark.parametrize("path", ["wsi", "shm"])
def test_a_window_frame_holds_all_its_parts(tmp_path: Path, xdisplay: str, monkeypatch,
                                            path: str) -> None:
    # The window's frames: fence, command buffer, with the Vulkan swapchain an image
    # semaphore and present info, and once drawn the renderer's, the culling pass's and
    # the overlay's buffers, each its own.
    from vkengine.rendering.frame import FRAMES_IN_FLIGHT
    from vkengine.rendering.renderer import RenderOptions
    from vkengine.scene import load_scene
    from vkengine.window import WindowApp, WindowOptions

    monkeypatch.setenv("DISPLAY", xdisplay)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    monkeypatch.setenv("VKENGINE_PRESENT", path)
    scene = load_scene(animated_scene(tmp_path))
    with WindowApp(scene, RenderOptions(gpu_culling=True),
                   WindowOptions(size=(96, 96), present="immediate", overlay_seconds=60.0,
                                 visible=False)) as app:
        for _ in range(2 * FRAMES_IN_FLIGHT):
            assert app.draw_frame()
        app.loop.wait_all()
        frames = app.loop.frames
        assert len(frames) == FRAMES_IN_FLIGHT
        assert [f.scene for f in frames] == app.renderer.slots
        handles = [h for f in frames for h in (
            f.fence.handle, f.commands.handle, f.scene.draws.handle,
            f.scene.cull.input.handle, f.overlay.buffer.handle)]
        if path == "wsi":
            handles += [f.image_ready.handle for f in frames]
            assert len({id(f.present) for f in frames}) == FRAMES_IN_FLIGHT
        else:   # shared memory: no semaphores, nothing for vkQueuePresentKHR
            assert all(f.image_ready is None and f.present is None for f in frames)
        assert len({int(vk.ffi.cast("uintptr_t", h)) for h in handles}) == len(handles)
