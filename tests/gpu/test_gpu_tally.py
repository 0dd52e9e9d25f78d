"""Counting where things are made (vkengine/gpu/tally.py).

The gpu layer's creation functions report what they make to a ``Tally``; buffers and
images report their own destruction. ``--stats`` reads a renderer's counts from there
(tests/rendering/test_culling.py::test_stats_count_what_was_created checks them against the Vulkan
calls); here the tally itself, and that the context's tally returns to where it was once
everything made on it is destroyed.
"""

from __future__ import annotations

import threading
from pathlib import Path

import numpy as np
import pytest
from PIL import Image as PILImage

from generator import box, write_model
from vkengine.gpu.tally import Tally

pytestmark = pytest.mark.cpu


def test_a_tally_reports_to_its_parents() -> None:
    root = Tally()
    child = Tally(parent=root)
    grandchild = Tally(parent=child)
    grandchild.add(buffers=2, buffer_bytes=128, images=1, descriptor_sets=3)
    child.add(buffers=1, buffer_bytes=64)
    grandchild.add(buffers=-1, buffer_bytes=-64)
    assert (grandchild.buffers, grandchild.buffer_bytes, grandchild.images,
            grandchild.descriptor_sets) == (1, 64, 1, 3)
    assert (child.buffers, child.buffer_bytes) == (2, 128)
    assert (root.buffers, root.buffer_bytes, root.images, root.descriptor_sets) == (2, 128, 1, 3)
    assert "buffers=2" in repr(root)


def test_a_tally_counts_from_many_threads() -> None:
    root = Tally()
    child = Tally(parent=root)

    def work() -> None:
        for _ in range(2000):
            child.add(buffers=1)
            child.add(buffers=-1)
            child.add(images=1)

    threads = [threading.Thread(target=work) for _ in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert (child.buffers, child.images, root.images) == (0, 8000, 8000)


@pytest.mark.vulkan
def test_buffers_and_images_count_while_alive(gpu) -> None:
    from vkengine.gpu import descriptors as ds
    from vkengine.gpu.image import create_image, create_texture
    from vkengine.gpu.memory import create_buffer, upload_buffer
    from vkengine.gpu.vk import vk

    mine = Tally(parent=gpu.tally)
    before = (gpu.tally.buffers, gpu.tally.buffer_bytes, gpu.tally.images)
    usage = vk.VK_BUFFER_USAGE_STORAGE_BUFFER_BIT
    a = create_buffer(gpu, 64, usage, tally=mine)
    b = upload_buffer(gpu, np.arange(10, dtype=np.float32), usage, tally=mine)
    c = create_buffer(gpu, 100, usage)   # no tally given: the context's
    assert (mine.buffers, mine.buffer_bytes) == (2, 64 + 40)
    assert gpu.tally.buffers == before[0] + 3
    assert gpu.tally.buffer_bytes == before[1] + 64 + 40 + 100
    image = create_image(gpu, 8, 8, vk.VK_FORMAT_R8G8B8A8_UNORM,
                         vk.VK_IMAGE_USAGE_SAMPLED_BIT, tally=mine)
    texture = create_texture(gpu, np.full((4, 4, 4), 255, np.uint8), tally=mine)
    assert mine.images == 2 and gpu.tally.images == before[2] + 2
    assert gpu.tally.buffers == before[0] + 3   # the texture's staging buffer is gone
    pool = ds.create_pool(gpu, 3, {ds.UBO: 3})
    layout = ds.create_layout(gpu, [ds.UBO])
    try:
        ds.allocate_sets(gpu, pool, layout, 3, tally=mine)
        assert mine.descriptor_sets == 3
    finally:
        vk.vkDestroyDescriptorPool(gpu.device, pool, None)
        vk.vkDestroyDescriptorSetLayout(gpu.device, layout, None)
    for thing in (a, b, c, image, texture):
        thing.destroy()
        thing.destroy()   # counted once
    assert (mine.buffers, mine.buffer_bytes, mine.images) == (0, 0, 0)
    assert (gpu.tally.buffers, gpu.tally.buffer_bytes, gpu.tally.images) == before


@pytest.mark.vulkan
def test_a_buffer_that_failed_is_not_counted(gpu, monkeypatch) -> None:
    from vkengine.gpu import memory
    from vkengine.gpu.vk import vk

    def no_memory(*args, **kwargs):
        raise vk.VkErrorOutOfDeviceMemory("on purpose")

    before = gpu.tally.buffers
    monkeypatch.setattr(memory, "allocate", no_memory)
    with pytest.raises(vk.VkErrorOutOfDeviceMemory):
        memory.create_buffer(gpu, 64, vk.VK_BUFFER_USAGE_STORAGE_BUFFER_BIT)
    assert gpu.tally.buffers == before


@pytest.mark.vulkan
def test_a_destroyed_renderer_leaves_the_context_tally_as_it_was(gpu, tmp_path: Path) -> None:
    from vkengine.rendering.offscreen import OffscreenRenderer
    from vkengine.rendering.renderer import RenderOptions
    from vkengine.scene import load_scene

    write_model(tmp_path / "b.3d", box(1.0, 1))
    PILImage.fromarray(np.full((4, 4, 3), 200, dtype=np.uint8)).save(tmp_path / "t.png")
    models = "".join("<model file='b.3d'>" + ("<texture file='t.png'/>" if i % 2 else "")
                     + "</model>" for i in range(80))
    path = tmp_path / "scene.xml"
    path.write_text(
        "<world><window width='64' height='64'/><camera><position x='0' y='20' z='40'/>"
        "<lookAt x='0' y='0' z='0'/></camera><lights><light type='point' posx='0' "
        "posy='9' posz='9'/></lights><group><transform><rotate time='5' x='0' y='1' "
        f"z='0'/></transform><models>{models}</models></group></world>")
    before = (gpu.tally.buffers, gpu.tally.buffer_bytes, gpu.tally.images)
    with OffscreenRenderer(gpu, load_scene(path), 64, 64,
                           RenderOptions(gpu_culling=True, samples=1, axes=True)) as off:
        off.draw(0.0)
        off.draw(0.5, read=True)
        renderer = off.renderer
        stats = renderer.stats()
        # The renderer's own tally reports to the context's: its buffers, the meshes'
        # two, the read-back buffer; images: the colour and depth targets, two textures.
        assert renderer.count.made.parent is gpu.tally
        assert stats.buffers == renderer.count.made.buffers + 2
        assert gpu.tally.buffers == before[0] + stats.buffers + 1
        assert gpu.tally.images == before[2] + 2 + stats.textures
    assert (gpu.tally.buffers, gpu.tally.buffer_bytes, gpu.tally.images) == before
    assert renderer.count.buffers == 0
