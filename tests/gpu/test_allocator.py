"""The GPU memory allocator (vkengine/gpu/allocator.py).

The sub-allocator's bookkeeping is tested without Vulkan, with stand-in memory; each test
names in a comment the change to the allocator it catches (tried by hand). The Vulkan
tests render on lavapipe under the validation layer: a 10,000-model scene within a forced
limit of memory objects, the demo and a reference scene within a few dozen, and the
flush/invalidate path on memory taken as non-coherent.
"""

from __future__ import annotations

import pytest

from vkengine.errors import DeviceError
from vkengine.gpu.suballocator import (
    DEVICE_LOCAL,
    HOST_CACHED,
    HOST_COHERENT,
    HOST_VISIBLE,
    LINEAR,
    MAX_ALLOCATIONS_VAR,
    OPTIMAL,
    MiB,
    SubAllocator,
    atom_range,
    max_allocations,
    memory_type_for,
)

pytestmark = pytest.mark.vulkan

UMA = [(DEVICE_LOCAL | HOST_VISIBLE | HOST_COHERENT | HOST_CACHED, 0)]   # lavapipe's one


class FakeMemory:
    """new_memory/free_memory for a SubAllocator: numbered stand-ins, calls recorded."""

    def __init__(self) -> None:
        self.made: list[tuple[int, int, object]] = []
        self.freed: list[object] = []
        self.live = 0
        self.peak = 0

    def new(self, memory_type: int, size: int, dedicated: object) -> tuple[object, object]:
        self.made.append((memory_type, size, dedicated))
        self.live += 1
        self.peak = max(self.peak, self.live)
        return len(self.made), None

    def free(self, block: object) -> None:
        self.freed.append(block)
        self.live -= 1


def sub(types: list[tuple[int, int]] | None = None, heaps: tuple[int, ...] = (1 << 34,),
        **kw: object) -> tuple[SubAllocator, FakeMemory]:
    mem = FakeMemory()
    return SubAllocator(types or UMA, list(heaps), mem.new, mem.free, **kw), mem


# -- placement ------------------------------------------------------------------------------

def test_offsets_respect_each_requests_alignment() -> None:
    # Catches: find() without align_up (start = the free segment's offset).
    a, _ = sub()
    first = a.allocate(10, 1, 0)
    second = a.allocate(100, 256, 0)
    third = a.allocate(8, 64, 0)
    assert (first.offset, second.offset) == (0, 256)
    assert third.offset == 64                # in the hole before the second, aligned


def test_linear_and_optimal_neighbours_do_not_share_a_granularity_page() -> None:
    # Catches: dropping the previous-neighbour bump (the image lands at 112).
    a, _ = sub(granularity=1024)
    buf = a.allocate(100, 16, 0, LINEAR)
    img = a.allocate(100, 16, 0, OPTIMAL)
    assert buf.offset == 0 and img.offset == 1024
    same_kind = a.allocate(100, 16, 0, OPTIMAL)
    assert same_kind.offset == 1136          # same kind: may share the page
    beside = a.allocate(100, 16, 0, LINEAR)  # beside the buffer, off the image's page
    assert beside.offset == 112
    after = a.allocate(900, 16, 0, LINEAR)   # after an image: on the next page
    assert after.offset == 2048


def test_a_hole_before_an_image_takes_no_linear_range_on_its_page() -> None:
    # Catches: dropping the next-neighbour check (the buffer lands at 2048, in the hole
    # between two images but on the second one's page, 2500 .. 2600).
    a, _ = sub(granularity=1024)
    a.allocate(1500, 16, 0, OPTIMAL)         # 0 .. 1500
    hole = a.allocate(1000, 4, 0, OPTIMAL)   # 1500 .. 2500
    a.allocate(100, 4, 0, OPTIMAL)           # 2500 .. 2600
    a.free(hole)
    lin = a.allocate(100, 16, 0, LINEAR)
    assert lin.offset == 3072, lin.offset


def test_freed_ranges_merge_and_are_reused() -> None:
    # Catches: release() not merging with the next free segment (first order) or with the
    # previous one (second order): the 2000-byte request then goes past the third range.
    for order in ((0, 1), (1, 0)):
        a, mem = sub()
        parts = [a.allocate(1000, 1, 0) for _ in range(3)]
        assert [p.offset for p in parts] == [0, 1000, 2000]
        for i in order:
            a.free(parts[i])
        again = a.allocate(2000, 1, 0)
        assert again.offset == 0, order
        assert len(mem.made) == 1


