"""The engine's modes as ``Literal`` types, checked by mypy, with their values in order.

A mode is parsed once, where it comes in (the command line, the Python API), by
``choice``: from there on it has its ``Literal`` type, and a misspelt mode in the engine's
own code is a type error, not a silent fallback. Importing this needs no Vulkan.
"""

from __future__ import annotations

from typing import Literal, TypeVar, get_args

from .errors import EngineError

#: Lighting: per fragment (``phong``) or per vertex (``gouraud``).
Shading = Literal["phong", "gouraud"]
#: How triangles are drawn (``VkPolygonMode``); line and point need fillModeNonSolid.
PolygonMode = Literal["fill", "line", "point"]
#: What a buffer's memory is for (``gpu/suballocator.memory_type_for``).
MemoryUse = Literal["device", "upload", "stream", "readback"]
#: The swapchain's present mode (``VkPresentModeKHR``).
PresentMode = Literal["fifo", "mailbox", "immediate"]

SHADINGS: tuple[Shading, ...] = get_args(Shading)
POLYGON_MODES: tuple[PolygonMode, ...] = get_args(PolygonMode)
MEMORY_USES: tuple[MemoryUse, ...] = get_args(MemoryUse)
PRESENT_MODES: tuple[PresentMode, ...] = get_args(PresentMode)

M = TypeVar("M", bound=str)


def choice(value: object, choices: tuple[M, ...], error: str,
           kind: type[Exception] = EngineError) -> M:
    """The member of ``choices`` that ``value`` equals, as its ``Literal`` type; else a
    ``kind`` (``EngineError``) with the one-line message ``error``."""
    for mode in choices:
        if value == mode:
            return mode
    raise kind(error)


__all__ = ["MEMORY_USES", "POLYGON_MODES", "PRESENT_MODES", "SHADINGS", "MemoryUse",
           "PolygonMode", "PresentMode", "Shading", "choice"]
