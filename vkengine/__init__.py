"""vkengine: the course's XML scenes drawn through an explicit Vulkan pipeline."""

from .errors import EngineError, SceneError

__all__ = ["EngineError", "Renderer", "SceneError", "render", "write_image", "write_png"]


def __getattr__(name: str) -> object:
    # The rendering API is imported on first use: the commands that need none of it
    # (``vkengine --help``, ``check``, ``models``) then start without numpy and Vulkan.
    if name in ("Renderer", "render"):
        from . import api

        return getattr(api, name)
    if name in ("write_image", "write_png"):
        from . import io

        return getattr(io, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
