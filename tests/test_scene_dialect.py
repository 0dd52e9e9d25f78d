"""The course dialects the loader accepts (issue 11), each loaded and, where it changes the
picture, rendered under the validation layer."""

from __future__ import annotations

from pathlib import Path

import numpy as np

import vkengine
from generator import sphere, write_model
from vkengine.scene import load_scene

CAMERA = """<camera><position x="0" y="0" z="3"/><lookAt x="0" y="0" z="0"/>
<up x="0" y="1" z="0"/><projection fov="60" near="1" far="100"/></camera>"""


def write_scene(tmp: Path, body: str, lights: str = "", size: int = 96,
                head: str = "") -> Path:
    """``tmp/scene.xml`` with a unit sphere model ``sphere.3d`` next to it."""
    if not (tmp / "sphere.3d").exists():
        write_model(tmp / "sphere.3d", sphere(1, 32, 16))
    lights_xml = f"<lights>{lights}</lights>" if lights else ""
    path = tmp / "scene.xml"
    path.write_text(f'{head}<world><window width="{size}" height="{size}"/>{CAMERA}'
                    f"{lights_xml}<group>{body}</group></world>")
    return path


def lit_sphere(diffuse: str = "200 200 200", ambient: str = "0 0 0",
               specular: str = "0 0 0", shininess: float = 0) -> str:
    def c(tag: str, rgb: str) -> str:
        r, g, b = rgb.split()
        return f'<{tag} R="{r}" G="{g}" B="{b}"/>'

    return (f'<models><model file="sphere.3d"><color>{c("diffuse", diffuse)}'
            f'{c("ambient", ambient)}{c("specular", specular)}'
            f'<shininess value="{shininess}"/></color></model></models>')


FRONT = 'type="directional" dirx="0" diry="0" dirz="1"'


def centre(img: np.ndarray) -> np.ndarray:
    """The RGB of the image's centre pixel, as ints."""
    h, w = img.shape[:2]
    return img[h // 2, w // 2, :3].astype(int)


# ------------------------------------------------------------------ light colours

def test_light_rgb_attributes_colour_the_diffuse_light(tmp_path: Path) -> None:
    white = centre(vkengine.render(write_scene(tmp_path, lit_sphere(), f"<light {FRONT}/>")))
    red = centre(vkengine.render(write_scene(
        tmp_path, lit_sphere(), f'<light {FRONT} R="255" G="0" B="0"/>')))
    assert white.min() > 180 and abs(white[0] - white[1]) <= 1
    assert abs(red[0] - white[0]) <= 1 and red[1] == 0 and red[2] == 0
    half = centre(vkengine.render(write_scene(
        tmp_path, lit_sphere(), f'<light {FRONT} r="0" g="128" b="0"/>')))
    assert half[0] == 0 and abs(half[1] - white[1] * 128 / 255) <= 2 and half[2] == 0


def test_light_colour_children(tmp_path: Path) -> None:
    # <diffuse> child: blue diffuse light; <specular> child tints the highlight only.
    scene = load_scene(write_scene(tmp_path, lit_sphere(), f"""<light {FRONT}>
        <diffuse R="0" G="0" B="255"/><specular R="255" G="0" B="0"/>
        <ambient R="10" G="20" B="30"/></light>"""))
    (light,) = scene.lights
    np.testing.assert_allclose(light.diffuse, [0, 0, 1])
    np.testing.assert_allclose(light.specular, [1, 0, 0])
    np.testing.assert_allclose(light.ambient, np.array([10, 20, 30]) / 255, rtol=1e-6)
    blue = centre(vkengine.render(write_scene(
        tmp_path, lit_sphere(), f'<light {FRONT}><diffuse R="0" G="0" B="255"/></light>')))
    assert blue[0] == 0 and blue[1] == 0 and blue[2] > 180
    # A black diffuse light with a red specular light: only the red highlight remains.
    spec = vkengine.render(write_scene(
        tmp_path, lit_sphere(diffuse="200 200 200", specular="255 255 255", shininess=20),
        f'<light {FRONT}><diffuse R="0" G="0" B="0"/><specular R="255" G="0" B="0"/>'
        "</light>"))
    rgb = centre(spec)
    assert rgb[0] > 200 and rgb[1] == 0 and rgb[2] == 0


def test_light_ambient_adds_to_the_global_ambient(tmp_path: Path) -> None:
    # Material ambient 100, no diffuse: the global ambient (1) gives 100, a light's ambient
    # of 255 doubles it; for a spot light only inside its cone.
    body = lit_sphere(diffuse="0 0 0", ambient="100 100 100")
    base = centre(vkengine.render(write_scene(tmp_path, body, f"<light {FRONT}/>")))
    more = centre(vkengine.render(write_scene(
        tmp_path, body, f'<light {FRONT}><ambient R="255" G="0" B="0"/></light>')))
    assert abs(base[0] - 100) <= 1
    assert abs(more[0] - 200) <= 1 and abs(more[1] - 100) <= 1
    spot = ('type="spotlight" posx="0" posy="0" posz="5" dirx="0" diry="0" dirz="-1" '
            'cutoff="{}"><ambient R="255" G="255" B="255"/></light>')
    inside = centre(vkengine.render(write_scene(tmp_path, body, "<light " + spot.format(30))))
    outside = vkengine.render(write_scene(tmp_path, body, "<light " + spot.format(5)))
    assert abs(inside[0] - 200) <= 1
    assert abs(centre(outside)[0] - 200) <= 1  # the centre is still in the narrow cone
    # ... but the sphere's rim, outside the 5 degree cone, has the global ambient only.
    rim = outside[48, 48 - 26, :3].astype(int)
    assert abs(rim[0] - 100) <= 1
