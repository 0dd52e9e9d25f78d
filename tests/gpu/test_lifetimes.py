"""One idiom for lifetimes (vkengine/gpu/lifetime.py) and what it guarantees.

The oracle for "nothing was left behind" is the validation layer: it reports every object
still alive at ``vkDestroyDevice``. The first Vulkan test shows that it does (a buffer
leaked on purpose is reported); the others make construction fail half-way at several
places and destroy the device: no message may come.
"""

from __future__ import annotations

from pathlib import Path

import pytest
from helpers.scenes import animated_scene

from vkengine.errors import EngineError
from vkengine.gpu.lifetime import DeletionQueue

pytestmark = pytest.mark.cpu

# -- the queue itself (no GPU) ------------------------------------------------------------


def test_flush_runs_in_reverse_order_once() -> None:
    calls: list[int] = []
    q = DeletionQueue()
    for i in range(4):
        q.push(lambda i=i: calls.append(i))
    assert len(q) == 4
    q.flush()
    q.flush()
    assert calls == [3, 2, 1, 0]
    assert len(q) == 0


def test_adopt_returns_the_object_and_destroys_it() -> None:
    class Thing:
        destroyed = 0

        def destroy(self) -> None:
            self.destroyed += 1

    with DeletionQueue() as q:
        thing = q.adopt(Thing())
        assert thing.destroyed == 0
    assert thing.destroyed == 1


def test_a_failing_destroy_does_not_stop_the_others() -> None:
    calls: list[str] = []
    q = DeletionQueue()
    q.push(lambda: calls.append("first"))
    q.push(lambda: (_ for _ in ()).throw(RuntimeError("second broke")))
    q.push(lambda: calls.append("third"))
    with pytest.raises(RuntimeError, match="second broke"):
        q.flush()
    assert calls == ["third", "first"]


def test_guard_destroys_what_was_built_and_keeps_the_first_error() -> None:
    calls: list[str] = []
    q = DeletionQueue()
    with pytest.raises(ValueError, match="building failed"), q.guard():
        q.push(lambda: calls.append("a"))
        q.push(lambda: calls.append("b"))
        raise ValueError("building failed")
    assert calls == ["b", "a"]
    # On success the guard leaves everything to the owner.
    with q.guard():
        q.push(lambda: calls.append("c"))
    assert len(q) == 1


# -- on the GPU -------------------------------------------------------------------------


@pytest.mark.vulkan
def test_the_validation_layer_reports_a_leak() -> None:
    from vkengine.gpu.context import create_context
    from vkengine.gpu.instance import validation_log
    from vkengine.gpu.memory import create_buffer
    from vkengine.gpu.vk import vk

    ctx, _ = create_context(validation=True)
    create_buffer(ctx, 64, vk.VK_BUFFER_USAGE_STORAGE_BUFFER_BIT)   # never destroyed
    validation_log.echo = False
    try:
        ctx.destroy()
        leaked = list(validation_log.messages)
    finally:
        validation_log.echo = True
        validation_log.clear()
    assert any("VkBuffer" in m for m in leaked), leaked


class Boom(Exception):
    pass


def fail_on_call(monkeypatch: pytest.MonkeyPatch, owner: object, name: str, n: int) -> None:
    """Make the ``n``-th call of ``owner.name`` (from now on) raise ``Boom``."""
    real = getattr(owner, name)
    calls = {"n": 0}

    def wrapper(*args, **kwargs):
        calls["n"] += 1
        if calls["n"] == n:
            raise Boom(f"{name} call {n} failed on purpose")
        return real(*args, **kwargs)

    monkeypatch.setattr(owner, name, wrapper)


def _failure_points():
    from vkengine.gpu import memory
    from vkengine.rendering import culling, frame, offscreen, renderer

    return {
        # in SceneRenderer._build: after the render pass, layouts and first pipeline
        "renderer: reading the meshes": (renderer, "read_named", 1),
        "renderer: the second frame's buffers": (renderer.SceneFrame, "create", 2),
        # in GpuCulling._build: its tables and frames exist, its pipeline does not
        "culling pass: its shader": (culling, "load_shader", 1),
        "renderer: the record step, last of all": (renderer, "PassRecorder", 1),
        # in OffscreenRenderer: the renderer is built, then the targets
        "offscreen: the read-back buffer": (offscreen, "create_buffer", 1),
        "frame loop: the second frame's command buffer": (frame, "CommandBuffer", 2),
        "a buffer's memory": (memory, "allocate", 7),
    }


