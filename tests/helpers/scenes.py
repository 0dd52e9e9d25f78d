"""Small scenes to render: ``scene_file`` writes one with a sphere, a plane and a box model;
``colour`` and ``model`` make its XML; ``animated_scene`` is many rotating boxes."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from PIL import Image as PILImage

from generator import box, plane, sphere, write_model

CAMERA = """<camera><position x="0" y="0" z="3"/><lookAt x="0" y="0" z="0"/>
<up x="0" y="1" z="0"/><projection fov="60" near="1" far="100"/></camera>"""


def render_saved(path: Path, folder: Path, shot: str) -> np.ndarray:
    """``vkengine.render(path)`` (an RGBA array), also saved as ``folder/shot.png`` for a
    person to look at."""
    import vkengine

    img = vkengine.render(path)
    folder.mkdir(parents=True, exist_ok=True)
    PILImage.fromarray(img).save(folder / f"{shot}.png")
    return img


def scene_file(tmp: Path, body: str, lights: str = "", size: int = 128,
               camera: str = CAMERA) -> Path:
    """A scene in ``tmp`` with unit sphere, 2x2 plane and box models available."""
    for name, mesh in (("sphere.3d", sphere(1, 32, 16)), ("plane.3d", plane(2, 4)),
                       ("box.3d", box(1, 1))):
        if not (tmp / name).exists():
            write_model(tmp / name, mesh)
    lights_xml = f"<lights>{lights}</lights>" if lights else ""
    xml = (f'<world><window width="{size}" height="{size}"/>{camera}{lights_xml}'
           f"<group>{body}</group></world>")
    path = tmp / "scene.xml"
    path.write_text(xml)
    return path


def colour(diffuse: str = "200 200 200", ambient: str = "0 0 0", specular: str = "0 0 0",
           emissive: str = "0 0 0", shininess: float = 0) -> str:
    def c(tag: str, rgb: str) -> str:
        r, g, b = rgb.split()
        return f'<{tag} R="{r}" G="{g}" B="{b}"/>'

    return (f"<color>{c('diffuse', diffuse)}{c('ambient', ambient)}{c('specular', specular)}"
            f"{c('emissive', emissive)}<shininess value=\"{shininess}\"/></color>")


def model(file: str, col: str = "", texture: str = "") -> str:
    tex = f'<texture file="{texture}"/>' if texture else ""
    return f'<models><model file="{file}">{tex}{col}</model></models>'


def animated_scene(tmp_path: Path, count: int = 80) -> Path:
    """``count`` rotating boxes, every other one textured: the GPU culling path."""
    write_model(tmp_path / "b.3d", box(1.0, 1))
    PILImage.fromarray(np.full((4, 4, 3), 200, dtype=np.uint8)).save(tmp_path / "t.png")
    models = "".join("<model file='b.3d'>" + ("<texture file='t.png'/>" if i % 2 else "")
                     + "</model>" for i in range(count))
    path = tmp_path / "scene.xml"
    path.write_text(
        "<world><window width='64' height='64'/><camera><position x='0' y='20' z='40'/>"
        "<lookAt x='0' y='0' z='0'/></camera><lights><light type='point' posx='0' posy='9' "
        "posz='9'/></lights><group><transform><rotate time='5' x='0' y='1' z='0'/>"
        f"</transform><models>{models}</models></group></world>")
    return path
