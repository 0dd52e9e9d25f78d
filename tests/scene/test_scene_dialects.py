"""The course dialects the loader accepts (issue 11), each loaded and, where it changes the
picture, rendered under the validation layer."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import vkengine
from generator import sphere, write_model
from vkengine.scene import load_scene

pytestmark = pytest.mark.cpu

CAMERA = """<camera><position x="0" y="0" z="3"/><lookAt x="0" y="0" z="0"/>
<up x="0" y="1" z="0"/><projection fov="60" near="1" far="100"/></camera>"""
# One light: the scenes of tests about other rules stay lit (issue 30 draws coloured scenes
# without lights flat, with a warning).
LIT = '<lights><light type="directional" dirx="0" diry="0" dirz="1"/></lights>'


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

@pytest.mark.vulkan
def test_light_rgb_attributes_colour_the_diffuse_light(tmp_path: Path) -> None:
    white = centre(vkengine.render(write_scene(tmp_path, lit_sphere(), f"<light {FRONT}/>")))
    red = centre(vkengine.render(write_scene(
        tmp_path, lit_sphere(), f'<light {FRONT} R="255" G="0" B="0"/>')))
    assert white.min() > 180 and abs(white[0] - white[1]) <= 1
    assert abs(red[0] - white[0]) <= 1 and red[1] == 0 and red[2] == 0
    half = centre(vkengine.render(write_scene(
        tmp_path, lit_sphere(), f'<light {FRONT} r="0" g="128" b="0"/>')))
    assert half[0] == 0 and abs(half[1] - white[1] * 128 / 255) <= 2 and half[2] == 0


@pytest.mark.vulkan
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


@pytest.mark.vulkan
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


# ------------------------------------------------------------------ the other dialects

def lines_of(scene: object) -> list[str]:
    return list(scene.warnings)  # type: ignore[attr-defined]


def load_text(path: Path, text: str) -> tuple[object, list[str]]:
    """Write ``text`` to ``path``; the scene loaded from it (its files unchecked) and its
    warnings."""
    path.write_text(text)
    scene = load_scene(path, check_files=False)
    return scene, lines_of(scene)


@pytest.mark.vulkan
def test_light_type_spellings(tmp_path: Path) -> None:
    pos = 'posx="0" posy="0" posz="5"'
    spot = f'{pos} dirx="0" diry="0" dirz="-1" cutoff="40"'
    lights = "".join(f'<light type="{t}" {args}/>' for t, args in (
        ("Point", pos), ("POINTLIGHT", pos), ("pointLight", pos), ("directional", 'dirz="1" '
         'dirx="0" diry="0"'), ("Spot", spot), ("spotlight", spot), ("SpotLight", spot),
        (" spot ", spot)))
    scene = load_scene(write_scene(tmp_path, lit_sphere(), lights))
    assert [lt.kind for lt in scene.lights] == ["point"] * 3 + ["directional"] + ["spot"] * 4
    assert lines_of(scene) == []
    spotlight = centre(vkengine.render(write_scene(tmp_path, lit_sphere(),
                                                   f'<light type="spotlight" {spot}/>')))
    assert spotlight.min() > 150


@pytest.mark.vulkan
def test_negative_rotate_time_spins_the_other_way(tmp_path: Path) -> None:
    def body(time: float) -> str:
        return (f'<transform><rotate time="{time}" x="0" y="0" z="1"/>'
                '<translate x="0.8" y="0" z="0"/><scale x="0.3" y="0.3" z="0.3"/>'
                "</transform>" + lit_sphere())

    back = load_scene(write_scene(tmp_path, body(-4), f"<light {FRONT}/>"))
    assert lines_of(back) == []
    # a quarter period in: at -90 degrees, i.e. where the +4 s spin is at three quarters
    np.testing.assert_allclose(back.evaluate(1.0).world[0][:3, 3], (0, -0.8, 0), atol=1e-6)
    img_back = vkengine.render(write_scene(tmp_path, body(-4), f"<light {FRONT}/>"), time=1.0)
    img_fwd = vkengine.render(write_scene(tmp_path, body(4), f"<light {FRONT}/>"), time=3.0)
    np.testing.assert_array_equal(img_back, img_fwd)
    rgb = img_back[..., :3]
    assert rgb[:48].max() == 0 and rgb[48:].max() > 100  # below the centre


@pytest.mark.vulkan
def test_zero_rotation_axis_is_a_warning_and_no_rotation(tmp_path: Path) -> None:
    plain = vkengine.render(write_scene(tmp_path, '<transform><translate x="0.5"/></transform>'
                                        + lit_sphere(), f"<light {FRONT}/>"))
    for rotate in ('<rotate time="3" x="0" y="0" z="0"/>', '<rotate angle="40"/>'):
        path = write_scene(tmp_path, f'<transform><translate x="0.5"/>{rotate}</transform>'
                           + lit_sphere(), f"<light {FRONT}/>")
        scene = load_scene(path)
        (warning,) = lines_of(scene)
        assert warning == f"{path}:2: <rotate> axis (x, y, z) is zero: no rotation"
        assert not scene.animated
        np.testing.assert_array_equal(vkengine.render(path, time=1.0), plain)


def test_empty_attribute_values_are_warnings_and_defaults(tmp_path: Path) -> None:
    path = tmp_path / "empty.xml"
    # lit: without lights a coloured scene is drawn flat, with one more warning (issue 30)
    scene, w = load_text(path, '<world>' + LIT + '\n<group>\n'
                         '<transform><translate x="1" y="" z="2"/>'
                         '<scale X=""/></transform>\n'
                         '<models><model file="m.3d"><color><diffuse R="" G="10" B="20"/>'
                         "</color></model></models>\n</group>\n</world>\n")
    assert w == [f'{path}:3: <translate> y="" is empty (the default, 0, is used)',
                 f'{path}:3: <scale> X="" is empty (the default, 1, is used)',
                 f'{path}:4: <diffuse> R="" is empty (taken as not written)']
    np.testing.assert_allclose(scene.evaluate(0).world[0][:3, 3], (1, 0, 2))
    np.testing.assert_allclose(scene.materials[0].diffuse * 255, (200, 10, 20), rtol=1e-6)


@pytest.mark.vulkan
def test_texture_and_colour_after_a_self_closed_model(tmp_path: Path) -> None:
    from PIL import Image

    Image.new("RGB", (4, 4), (255, 0, 0)).save(tmp_path / "red.png")
    colour = '<color><diffuse R="0" G="255" B="0"/></color>'
    nested = write_scene(tmp_path, f'<models><model file="sphere.3d"><texture file="red.png"/>'
                         f"{colour}</model></models>", f"<light {FRONT}/>")
    want = vkengine.render(nested)
    siblings = tmp_path / "siblings.xml"
    siblings.write_text(nested.read_text().replace(
        '<models><model file="sphere.3d"><texture file="red.png"/>' + colour + "</model>",
        '<models>\n<model file="sphere.3d"/>\n<texture file="red.png"/>\n' + colour + "\n"))
    scene = load_scene(siblings)
    w = lines_of(scene)
    assert len(w) == 2
    assert w[0].startswith(f"{siblings}:4: <texture> after <model file=\"sphere.3d\"/> (line 3) "
                           "is taken as that model's; write it inside: <model file=\"sphere.3d\">"
                           "<texture .../></model>")
    assert w[1].startswith(f"{siblings}:5: <color> after")
    assert scene.materials[0].texture == (tmp_path / "red.png").resolve()
    np.testing.assert_array_equal(vkengine.render(siblings), want)
    # a red texture times a green diffuse: black; only the ambient (50) times red is left
    assert centre(want).tolist() == [50, 0, 0]


def test_colours_on_a_zero_to_one_scale_warn_and_render_as_written(tmp_path: Path) -> None:
    path = tmp_path / "unit.xml"
    scene, w = load_text(path, '<world>\n<lights><light type="directional" dirx="0" diry="0" '
                         'dirz="1"\nR="1" G="0.9" B="0.5"/></lights>\n<group><models>'
                         '<model file="m.3d">\n<color><diffuse R="0.8" G="0.2" B="0.2"/>'
                         '<ambient R="0.1" G="0.1" B="0"/></color>\n</model></models></group>'
                         "</world>\n")
    assert len(w) == 2
    assert w[0].startswith(f"{path}:2: the <light> components are all between 0 and 1")
    assert w[1].startswith(f"{path}:5: the <color> components are all between 0 and 1")
    assert "0..255 scale: drawn as written" in w[1] and "multiply by 255" in w[1]
    np.testing.assert_allclose(scene.materials[0].diffuse, np.array([0.8, 0.2, 0.2]) / 255)
    # the usual 0..255 colours, with a component of 1 or 0, give no warning
    path.write_text('<world>' + LIT + '<group><models><model file="m.3d"><color>'
                    '<diffuse R="1" G="0" '
                    'B="0"/><specular R="255" G="0" B="0"/></color></model></models></group>'
                    "</world>")
    assert lines_of(load_scene(path, check_files=False)) == []


def test_declared_encoding_is_honoured(tmp_path: Path) -> None:
    text = ('<?xml version="1.0" encoding="ISO-8859-1"?>\n<!-- Sistema solar: órbitas, '
            'ação, café -->\n<world>\n<group><models><model file="m.3d"/></models></group>\n'
            "</world>\n")
    latin = tmp_path / "latin.xml"
    latin.write_bytes(text.encode("latin-1"))
    assert load_scene(latin, check_files=False).instance_count == 1
    cp = tmp_path / "cp1252.xml"
    cp.write_bytes(text.replace("ISO-8859-1", "windows-1252").replace("café", "café – ok")
                   .encode("cp1252"))
    assert load_scene(cp, check_files=False).instance_count == 1
    utf16 = tmp_path / "utf16.xml"
    utf16.write_bytes(text.replace("ISO-8859-1", "UTF-16").encode("utf-16"))
    assert load_scene(utf16, check_files=False).instance_count == 1


@pytest.mark.vulkan
def test_several_transforms_unknown_names_are_warnings(tmp_path: Path) -> None:
    path = write_scene(tmp_path, '<transform><translate x="0.5"/></transform>'
                       '<transform><scale x="0.5" y="0.5" z="0.5"/></transform>'
                       '<sound volume="3"/>' + lit_sphere().replace("<model ", '<model size="2" '),
                       f'<light {FRONT} colour="red"/>')
    scene = load_scene(path)
    w = " | ".join(lines_of(scene))
    assert "more than one <transform> in a group; they are applied in order" in w
    assert "unknown element <sound> inside <group> (ignored)" in w
    assert 'unknown attribute "size" on <model> (ignored)' in w
    assert 'unknown attribute "colour" on <light> (ignored)' in w
    np.testing.assert_allclose(scene.evaluate(0).world[0][0, :], (0.5, 0, 0, 0.5))
    img = vkengine.render(path)[..., :3]
    assert img[:, :44].max() == 0 and img[48, 60].min() > 150  # moved right, half size


def test_a_second_element_of_a_kind_is_a_warning_and_the_first_is_used(tmp_path: Path) -> None:
    path = tmp_path / "twice.xml"
    path.write_text('<world>' + LIT + '\n<window width="100" height="80"/>\n<window width="10"/>\n'
                    '<camera><position x="1" y="2" z="9"/><position x="0"/></camera>\n'
                    "<camera/>\n<group><models><model file=\"m.3d\">\n"
                    '<color><diffuse R="100"/><diffuse R="5"/><shininess value="9"/>'
                    '<shininess value="10"/></color>\n<color/></model></models></group>\n'
                    "</world>\n")
    scene = load_scene(path, check_files=False)
    assert lines_of(scene) == [f"{path}:3: a second <window> (ignored)",
                               f"{path}:4: a second <position> (ignored)",
                               f"{path}:5: a second <camera> (ignored)",
                               f"{path}:7: a second <diffuse> (ignored)",
                               f"{path}:7: a second <shininess> (ignored)",
                               f"{path}:8: a second <color> (ignored)"]
    assert (scene.width, scene.height) == (100, 80)
    np.testing.assert_array_equal(scene.camera.position, (1, 2, 9))
    np.testing.assert_allclose(scene.materials[0].diffuse[0] * 255, 100, rtol=1e-6)
    assert scene.materials[0].shininess == 9