def test_best_fit_takes_the_smallest_hole() -> None:
    # Catches: first fit instead of best fit (the 100-byte request lands at 0).
    a, _ = sub()
    big, _sep, small, _end = (a.allocate(n, 1, 0) for n in (5000, 10, 200, 10))
    a.free(big)
    a.free(small)
    assert a.allocate(100, 1, 0).offset == 5010


# -- blocks -----------------------------------------------------------------------------------

def test_an_empty_block_is_released_but_one_is_kept_until_trim() -> None:
    # Catches: never releasing empty blocks (two stay), releasing the kept one too (none
    # stays before trim), and trim() doing nothing.
    a, mem = sub(block_size=4 * MiB)
    parts = [a.allocate(MiB + 1, 1, 0) for _ in range(6)]   # three a block: two blocks
    assert len(mem.made) == 2 and a.objects == 2
    for p in parts:
        a.free(p)
    assert a.objects == 1 and len(mem.freed) == 1
    assert a.stats().bytes_in_use == 0
    a.allocate(10, 1, 0)                     # the kept block serves the next request
    assert len(mem.made) == 2
    a.trim()
    assert a.objects == 1                    # not empty: kept
    a2, mem2 = sub(block_size=4 * MiB)
    a2.free(a2.allocate(10, 1, 0))
    a2.trim()
    assert a2.objects == 0 and len(mem2.freed) == 1


def test_a_big_request_gets_a_block_of_its_own() -> None:
    # Catches: no own block for requests over half a block (it would share a 64 MiB one)
    # and an own block kept after its one allocation is freed.
    a, mem = sub(block_size=8 * MiB)
    small = a.allocate(1000, 1, 0)
    big = a.allocate(5 * MiB, 1, 0)
    assert big.block is not small.block and big.block.size == 5 * MiB and big.offset == 0
    assert mem.made[1][1] == 5 * MiB
    a.free(big)
    assert a.objects == 1 and mem.freed == [big.block]


def test_small_heaps_get_smaller_blocks() -> None:
    # Catches: the 64 MiB default used on a 256 MiB heap (an eighth of it is 32 MiB).
    a, mem = sub(types=[(DEVICE_LOCAL, 0), (HOST_VISIBLE | HOST_COHERENT, 1)],
                 heaps=(256 * MiB, 1 << 34))
    a.allocate(100, 1, 0)
    a.allocate(100, 1, 1)
    assert [size for _t, size, _d in mem.made] == [32 * MiB, 64 * MiB]


def test_dedicated_memory_where_preferred_or_required() -> None:
    # Catches: ignoring the dedicated request (it would share the block), honouring
    # "prefers" at half the limit (a third object), and refusing "requires" there.
    a, mem = sub(max_objects=4)
    one = a.allocate(4096, 256, 0, OPTIMAL, dedicated=("image", "handle"))
    assert one.block.own and mem.made[0] == (0, 4096, ("image", "handle"))
    a.allocate(10, 1, 0)                     # objects: 2 = half the limit
    shared = a.allocate(4096, 256, 0, OPTIMAL, dedicated=("image", "other"))
    assert not shared.block.own and a.objects == 2
    must = a.allocate(4096, 256, 0, OPTIMAL, dedicated=("image", "third"),
                      requires_dedicated=True)
    assert must.block.own and a.objects == 3


# -- the limit on memory objects ----------------------------------------------------------

def test_a_forced_limit_is_kept_with_bigger_blocks() -> None:
    # Catches: no check of the limit (objects pass 4), and blocks not growing past half
    # the limit (1 MiB blocks run out of objects: DeviceError after four).
    a, mem = sub(max_objects=4, block_size=MiB)
    parts = [a.allocate(300 * 1024, 16, 0) for _ in range(20)]   # 4 x 1 MiB hold 12
    assert mem.peak <= 4 and a.objects <= 4
    assert len({id(p.block) for p in parts}) <= 4
    sizes = [size for _t, size, _d in mem.made]
    assert sizes == sorted(sizes) and sizes[-1] > MiB


def test_the_limit_is_a_one_line_error_when_truly_impossible() -> None:
    # Catches: going past the limit (a third block would be made).
    a, mem = sub(max_objects=2, heaps=(2 * MiB,), block_size=MiB)
    a.allocate(MiB, 1, 0, dedicated=("buffer", 1), requires_dedicated=True)
    a.allocate(MiB, 1, 0, dedicated=("buffer", 2), requires_dedicated=True)
    with pytest.raises(DeviceError) as err:
        a.allocate(100, 1, 0)
    text = str(err.value)
    assert "\n" not in text and "2 memory objects" in text and MAX_ALLOCATIONS_VAR in text
    assert mem.peak == 2


