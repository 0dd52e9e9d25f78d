"""What the engine chooses from a device's limits: pure functions, no Vulkan calls.

Each takes the ``DeviceLimits`` that ``read_limits`` gathered once (device.py), so every
choice can be tested against the tables of real drivers in tests/data/devices/ without a
GPU (tests/gpu/test_device_tables.py). The memory type of a use is chosen by the allocator
(``suballocator.memory_type_for``).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Protocol

from ..errors import DeviceError
from ..log import child
from ..modes import POLYGON_MODES, PolygonMode
from .vk import vk

_log = child(__name__)


class DeviceLimits(Protocol):
    """What the choices read of ``device.DeviceLimits`` (which imports this module, so it
    is named by its fields here rather than imported)."""

    @property
    def sample_counts(self) -> tuple[int, ...]: ...
    @property
    def non_solid_fill(self) -> bool: ...
    @property
    def max_image_dimension(self) -> int: ...
    @property
    def max_framebuffer(self) -> tuple[int, int]: ...
    @property
    def timestamp_bits(self) -> int: ...
    @property
    def wide_lines(self) -> bool: ...
    @property
    def line_width_range(self) -> tuple[float, float]: ...
    @property
    def depth_formats(self) -> frozenset[int]: ...

#: Depth formats, best first: 32-bit float depth before 24-bit before 16-bit (the reference
#: scenes' coplanar faces and axes z-fight at 16 bits), a format without stencil before the
#: same depth with it. D32_SFLOAT first keeps lavapipe's pictures what they were.
DEPTH_PREFERENCE: tuple[int, ...] = (
    vk.VK_FORMAT_D32_SFLOAT,
    vk.VK_FORMAT_D32_SFLOAT_S8_UINT,
    vk.VK_FORMAT_X8_D24_UNORM_PACK32,
    vk.VK_FORMAT_D24_UNORM_S8_UINT,
    vk.VK_FORMAT_D16_UNORM,
)
_STENCIL = frozenset({vk.VK_FORMAT_D32_SFLOAT_S8_UINT, vk.VK_FORMAT_D24_UNORM_S8_UINT})
DEPTH_NAMES = {
    vk.VK_FORMAT_D32_SFLOAT: "D32_SFLOAT",
    vk.VK_FORMAT_D32_SFLOAT_S8_UINT: "D32_SFLOAT_S8_UINT",
    vk.VK_FORMAT_X8_D24_UNORM_PACK32: "X8_D24_UNORM_PACK32",
    vk.VK_FORMAT_D24_UNORM_S8_UINT: "D24_UNORM_S8_UINT",
    vk.VK_FORMAT_D16_UNORM: "D16_UNORM",
}
#: The MSAA count asked for when the user names none: 4 on a GPU, 1 on a CPU rasteriser
#: (lavapipe), where 4x costs 3 to 8 times the frame time.
DEFAULT_SAMPLES_GPU = 4
MAX_SAMPLES = 8   # the most the engine asks for (the largest count the course's machines had)


def depth_format(limits: DeviceLimits, device_name: str = "the Vulkan device") -> int:
    """The first of ``DEPTH_PREFERENCE`` the device can use as an optimal-tiling depth
    attachment; a one-line ``DeviceError`` where it has none of them."""
    for fmt in DEPTH_PREFERENCE:
        if fmt in limits.depth_formats:
            return fmt
    names = ", ".join(DEPTH_NAMES.values())
    raise DeviceError(f"{device_name} offers no depth format the engine can render with "
                      f"(none of {names} as an optimal-tiling depth attachment)")


def depth_aspect(fmt: int) -> int:
    """The image aspects of a depth format: depth, and stencil where the format has it (a
    view of a depth/stencil attachment names both)."""
    if fmt in _STENCIL:
        return int(vk.VK_IMAGE_ASPECT_DEPTH_BIT | vk.VK_IMAGE_ASPECT_STENCIL_BIT)
    return int(vk.VK_IMAGE_ASPECT_DEPTH_BIT)


def sample_counts(color_bits: int, depth_bits: int) -> tuple[int, ...]:
    """MSAA counts usable for colour and depth together, ascending, from the limits'
    ``framebufferColorSampleCounts`` and ``framebufferDepthSampleCounts`` (a
    VkSampleCountFlagBits bit's value is its count); (1,) where they share none."""
    both = color_bits & depth_bits
    return tuple(1 << b for b in range(7) if both & (1 << b)) or (1,)


def max_samples(counts: Sequence[int]) -> int:
    """The largest of ``counts`` the engine uses (at most ``MAX_SAMPLES``)."""
    return max((n for n in counts if n <= MAX_SAMPLES), default=1)


def nearest_count(counts: Sequence[int], wanted: int) -> int:
    """The one of ``counts`` nearest ``wanted`` (the lower one on a tie)."""
    return min(counts, key=lambda n: (abs(n - wanted), n))


def nearest_samples(limits: DeviceLimits, wanted: int) -> int:
    """The supported MSAA count nearest ``wanted`` (the lower one on a tie)."""
    return nearest_count(limits.sample_counts, wanted)


def default_count(counts: Sequence[int], cpu_device: bool) -> int:
    """The one of ``counts`` a render whose user named none takes: nearest 4 on a GPU, 1 on
    a CPU."""
    return nearest_count(counts, 1 if cpu_device else DEFAULT_SAMPLES_GPU)


def default_samples(limits: DeviceLimits, cpu_device: bool) -> int:
    """``default_count`` of the device's MSAA counts."""
    return default_count(limits.sample_counts, cpu_device)


def pick_samples(limits: DeviceLimits, cpu_device: bool, device_name: str, wanted: int | None,
                 polygon: PolygonMode = "fill") -> int:
    """The MSAA sample count: the one the device supports nearest ``wanted``.

    By default 4 on a GPU and 1 on a CPU rasteriser such as lavapipe, where 4x MSAA
    measured 3 to 8 times the frame time (benchmarks/bench_render.py). A count the
    device lacks (lavapipe has 1 and 4) gets a one-line notice of the count used, as
    does one asked of a wireframe or point drawing, which is never multisampled (logged at
    INFO: vkengine/log.py).
    """
    if polygon != "fill":
        if wanted not in (None, 1):
            _log.info("MSAA %s: %s drawing is not multisampled (the course's aliased "
                      "lines); using 1", wanted, polygon)
        return 1
    if wanted is None:   # on the device's counts (tests may narrow them)
        return default_count(limits.sample_counts, cpu_device)
    n = nearest_samples(limits, wanted)
    if n != wanted:
        counts = ", ".join(map(str, limits.sample_counts))
        _log.info("MSAA %s: %s supports %s; using %s", wanted, device_name, counts, n)
    return n


def polygon_modes(limits: DeviceLimits) -> tuple[PolygonMode, ...]:
    """The polygon modes the device draws: fill always; line and point need
    ``fillModeNonSolid``."""
    return POLYGON_MODES if limits.non_solid_fill else ("fill",)


def check_polygon(limits: DeviceLimits, polygon: PolygonMode, device_name: str,
                  why: str = "") -> None:
    """Raise a one-line ``DeviceError`` where ``polygon`` is a mode the device cannot draw.

    ``why`` says who asked (``"--polygon line"``, ``"scene.xml: an unlit scene, drawn as
    wireframe"``); without it the message names the mode alone.
    """
    if polygon in polygon_modes(limits):
        return
    asked = why or f"polygon mode {polygon}"
    raise DeviceError(f"{asked}: {device_name} draws only filled polygons (it lacks the "
                      "fillModeNonSolid feature); use --polygon fill")


def line_width(limits: DeviceLimits, wanted: float) -> float:
    """The width lines are drawn with: 1 without ``wideLines`` (the only width allowed
    then), else ``wanted`` clamped to ``lineWidthRange``."""
    if not limits.wide_lines:
        return 1.0
    low, high = limits.line_width_range
    return float(min(max(wanted, low), high))


def target_size(limits: DeviceLimits) -> tuple[int, int]:
    """(width, height): the largest image the device renders into (the 2D image limit and
    the framebuffer limit, whichever is smaller on each side)."""
    return (min(limits.max_image_dimension, limits.max_framebuffer[0]),
            min(limits.max_image_dimension, limits.max_framebuffer[1]))


def gpu_timing(limits: DeviceLimits) -> bool:
    """Whether timestamps may be written on the engine's queue (``timestampValidBits`` of
    its family is not 0): where not, nothing is timed on the GPU."""
    return limits.timestamp_bits > 0


__all__ = ["DEPTH_NAMES", "DEPTH_PREFERENCE", "MAX_SAMPLES", "DeviceLimits", "check_polygon",
           "default_count", "default_samples", "depth_aspect", "depth_format", "gpu_timing",
           "line_width", "max_samples", "nearest_count", "nearest_samples", "pick_samples",
           "polygon_modes", "sample_counts", "target_size"]
