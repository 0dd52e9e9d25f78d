"""Which presenter a window gets (``choose_presenter``): the X shared-memory one
(``shm.py``) where it may be used and is the faster, else the swapchain's
(``present.WsiPresenter``); ``VKENGINE_PRESENT`` decides first (``present.py``'s docs).

Above both ``present.py`` and ``shm.py``, so that neither imports the other back.
"""

from __future__ import annotations

import os

from ..errors import EngineError
from ..gpu.context import Context
from ..gpu.swapchain import HOST_MEMORY, host_memory_supported
from ..gpu.vk import vk
from ..modes import PresentMode
from . import present
from .handles import CData, Glfw, GlfwWindow
from .present import PATH_VAR, PATHS, Presenter


def choose_presenter(ctx: Context, glfw: Glfw, window: GlfwWindow, surface: CData,
                     mode: PresentMode) -> Presenter:
    """The presenter for this window (module docs); ``VKENGINE_PRESENT`` decides first."""
    want = os.environ.get(PATH_VAR, "").strip().lower() or "auto"
    if want not in PATHS:
        from generator.errors import quote  # the generator package only for this message

        raise EngineError(f"{PATH_VAR}={quote(want)}: use one of {', '.join(PATHS)}")
    why = _shm_refusal(ctx, glfw, want)
    if why is None:
        # An X11 window: only here are the shared-memory present and gpu/xshm.py imported.
        from .shm import open_shm_presenter

        found = open_shm_presenter(ctx, glfw.get_x11_window(window), want)
        if not isinstance(found, str):
            return found
        why = found
    return present.WsiPresenter(ctx, surface, mode, why)


def _shm_refusal(ctx: Context, glfw: Glfw, want: str) -> str | None:
    """Why shared memory is not even tried; None when it may be."""
    if want == "wsi":
        return f"{PATH_VAR}=wsi"
    if glfw.get_platform() != glfw.PLATFORM_X11:
        return "not an X11 window"
    if want == "auto" and ctx.info.kind != vk.VK_PHYSICAL_DEVICE_TYPE_CPU:
        return "a GPU presents through its own driver"
    if not host_memory_supported(ctx):
        return f"the device cannot render into host memory ({HOST_MEMORY})"
    return None


__all__ = ["choose_presenter"]