def test_the_environment_lowers_the_limit_never_raises_it() -> None:
    # Catches: the variable ignored, or taken even above the device's limit.
    assert max_allocations(4096, {MAX_ALLOCATIONS_VAR: "64"}) == 64
    assert max_allocations(100, {MAX_ALLOCATIONS_VAR: "5000"}) == 100
    assert max_allocations(4096, {MAX_ALLOCATIONS_VAR: "many"}) == 4096
    assert max_allocations(4096, {MAX_ALLOCATIONS_VAR: "0"}) == 4096
    assert max_allocations(4096, {}) == 4096


# -- host access and memory types --------------------------------------------------------------

def test_flushed_ranges_are_whole_atoms_clamped_to_the_block() -> None:
    # Catches: no rounding to nonCoherentAtomSize, and no clamp at the block's end.
    assert atom_range(100, 10, 64, 1 << 20) == (64, 64)
    assert atom_range(128, 64, 64, 1 << 20) == (128, 64)
    assert atom_range(990, 10, 64, 1000) == (960, 40)
    assert atom_range(0, 1000, 256, 1000) == (0, 1000)


def test_memory_types_per_use() -> None:
    # Catches: a use's tiers in the wrong order. A discrete GPU's table (NVIDIA-like):
    # 0 device, 1 host coherent, 2 host coherent cached, 3 BAR (device + host coherent).
    table = [(DEVICE_LOCAL, 0), (HOST_VISIBLE | HOST_COHERENT, 1),
             (HOST_VISIBLE | HOST_COHERENT | HOST_CACHED, 1),
             (DEVICE_LOCAL | HOST_VISIBLE | HOST_COHERENT, 2)]
    every = 0b1111
    assert memory_type_for(table, every, "device") == 0
    assert memory_type_for(table, every, "upload") == 1
    assert memory_type_for(table, every, "stream") == 3
    assert memory_type_for(table, every, "readback") == 2
    assert memory_type_for(table, 0b0110, "stream") == 1
    # Resizable BAR listed first (AMD-like): device memory still the one the host can't see.
    rebar = [(DEVICE_LOCAL | HOST_VISIBLE | HOST_COHERENT, 0), (DEVICE_LOCAL, 0)]
    assert memory_type_for(rebar, 0b11, "device") == 1
    for use in ("device", "upload", "stream", "readback"):
        assert memory_type_for(UMA, 1, use) == 0
    with pytest.raises(DeviceError) as err:
        memory_type_for(table, 0b0001, "readback")
    assert "\n" not in str(err.value)


# -- on lavapipe ------------------------------------------------------------------------------

def _count_memory(monkeypatch: pytest.MonkeyPatch) -> dict[str, int]:
    """Count live VkDeviceMemory objects (and the peak) through the binding's wrappers."""
    from vkengine.gpu.vk import vk

    count = {"live": 0, "peak": 0}
    real_alloc, real_free = vk.vkAllocateMemory, vk.vkFreeMemory

    def alloc(*args: object) -> object:
        out = real_alloc(*args)
        count["live"] += 1
        count["peak"] = max(count["peak"], count["live"])
        return out

    def free(device: object, memory: object, allocator: object) -> None:
        count["live"] -= memory is not None
        real_free(device, memory, allocator)

    monkeypatch.setattr(vk, "vkAllocateMemory", alloc)
    monkeypatch.setattr(vk, "vkFreeMemory", free)
    return count


def _many_models_scene(tmp_path, count: int = 10_000):
    import numpy as np
    from PIL import Image

    from generator import box, plane, sphere, write_model

    for name, mesh in (("s.3d", sphere(1, 8, 6)), ("b.3d", box(1, 1)), ("p.3d", plane(1, 2))):
        write_model(tmp_path / name, mesh)
    for i in range(6):
        Image.fromarray(np.full((16, 16, 3), (40 * i, 255 - 30 * i, 90), np.uint8)).save(
            tmp_path / f"t{i}.png")
    models = []
    for i in range(count):
        tex = f"<texture file='t{i % 6}.png'/>" if i % 3 else ""
        models.append(f"<group><transform><translate x='{(i % 100 - 50) * 2}' y='0' "
                      f"z='{(i // 100 - 50) * 2}'/></transform><models><model "
                      f"file='{('s.3d', 'b.3d', 'p.3d')[i % 3]}'>{tex}</model></models></group>")
    path = tmp_path / "scene.xml"
    path.write_text(
        "<world><window width='128' height='128'/><camera><position x='0' y='120' z='160'/>"
        "<lookAt x='0' y='0' z='0'/><up x='0' y='1' z='0'/><projection fov='60' near='1' "
        "far='1000'/></camera><lights><light type='directional' dirx='1' diry='1' dirz='1'/>"
        "</lights><group>" + "".join(models) + "</group></world>")
    return path


