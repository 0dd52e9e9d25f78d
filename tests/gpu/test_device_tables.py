"""Every device-dependent choice against real drivers' tables (tests/data/devices/): no GPU.

The engine is developed on lavapipe, which has every feature and all memory host-visible and
coherent; students run it on NVIDIA, AMD, Intel, Apple (MoltenVK) and Arm Mali. Each table
(loaded by helpers/devices.py into the engine's own ``DeviceLimits``) is one such device as
a public report gave it; these tests run each choice of vkengine/gpu/choices.py, and the
allocator's memory-type choice, on every table. The last tests (Vulkan) check that this
machine's lavapipe, read by ``read_limits``, is the lavapipe table, and that each depth
format a device may get renders without a validation message.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import pytest
from helpers.devices import TABLES, DeviceTable, load

from vkengine.errors import DeviceError
from vkengine.gpu import choices
from vkengine.gpu.device import DeviceLimits
from vkengine.gpu.suballocator import memory_type_for
from vkengine.rendering import record

pytestmark = pytest.mark.cpu

ROOT = Path(__file__).resolve().parents[2]
DEVICE_LOCAL, HOST_VISIBLE, HOST_COHERENT, HOST_CACHED, LAZY = 0x1, 0x2, 0x4, 0x8, 0x10
PROTECTED, AMD_DEVICE_COHERENT_UNCACHED = 0x20, 0xC0
D16, X8_D24, D32, D24_S8, D32_S8 = 124, 125, 126, 129, 130   # VkFormat values
KNOWN = ("amd_rx6600_windows", "apple_m1_moltenvk", "intel_hd530_windows", "lavapipe",
         "mali_g57_android", "nvidia_gtx960m_windows", "nvidia_rtx3060ti_windows")


@pytest.fixture(params=TABLES)
def table(request: pytest.FixtureRequest) -> DeviceTable:
    return load(request.param)


def with_limits(t: DeviceTable, **changes: Any) -> DeviceLimits:
    return dataclasses.replace(t.limits, **changes)


def flags_of(t: DeviceTable, index: int) -> int:
    return t.limits.memory_types[index][0]


# -- the tables themselves ----------------------------------------------------------------

def test_every_table_is_here_and_says_where_it_came_from() -> None:
    assert TABLES == KNOWN
    for name in TABLES:
        raw = load(name).raw
        assert raw["name"] == name
        assert len(raw["source"]) > 40, f"{name}: say where the figures came from"
        assert (ROOT / "tests" / "data" / "devices" / f"{name}.json").stat().st_size < 4096


def test_tables_keep_the_rules_every_vulkan_driver_keeps(table: DeviceTable) -> None:
    lim = table.limits
    heaps = len(table.raw["memoryHeaps"])
    assert all(0 <= heap < heaps for _flags, heap in lim.memory_types)
    wanted = HOST_VISIBLE | HOST_COHERENT   # the spec: some type has both; some is local
    assert any(f & wanted == wanted for f, _h in lim.memory_types), table.name
    assert any(f & DEVICE_LOCAL for f, _h in lim.memory_types), table.name
    assert any(flags & 1 for flags in table.heap_flags), table.name   # a device-local heap
    assert 1 in lim.sample_counts and lim.max_image_dimension >= 4096
    assert lim.depth_formats & {D32, X8_D24}, "the spec requires one of them"
    assert lim.depth_formats & {D32_S8, D24_S8}, "the spec requires one of them"
    assert lim.depth_formats >= {D16}, "the spec requires D16_UNORM"
    if not lim.wide_lines:
        assert lim.line_width_range == (1.0, 1.0)
    assert "VK_KHR_swapchain" in table.extensions


def test_tables_hold_what_is_known_of_those_drivers() -> None:
    types = {name: [f for f, _h in load(name).limits.memory_types] for name in TABLES}
    both = HOST_VISIBLE | HOST_COHERENT
    bar = DEVICE_LOCAL | both
    for nvidia in ("nvidia_rtx3060ti_windows", "nvidia_gtx960m_windows"):
        assert both in types[nvidia] and both | HOST_CACHED in types[nvidia]
        assert bar in types[nvidia] and DEVICE_LOCAL in types[nvidia]
    assert load("nvidia_gtx960m_windows").limits.max_memory_allocation_count == 4096
    amd = types["amd_rx6600_windows"]
    assert bar in amd and all(f & HOST_COHERENT for f in amd if f & HOST_VISIBLE)
    assert not load("amd_rx6600_windows").limits.depth_formats & {X8_D24, D24_S8}
    assert all(f & DEVICE_LOCAL for f in types["intel_hd530_windows"])
    mali = load("mali_g57_android").limits
    cached = HOST_VISIBLE | HOST_CACHED
    assert any(f & (cached | HOST_COHERENT) == cached for f in types["mali_g57_android"])
    assert mali.non_coherent_atom_size == 64 and not mali.non_solid_fill
    m1 = load("apple_m1_moltenvk")
    assert not m1.limits.depth_formats & {X8_D24, D24_S8} and not m1.limits.wide_lines
    assert "VK_KHR_portability_subset" in m1.extensions
    assert m1.limits.max_memory_allocation_count > 4096
    assert load("lavapipe").limits.memory_types == [(0xF, 0)]


# -- depth format ---------------------------------------------------------------------------

EXPECTED_DEPTH = dict.fromkeys(KNOWN, D32)   # every table has D32_SFLOAT


def test_depth_format_is_the_best_the_device_has(table: DeviceTable) -> None:
    fmt = choices.depth_format(table.limits, table.device_name)
    assert fmt == EXPECTED_DEPTH[table.name] and fmt in table.limits.depth_formats


@pytest.mark.parametrize(("without", "expected"), [
    ({D32}, D32_S8),                       # 32-bit float depth, with stencil, before 24-bit
    ({D32, D32_S8}, X8_D24),
    ({D32, D32_S8, X8_D24}, D24_S8),
    ({D32, D32_S8, X8_D24, D24_S8}, D16),
])
def test_depth_format_falls_back_in_order(without: set[int], expected: int) -> None:
    for name in ("nvidia_rtx3060ti_windows", "lavapipe"):   # they have all five
        t = load(name)
        assert choices.depth_format(with_limits(t, depth_formats=t.limits.depth_formats
                                                - without)) == expected


@pytest.mark.parametrize("name", ["apple_m1_moltenvk", "amd_rx6600_windows"])
def test_without_d32_a_device_lacking_d24_gets_one_it_has(name: str) -> None:
    t = load(name)
    only = t.limits.depth_formats - {D32}
    assert choices.depth_format(with_limits(t, depth_formats=only)) == D32_S8
    lacking = only - {D32_S8}
    assert choices.depth_format(with_limits(t, depth_formats=lacking)) == D16


def test_no_depth_format_is_one_line_naming_the_device(table: DeviceTable) -> None:
    with pytest.raises(DeviceError) as err:
        choices.depth_format(with_limits(table, depth_formats=frozenset()), table.device_name)
    assert "\n" not in str(err.value) and table.device_name in str(err.value)


def test_depth_aspect_names_stencil_only_for_stencil_formats() -> None:
    depth, stencil = 0x2, 0x4   # VK_IMAGE_ASPECT_DEPTH_BIT, VK_IMAGE_ASPECT_STENCIL_BIT
    assert [choices.depth_aspect(f) for f in (D16, X8_D24, D32)] == [depth] * 3
    assert [choices.depth_aspect(f) for f in (D24_S8, D32_S8)] == [depth | stencil] * 2


def test_no_depth_format_is_hard_coded_outside_the_choice() -> None:
    for folder in ("rendering", "window"):
        for path in (ROOT / "vkengine" / folder).glob("*.py"):
            text = path.read_text(encoding="utf-8")
            assert "VK_FORMAT_D" not in text and "DEPTH_FORMAT" not in text, path


# -- sample counts --------------------------------------------------------------------------

EXPECTED_SAMPLES = {   # (counts, max, default on a GPU or CPU, nearest 3, nearest 16)
    "amd_rx6600_windows": ((1, 2, 4, 8), 8, 4, 2, 8),
    "apple_m1_moltenvk": ((1, 2, 4), 4, 4, 2, 4),
    "intel_hd530_windows": ((1, 2, 4, 8, 16), 8, 4, 2, 16),
    "lavapipe": ((1, 4), 4, 1, 4, 4),
    "mali_g57_android": ((1, 4), 4, 4, 4, 4),
    "nvidia_gtx960m_windows": ((1, 2, 4, 8), 8, 4, 2, 8),
    "nvidia_rtx3060ti_windows": ((1, 2, 4, 8), 8, 4, 2, 8),
}


def test_sample_counts_and_the_nearest_count(table: DeviceTable) -> None:
    lim = table.limits
    counts, most, default, near3, near16 = EXPECTED_SAMPLES[table.name]
    assert lim.sample_counts == counts and lim.max_samples == most
    assert choices.default_samples(lim, table.cpu) == default
    assert choices.nearest_samples(lim, 3) == near3
    assert choices.nearest_samples(lim, 16) == near16
    assert choices.nearest_samples(lim, 1) == 1
    assert all(choices.nearest_samples(lim, n) == n for n in counts)


def test_sample_counts_need_colour_and_depth_both() -> None:
    assert choices.sample_counts(0b1111, 0b0101) == (1, 4)
    assert choices.sample_counts(0b1000, 0b0100) == (1,)   # none shared: 1 still works
    assert choices.max_samples((1, 2, 4, 8, 16, 32)) == 8


# -- polygon modes --------------------------------------------------------------------------

def test_wireframe_and_points_need_fill_mode_non_solid(table: DeviceTable) -> None:
    lim = table.limits
    if lim.non_solid_fill:
        assert choices.polygon_modes(lim) == ("fill", "line", "point")
        for mode in ("fill", "line", "point"):
            choices.check_polygon(lim, mode, table.device_name)
        return
    assert choices.polygon_modes(lim) == ("fill",)
    choices.check_polygon(lim, "fill", table.device_name)
    for mode in ("line", "point"):
        with pytest.raises(DeviceError) as err:
            choices.check_polygon(lim, mode, table.device_name, f"--polygon {mode}")
        text = str(err.value)
        assert "\n" not in text and text.startswith(f"--polygon {mode}: {table.device_name}")
        assert "fillModeNonSolid" in text


def test_only_mali_lacks_fill_mode_non_solid() -> None:
    assert [n for n in TABLES if not load(n).limits.non_solid_fill] == ["mali_g57_android"]


# -- line width -----------------------------------------------------------------------------

EXPECTED_WIDTH = {   # line_width(3), line_width(100), line_width(0.5)
    "amd_rx6600_windows": (3.0, 100.0, 0.5),
    "apple_m1_moltenvk": (1.0, 1.0, 1.0),
    "intel_hd530_windows": (3.0, 7.99219, 0.5),
    "lavapipe": (3.0, 100.0, 1.0),
    "mali_g57_android": (1.0, 1.0, 1.0),
    "nvidia_gtx960m_windows": (3.0, 64.0, 1.0),
    "nvidia_rtx3060ti_windows": (3.0, 64.0, 1.0),
}


def test_line_width_is_one_without_wide_lines_else_within_the_range(table: DeviceTable) -> None:
    got = tuple(choices.line_width(table.limits, w) for w in (3.0, 100.0, 0.5))
    assert got == pytest.approx(EXPECTED_WIDTH[table.name])
    assert choices.line_width(table.limits, 1.0) == 1.0   # what the engine draws today


def test_line_width_ignores_the_range_where_wide_lines_is_off(table: DeviceTable) -> None:
    # The range describes the feature; without it only width 1 is valid Vulkan.
    assert choices.line_width(with_limits(table, wide_lines=False), 3.0) == 1.0


# -- target size and GPU timing -------------------------------------------------------------

EXPECTED_TARGET = {
    "amd_rx6600_windows": 16384, "apple_m1_moltenvk": 16384, "intel_hd530_windows": 16384,
    "lavapipe": 16384, "mali_g57_android": 65536, "nvidia_gtx960m_windows": 16384,
    "nvidia_rtx3060ti_windows": 32768,
}


def test_target_size_is_the_smaller_of_image_and_framebuffer_limits(table: DeviceTable) -> None:
    side = EXPECTED_TARGET[table.name]
    assert choices.target_size(table.limits) == (side, side)
    narrow = with_limits(table, max_framebuffer=(side, 1000))
    assert choices.target_size(narrow) == (side, 1000)
    small = with_limits(table, max_image_dimension=2048)
    assert choices.target_size(small) == (2048, 2048)


def test_gpu_timing_needs_timestamp_bits(table: DeviceTable) -> None:
    assert choices.gpu_timing(table.limits)
    assert not choices.gpu_timing(with_limits(table, timestamp_bits=0))


def test_no_timestamp_bits_means_no_timestamps_in_the_pass(table: DeviceTable,
                                                          monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv(record.PARTS_VAR, raising=False)
    for bits in (table.limits.timestamp_bits, 0):
        ctx = SimpleNamespace(limits=SimpleNamespace(timestamp_bits=bits),
                              info=SimpleNamespace(kind=table.kind))
        parts = record.pass_parts(ctx)   # type: ignore[arg-type]
        assert parts == (record.DEFAULT_PARTS if bits and table.cpu else 1)


# -- memory types (the allocator's choice) -------------------------------------------------

def choose(t: DeviceTable, use: str, type_bits: int | None = None) -> int:
    everything = (1 << len(t.limits.memory_types)) - 1
    return memory_type_for(t.limits.memory_types, everything if type_bits is None
                           else type_bits, use)


def test_device_memory_is_device_local_and_never_the_bar_of_a_discrete_gpu(
        table: DeviceTable) -> None:
    flags = flags_of(table, choose(table, "device"))
    assert flags & DEVICE_LOCAL
    if table.discrete:
        assert not flags & HOST_VISIBLE


@pytest.mark.parametrize("use", ["device", "upload", "stream", "readback"])
def test_memory_choice_does_not_rest_on_the_drivers_order(table: DeviceTable, use: str) -> None:
    """The same types listed the other way round still get a type that keeps the use's rule:
    drivers list plain VRAM before the BAR, but nothing in Vulkan says they must."""
    reordered = DeviceTable(table.name, table.device_name, table.kind, table.extensions,
                            with_limits(table, memory_types=table.limits.memory_types[::-1]),
                            table.raw)
    assert keeps_rule(reordered, use, flags_of(reordered, choose(reordered, use)))
    assert keeps_rule(table, use, flags_of(table, choose(table, use)))


def has_type(t: DeviceTable, wanted: int) -> bool:
    return any(f & wanted == wanted for f, _h in t.limits.memory_types)


def keeps_rule(t: DeviceTable, use: str, flags: int) -> bool:
    """Whether memory of ``flags`` is what ``use`` should get on ``t`` (the tests below)."""
    bar, cached = DEVICE_LOCAL | HOST_VISIBLE | HOST_COHERENT, HOST_VISIBLE | HOST_CACHED
    if flags & (PROTECTED | LAZY | AMD_DEVICE_COHERENT_UNCACHED):
        return False
    if use == "device":
        return bool(flags & DEVICE_LOCAL) and not (t.discrete and flags & HOST_VISIBLE)
    if use == "upload":
        coherent = flags & (HOST_VISIBLE | HOST_COHERENT) == HOST_VISIBLE | HOST_COHERENT
        return coherent and not (t.discrete and flags & DEVICE_LOCAL)
    if use == "stream":
        return bool(flags & HOST_VISIBLE) and (flags & bar == bar or not has_type(t, bar))
    return bool(flags & HOST_VISIBLE) and (flags & cached == cached or not has_type(t, cached))


def test_upload_memory_is_host_coherent(table: DeviceTable) -> None:
    flags = flags_of(table, choose(table, "upload"))
    assert flags & (HOST_VISIBLE | HOST_COHERENT) == HOST_VISIBLE | HOST_COHERENT
    if table.discrete:   # system memory: the small BAR stays for per-frame data
        assert not flags & DEVICE_LOCAL


def test_stream_memory_is_the_bar_where_there_is_one(table: DeviceTable) -> None:
    bar = DEVICE_LOCAL | HOST_VISIBLE | HOST_COHERENT
    flags = flags_of(table, choose(table, "stream"))
    assert flags & HOST_VISIBLE
    if any(f & bar == bar for f, _h in table.limits.memory_types):
        assert flags & bar == bar


def test_readback_memory_is_host_cached_where_there_is_such(table: DeviceTable) -> None:
    flags = flags_of(table, choose(table, "readback"))
    assert flags & HOST_VISIBLE
    if any(f & (HOST_VISIBLE | HOST_CACHED) == HOST_VISIBLE | HOST_CACHED
           for f, _h in table.limits.memory_types):
        assert flags & HOST_CACHED


def test_readback_on_mali_and_apple_is_cached_memory(table: DeviceTable) -> None:
    expected = {"mali_g57_android": 0xB, "apple_m1_moltenvk": 0xF, "lavapipe": 0xF,
                "nvidia_rtx3060ti_windows": 0xE, "nvidia_gtx960m_windows": 0xE,
                "amd_rx6600_windows": 0xE, "intel_hd530_windows": 0xF}
    assert flags_of(table, choose(table, "readback")) == expected[table.name]


@pytest.mark.parametrize("use", ["device", "upload", "stream", "readback"])
def test_no_use_lands_in_protected_lazy_or_amd_uncached_memory(table: DeviceTable,
                                                               use: str) -> None:
    flags = flags_of(table, choose(table, use))
    assert not flags & (PROTECTED | LAZY | AMD_DEVICE_COHERENT_UNCACHED)


def test_memory_type_bits_are_obeyed(table: DeviceTable) -> None:
    for i in range(len(table.limits.memory_types)):
        flags = flags_of(table, i)
        if flags & PROTECTED or flags & HOST_VISIBLE == 0:
            continue
        assert choose(table, "upload", 1 << i) == i   # the only allowed type is taken


# -- this machine's lavapipe (Vulkan) ---------------------------------------------------------

# What the engine uses of DeviceLimits; memory_heaps (this machine's memory) and
# api_version (Mesa's release) differ from one machine to the next.
COMPARED = ("sample_counts", "max_samples", "non_solid_fill", "memory_types",
            "non_coherent_atom_size", "buffer_image_granularity", "max_memory_allocation_count",
            "max_image_dimension", "max_framebuffer", "timestamp_bits", "wide_lines",
            "line_width_range", "depth_formats")


@pytest.mark.vulkan
def test_this_lavapipe_is_the_lavapipe_table(gpu) -> None:
    if gpu.info.kind != 4:
        pytest.skip(f"the default device is {gpu.device_name}, not lavapipe")
    table = load("lavapipe")
    for name in COMPARED:
        assert getattr(gpu.limits, name) == getattr(table.limits, name), name
    assert len(gpu.limits.memory_heaps) == len(table.limits.memory_heaps)
    assert gpu.device_name.startswith("llvmpipe")
    assert gpu.depth_format == choices.depth_format(table.limits) == D32
    assert gpu.max_target_size == choices.target_size(table.limits)


@pytest.mark.vulkan
@pytest.mark.parametrize("fmt", [D32_S8, X8_D24, D24_S8, D16])
def test_every_fallback_depth_format_renders_cleanly(tmp_path: Path, gpu, fmt: int) -> None:
    """What a device without D32_SFLOAT renders with is valid Vulkan (lavapipe has all five;
    the validation layer watches) and draws the scene."""
    from helpers.scenes import colour, model, scene_file

    from vkengine.rendering.offscreen import OffscreenRenderer
    from vkengine.scene import load_scene

    assert fmt in gpu.limits.depth_formats
    scene = load_scene(scene_file(tmp_path, model("sphere.3d", colour()), size=32,
                                  lights='<light type="directional" dirX="0" dirY="0" '
                                         'dirZ="1"/>'))
    gpu.depth_format = fmt
    r = OffscreenRenderer(gpu, scene, 32, 32)
    try:
        assert r.renderer.depth_format == fmt
        pixels = r.draw(0.0, read=True)
    finally:
        r.destroy()
    assert pixels is not None and pixels[16, 16, :3].max() > 50   # the lit sphere


@pytest.mark.vulkan
@pytest.mark.parametrize("asked", [None, "line", "point", "fill"])
def test_wireframe_is_refused_in_one_line_without_fill_mode_non_solid(tmp_path: Path, gpu,
                                                                      asked: str | None) -> None:
    """As on Mali: an unlit scene (the course's wireframe) or --polygon line/point fails
    before any Vulkan object is made for it; --polygon fill draws."""
    from helpers.scenes import model, scene_file

    from vkengine.rendering.offscreen import OffscreenRenderer
    from vkengine.rendering.renderer import RenderOptions
    from vkengine.scene import load_scene

    gpu.limits = dataclasses.replace(gpu.limits, non_solid_fill=False)
    path = scene_file(tmp_path, model("sphere.3d"), size=16)   # no lights: wireframe
    scene = load_scene(path)
    if asked == "fill":
        r = OffscreenRenderer(gpu, scene, 16, 16, RenderOptions(polygon="fill"))
        r.destroy()
        return
    with pytest.raises(DeviceError) as err:
        OffscreenRenderer(gpu, scene, 16, 16, RenderOptions(polygon=asked))
    text = str(err.value)
    assert "\n" not in text and "fillModeNonSolid" in text and gpu.device_name in text
    assert text.startswith(f"polygon mode {asked}" if asked else f"{path}: a scene without")