@pytest.mark.vulkan
@pytest.mark.parametrize("where", list(_failure_points()))
def test_a_failure_mid_construction_leaves_nothing(tmp_path: Path, monkeypatch, where) -> None:
    from vkengine.gpu.context import create_context
    from vkengine.gpu.instance import validation_log
    from vkengine.rendering.offscreen import OffscreenRenderer
    from vkengine.rendering.renderer import RenderOptions
    from vkengine.scene import load_scene

    scene = load_scene(animated_scene(tmp_path))
    ctx, _ = create_context(validation=True)
    try:
        owner, name, n = _failure_points()[where]
        fail_on_call(monkeypatch, owner, name, n)
        with pytest.raises(Boom):
            OffscreenRenderer(ctx, scene, 64, 64, RenderOptions(gpu_culling=True))
        monkeypatch.undo()
        # The same context still renders the scene (nothing half-made is in the way).
        with OffscreenRenderer(ctx, scene, 64, 64, RenderOptions(gpu_culling=True)) as off:
            assert off.renderer.culling is not None
            assert off.draw(0.5, read=True).any()
    finally:
        ctx.destroy()
    assert validation_log.messages == []   # no object outlived its owner


@pytest.mark.vulkan
def test_a_context_that_fails_after_its_device_leaves_nothing(monkeypatch) -> None:
    # Nothing outlives the messenger to report a leaked device or instance: count them.
    from vkengine.gpu.commands import CommandPool
    from vkengine.gpu.context import create_context
    from vkengine.gpu.instance import validation_log
    from vkengine.gpu.vk import vk

    alive = {"device": 0, "instance": 0}
    for kind, create, destroy in (("device", "vkCreateDevice", "vkDestroyDevice"),
                                  ("instance", "vkCreateInstance", "vkDestroyInstance")):
        for name, step in ((create, 1), (destroy, -1)):
            real = getattr(vk, name)

            def counted(*args, _real=real, _kind=kind, _step=step, **kwargs):
                out = _real(*args, **kwargs)
                alive[_kind] += _step
                return out
            monkeypatch.setattr(vk, name, counted)
    fail_on_call(monkeypatch, CommandPool, "create", 1)
    with pytest.raises(Boom):
        create_context(validation=True)
    assert alive == {"device": 0, "instance": 0}
    assert validation_log.messages == []


@pytest.mark.vulkan
def test_destroy_twice_and_after_a_failed_frame(tmp_path: Path) -> None:
    from vkengine.gpu.context import create_context
    from vkengine.rendering.offscreen import OffscreenRenderer
    from vkengine.scene import load_scene

    scene = load_scene(animated_scene(tmp_path, 3))
    ctx, _ = create_context(validation=True)
    try:
        off = OffscreenRenderer(ctx, scene, 64, 64)
        off.draw(0.0)
        off.destroy()
        off.destroy()
        assert len(off.deletions) == 0
        assert len(off.renderer.deletions) == 0
    finally:
        ctx.destroy()
    ctx.destroy()   # idempotent too


@pytest.mark.vulkan
def test_engine_errors_mid_construction_are_one_line(tmp_path: Path) -> None:
    from vkengine.gpu.context import create_context
    from vkengine.rendering.offscreen import OffscreenRenderer
    from vkengine.scene import load_scene

    path = animated_scene(tmp_path, 2)
    (tmp_path / "b.3d").write_text("not a model\n")
    scene = load_scene(path)
    ctx, _ = create_context(validation=True)
    try:
        with pytest.raises(EngineError) as err:
            OffscreenRenderer(ctx, scene, 64, 64)
        assert "\n" not in str(err.value) and "b.3d" in str(err.value)
    finally:
        ctx.destroy()