@pytest.mark.parametrize("limit", [64, 2])
def test_ten_thousand_models_within_a_forced_limit(tmp_path, monkeypatch, limit: int) -> None:
    from vkengine.gpu.context import create_context
    from vkengine.rendering.offscreen import OffscreenRenderer
    from vkengine.scene import load_scene

    scene = load_scene(_many_models_scene(tmp_path))
    monkeypatch.setenv(MAX_ALLOCATIONS_VAR, str(limit))
    count = _count_memory(monkeypatch)
    ctx, _ = create_context(validation=True)
    try:
        assert ctx.allocator.max_objects == limit
        with OffscreenRenderer(ctx, scene, 128, 128) as off:
            px = off.draw(0.0, read=True)
            assert px is not None and px[..., :3].any()
            stats = ctx.allocator.stats()
            assert stats.memory_objects <= limit and stats.bytes_in_use > 0
            lines = off.renderer.stats().lines()
            assert f"memory objects: {stats.memory_objects}" in lines, lines
        assert count["peak"] <= limit
    finally:
        ctx.destroy()
    assert count["live"] == 0


def test_the_demo_and_a_reference_scene_use_a_few_dozen_memory_objects(
        tmp_path, monkeypatch, reference) -> None:
    from helpers.reference import prepare_scene

    from vkengine.commands import demo
    from vkengine.commands.cli import main

    count = _count_memory(monkeypatch)
    assert demo.main(["--offscreen", "-o", str(tmp_path / "demo.png"), "--size",
                      "320x180"]) == 0
    assert 1 <= count["peak"] <= 36, count
    count["peak"] = 0
    xml = prepare_scene(reference / "phase4" / "test_4_6.xml", tmp_path / "ref")
    assert main([str(xml), "-o", str(tmp_path / "ref.png")]) == 0
    assert 1 <= count["peak"] <= 36, count
    assert count["live"] == 0


def test_memory_taken_as_non_coherent_is_flushed_and_invalidated(tmp_path,
                                                                  monkeypatch) -> None:
    # Every block is treated as lacking HOST_COHERENT: each write is flushed and each
    # read-back invalidated, and the layer checks the ranges. Catches: ranges not rounded
    # to nonCoherentAtomSize (the layer), Buffer.write not flushing, a readback buffer's
    # view() not invalidating. The picture is the one coherent memory gives.
    import numpy as np
    from helpers.scenes import colour, model, scene_file

    from vkengine.gpu import suballocator
    from vkengine.gpu.context import create_context
    from vkengine.gpu.memory import create_buffer
    from vkengine.gpu.vk import vk
    from vkengine.rendering.offscreen import OffscreenRenderer
    from vkengine.scene import load_scene

    scene = load_scene(scene_file(tmp_path, model("sphere.3d", colour()) + model("box.3d"),
                                  '<light type="point" posx="2" posy="3" posz="3"/>', 48))
    pictures = []
    flushed: list[int] = []
    invalidated: list[int] = []
    real_flush, real_invalidate = vk.vkFlushMappedMemoryRanges, vk.vkInvalidateMappedMemoryRanges
    monkeypatch.setattr(vk, "vkFlushMappedMemoryRanges",
                        lambda d, n, r: (flushed.append(n), real_flush(d, n, r)))
    monkeypatch.setattr(vk, "vkInvalidateMappedMemoryRanges",
                        lambda d, n, r: (invalidated.append(n), real_invalidate(d, n, r)))
    for coherent in (True, False):
        if not coherent:
            monkeypatch.setattr(suballocator, "HOST_COHERENT", 0)
        ctx, _ = create_context(validation=True)
        try:
            flushed.clear()
            invalidated.clear()
            with create_buffer(ctx, 1000, vk.VK_BUFFER_USAGE_STORAGE_BUFFER_BIT) as odd:
                odd.write(np.arange(7, dtype=np.uint8), offset=61)
                assert list(odd.view()[61:68]) == list(range(7))
            assert bool(flushed) is not coherent
            with OffscreenRenderer(ctx, scene, 48, 48) as off:
                pictures.append(off.draw(0.0, read=True))
            assert bool(invalidated) is not coherent
        finally:
            ctx.destroy()
    assert np.array_equal(pictures[0], pictures[1])
