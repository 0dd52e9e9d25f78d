"""vkengine: the course's XML scenes drawn through an explicit Vulkan pipeline."""

from .api import Renderer, render, write_image, write_png
from .errors import EngineError, SceneError

__all__ = ["EngineError", "Renderer", "SceneError", "render", "write_image", "write_png"]
