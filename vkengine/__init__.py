"""vkengine: the course's XML scenes drawn through an explicit Vulkan pipeline."""

from .api import render, write_png
from .errors import EngineError, SceneError

__all__ = ["EngineError", "SceneError", "render", "write_png"]
