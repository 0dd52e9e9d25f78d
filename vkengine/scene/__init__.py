"""The scene model: the course's XML scene files as numpy data (no Vulkan here).

    from vkengine.scene import load_scene
    scene = load_scene("scenes/solar_system.xml")
    frame = scene.evaluate(t)        # frame.world (N, 4, 4), frame.normal (N, 3, 3) float32
    scene.program                    # the scene as tables (program.py), what the GPU pass reads
"""

from vkengine.scene._xml import XmlElement, parse_xml
from vkengine.scene.curves import CatmullRom
from vkengine.scene.loader import load_scene, load_scene_text
from vkengine.scene.program import (
    CURVE,
    CURVE_KINDS,
    INSTANCE,
    MATERIAL,
    NODE,
    ROTATION,
    ROTATION_KINDS,
    NodeKind,
    SceneProgram,
)
from vkengine.scene.scene import Scene
from vkengine.scene.types import Camera, Frame, Light, Material

__all__ = [
    "CURVE", "CURVE_KINDS", "INSTANCE", "MATERIAL", "NODE", "ROTATION", "ROTATION_KINDS",
    "Camera", "CatmullRom", "Frame", "Light", "Material", "NodeKind", "Scene", "SceneProgram",
    "XmlElement", "load_scene", "load_scene_text", "parse_xml",
]
