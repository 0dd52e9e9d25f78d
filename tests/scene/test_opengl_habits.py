"""Scenes as students wrote them, round 2 (issue 21): their engines were C++ over
immediate-mode OpenGL, walking a group's children in document order, changing OpenGL state
as they met each element and reading numbers with atof. Each class has small scenes of the
same shape as theirs, loaded and, where the picture changes, rendered under the validation
layer (the pictures are saved in tests/_artifacts/opengl_habits/)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from conftest import ARTIFACTS, ROOT
from helpers.scenes import render_saved

from generator import sphere, write_model
from vkengine.errors import SceneError
from vkengine.scene import Scene, load_scene
from vkengine.scene.doc import DOC, PARTS, part, regenerate
from vkengine.scene.loader import check_scene
from vkengine.scene.schema import dialects_markdown

pytestmark = pytest.mark.cpu

SHOTS = ARTIFACTS / "opengl_habits"
# 240 x 80 pixels, the camera 8 units away: 8.66 pixels a unit, (0, 0) at pixel (120, 40).
W, H, PX = 240, 80, 120 / (8 * np.tan(np.radians(30)) * 3)
CAMERA = ('<camera><position x="0" y="0" z="8"/><lookAt x="0" y="0" z="0"/>'
          '<up x="0" y="1" z="0"/><projection fov="60" near="1" far="100"/></camera>')
FRONT = '<lights><light type="directional" dirx="0" diry="0" dirz="1"/></lights>'


def scene(tmp: Path, body: str, lights: str = "", name: str = "scene.xml") -> Path:
    """``tmp/name``: ``body`` (one element a line) in a world with a unit sphere model."""
    if not (tmp / "sphere.3d").exists():
        write_model(tmp / "sphere.3d", sphere(1, 16, 8))
    path = tmp / name
    path.write_text(f'<world>\n<window width="{W}" height="{H}"/>\n{CAMERA}\n{lights}\n'
                    f"{body}\n</world>\n")
    return path


def loaded(tmp: Path, body: str, lights: str = "") -> tuple[Path, Scene]:
    """``scene(tmp, body, lights)`` and the scene loaded from it (its files unchecked)."""
    path = scene(tmp, body, lights)
    return path, load_scene(path, check_files=False)


def render(path: Path, shot: str) -> np.ndarray:
    return render_saved(path, SHOTS, shot)[..., :3].astype(int)


def block(img: np.ndarray, x: float, y: float = 0.0) -> np.ndarray:
    """The pixels of the unit sphere at (x, y), as (K, 3)."""
    cx, cy = round(W / 2 + x * PX), round(H / 2 - y * PX)
    r = int(PX) + 1
    return img[cy - r:cy + r + 1, cx - r:cx + r + 1].reshape(-1, 3)


def colours(img: np.ndarray, x: float, y: float = 0.0) -> set[tuple[int, ...]]:
    """The distinct colours of the lines drawn where the sphere at (x, y) is."""
    px = block(img, x, y)
    return {tuple(c) for c in px[px.max(axis=1) > 0].tolist()}


def centre(img: np.ndarray, x: float, y: float = 0.0) -> list[int]:
    return img[round(H / 2 - y * PX), round(W / 2 + x * PX)].tolist()


def at(x: float = 0.0, y: float = 0.0, model: str = '<model file="sphere.3d"/>') -> str:
    return (f'<group>\n<transform><translate x="{x}" y="{y}"/></transform>\n'
            f"<models>\n{model}\n</models>\n</group>")


def line_of(path: Path, needle: str) -> int:
    return next(i for i, ln in enumerate(path.read_text().splitlines(), 1) if needle in ln)


# ------------------------------------------------------------------ 1. colour outside a model

# A <color> directly in <group> (0..1), in <models> before the model (R G B 0..255), in a
# <transform> (inherited by the nested group), a model with its own colour, and a model
# after the coloured group ended.
COLOURED = "\n".join([
    "<group>",
    '<color r="1" g="0.6" b="0"/>',
    at(-6),
    '<group>\n<transform><translate x="-2"/></transform>\n<models>\n'
    '<color R="0" G="0" B="255"/>\n<model file="sphere.3d"/>\n</models>\n</group>',
    '<group>\n<transform><translate x="2"/>\n<color r="0" g="1" b="0"/>\n</transform>\n'
    f"{at()}\n</group>",
    at(6, model='<model file="sphere.3d"><color><diffuse R="255" G="0" B="0"/></color>'
       "</model>"),
    "</group>",
    at(0, -3),
])


@pytest.mark.vulkan
def test_colour_outside_a_model_colours_the_models_after_it_without_lights(
        tmp_path: Path) -> None:
    path = scene(tmp_path, COLOURED)
    img = render(path, "glcolor_unlit")
    # Before the fix every body was white: the <color>s were ignored. Since issue 30 a scene
    # without lights that has colours is drawn filled and unlit, each model in its flat
    # colour (tests/scene/test_student_habits.py): the bodies are discs, not wireframes.
    assert colours(img, -6) == {(255, 153, 0)}
    assert colours(img, -2) == {(0, 0, 255)}
    assert colours(img, 2) == {(0, 255, 0)}       # a nested group inherits it
    assert colours(img, 6) == {(255, 0, 0)}       # its own <color>: its diffuse, flat
    assert colours(img, 0, -3) == {(255, 255, 255)}  # the colour ended with its group
    assert (block(img, 2) == (0, 255, 0)).all(axis=1).mean() > 0.5   # filled
    s = load_scene(path)
    assert all(m.flat for m in s.materials)
    w = s.warnings
    lines = [line_of(path, t) for t in ('g="0.6"', 'G="0"', 'g="1"')]
    assert w.pop() == (f"{path}:1: no <lights>, but textures or colours: drawn filled and "
                       "unlit (textures at full brightness, colours flat, models without "
                       "either white), as the students' engines drew such scenes; add "
                       "<lights> to light them")
    assert len(w) == 3
    assert w[0] == (f"{path}:{lines[0]}: <color> outside a <model> is the current colour, as "
                    "glColor: the models after it take it (drawn in the flat colour (255, 153, "
                    f"0) of 0..255, as glColor without lights): sphere.3d (line {lines[0] + 4})")
    assert w[1].startswith(f"{path}:{lines[1]}: <color> outside a <model>")
    assert w[1].endswith(f"sphere.3d (line {lines[1] + 1})")
    assert w[2].startswith(f"{path}:{lines[2]}: <color> outside a <model>")
    assert w[2].endswith(f"sphere.3d (line {lines[2] + 5})")


@pytest.mark.vulkan
def test_colour_outside_a_model_is_the_diffuse_colour_with_lights(tmp_path: Path) -> None:
    img = render(scene(tmp_path, COLOURED, FRONT), "glcolor_lit")
    # The same bodies, each with its colour written inside its model: the same picture.
    own = COLOURED.replace('<color r="1" g="0.6" b="0"/>', "")
    for rgb, x in (("255 153 0", -6), ("0 0 255", -2), ("0 255 0", 2)):
        r, g, b = rgb.split()
        own = own.replace(at(x), at(x, model=f'<model file="sphere.3d"><color><diffuse R="{r}" '
                                               f'G="{g}" B="{b}"/></color></model>'), 1)
    own = (own.replace('<color R="0" G="0" B="255"/>\n<model file="sphere.3d"/>',
                       '<model file="sphere.3d"><color><diffuse R="0" G="0" B="255"/></color>'
                       "</model>")
              .replace('<color r="0" g="1" b="0"/>\n</transform>\n' + at(),
                       "</transform>\n" + at(model='<model file="sphere.3d"><color><diffuse '
                                             'R="0" G="255" B="0"/></color></model>')))
    want = render(scene(tmp_path, own, FRONT, "own.xml"), "glcolor_lit_own")
    np.testing.assert_array_equal(img, want)
    r, g, b = centre(img, -6)   # ambient 50 + the diffuse (255, 153, 0) lit from the front
    assert r > 240 and 150 < g < 210 and b == 50
    r, g, b = centre(img, 6)    # its own red
    assert r > 240 and g == b == 50
    assert min(centre(img, 0, -3)) > 220


def test_a_glcolor_between_models_colours_the_later_ones(tmp_path: Path) -> None:
    # <color r g b/> after a self-closed model is glColor for what follows (a <color> with
    # children there still belongs to that model, tests/scene/test_scene_dialects.py).
    body = ('<group>\n<models>\n<model file="a.3d"/>\n<color r="0" g="0" b="1"/>\n'
            '<model file="b.3d"/>\n<model file="c.3d"/>\n</models>\n</group>\n'
            '<group>\n<color r="1" g="0" b="0"/>\n</group>')
    path, s = loaded(tmp_path, body)
    # Without lights and with colours every model is flat (issue 30): a.3d white.
    assert [s.materials[i].emissive.tolist() for i in s.instance_material] == [
        [1, 1, 1], [0, 0, 1], [0, 0, 1]]
    b, c = line_of(path, "b.3d"), line_of(path, "c.3d")
    assert s.warnings[0].startswith(f"{path}:{b - 1}: <color> outside a <model>")
    assert s.warnings[0].endswith(f"b.3d (line {b}), c.3d (line {c})")
    n = line_of(path, '<color r="1"')
    assert s.warnings[1] == (f"{path}:{n}: <color> outside a <model> "
                             "colours no model: none after it in its group takes it (a model's "
                             "own <color> wins)")
    # the same with lights: the diffuse colour
    path, s = loaded(tmp_path, body, FRONT)
    np.testing.assert_array_equal(s.materials[s.instance_material[1]].diffuse, (0, 0, 1))
    assert s.materials[s.instance_material[0]].diffuse[0] == np.float32(200 / 255)


def test_glcolor_forms_and_ranges(tmp_path: Path) -> None:
    body = ('<group>\n<color r="0.5" g="1" b="2"/>\n<models><model file="a.3d"/></models>\n'
            '<color r="300" g="-4"/>\n<models><model file="b.3d"/></models>\n'
            '<models><model file="c.3d"><color r="1" g="1" b="0"/></model></models>\n</group>')
    path, s = loaded(tmp_path, body)
    flat = [(s.materials[i].emissive * 255).round(3).tolist() for i in s.instance_material]
    # 2 > 1: the 0..255 scale; clamped as glColor clamps; a missing component is 0; a
    # <color r g b/> inside a model is the model's own glColor
    assert flat == [[0.5, 1, 2], [255, 0, 0], [255, 255, 0]]
    w = [m for m in s.warnings if "outside 0.." in m]
    n = line_of(path, 'r="300"')
    assert w == [f"{path}:{n}: <color> r=300 is outside 0..255: taken as 255, as glColor clamps it",
                 f"{path}:{n}: <color> g=-4 is outside 0..255: taken as 0, as glColor clamps it"]


# ------------------------------------------------------------------ 2. numbers written loosely

@pytest.mark.vulkan
def test_loose_numbers_take_the_leading_number_as_atof(tmp_path: Path) -> None:
    loose = scene(tmp_path, '<group>\n<transform>\n<translate x="4/1.39" y="1,5"/>\n'
                  "<rotate angle=\"90'\" z=\"1\"/>\n</transform>\n"
                  '<models><model file="sphere.3d"/></models>\n</group>', FRONT)
    s = load_scene(loose)
    t, r = line_of(loose, "<translate"), line_of(loose, "<rotate")
    assert s.warnings == [
        f"{loose}:{t}: <translate> x: took 4 from '4/1.39', as C's atof reads it (ignored: "
        '"/1.39")',
        f"{loose}:{t}: <translate> y: took 1 from '1,5', as C's atof reads it (ignored: \",5\")",
        f"{loose}:{r}: <rotate> angle: took 90 from '90'', as C's atof reads it (ignored: "
        '"\'")']
    plain = scene(tmp_path, '<group>\n<transform>\n<translate x="4" y="1"/>\n'
                  '<rotate angle="90" z="1"/>\n</transform>\n'
                  '<models><model file="sphere.3d"/></models>\n</group>', FRONT, "plain.xml")
    img = render(loose, "atof")
    np.testing.assert_array_equal(img, render(plain, "atof_plain"))
    assert min(centre(img, 4, 1)) > 220 and centre(img, 0) == [0, 0, 0]


@pytest.mark.parametrize(("value", "number", "warned"), [
    ("150'", 150.0, True), ("-2.5e1x", -25.0, True), (".5.5", 0.5, True), ("1e", 1.0, True),
    ("1_000", 1.0, True), ("0x10", 16.0, False), ("+3 4", 3.0, True), ("7.", 7.0, False),
])
def test_atof_prefixes(tmp_path: Path, value: str, number: float, warned: bool) -> None:
    path = tmp_path / "n.xml"
    path.write_text(f'<world><group><transform><translate x="{value}"/></transform>'
                    '<models><model file="m.3d"/></models></group></world>')
    s = load_scene(path, check_files=False)
    assert s.evaluate(0).world[0][0, 3] == np.float32(number)
    assert len(s.warnings) == int(warned)


@pytest.mark.parametrize("value", ["abc", "/2", ",5", "-", "e5", "١٢"])
def test_no_leading_number_is_still_an_error(tmp_path: Path, value: str) -> None:
    path = tmp_path / "n.xml"
    path.write_text(f'<world>\n<group><transform>\n<translate x="{value}"/>\n</transform>'
                    '<models><model file="m.3d"/></models></group></world>')
    with pytest.raises(SceneError, match=f'^{path}:3: <translate> x=".*" is not a number$'):
        load_scene(path, check_files=False)


# ------------------------------------------------------------------ 3. transform after models

@pytest.mark.vulkan
def test_a_transform_after_models_moves_only_the_later_ones(tmp_path: Path) -> None:
    sequential = scene(tmp_path, "\n".join([
        "<group>", '<models><model file="sphere.3d"/></models>',
        '<transform><translate x="3"/></transform>',
        '<models><model file="sphere.3d"/></models>', at(0, 2.5),
        '<transform><translate x="3"/></transform>',
        '<models><model file="sphere.3d"/></models>', "</group>"]), FRONT)
    s = load_scene(sequential)
    line, second = (i for i, ln in enumerate(sequential.read_text().splitlines(), 1)
                    if ln == '<transform><translate x="3"/></transform>')
    seq = (f"<transform> after models of its group (line {line - 1}): the picture depends "
           "on the order: as models follow it too, the group is read in document order, as the "
           "students' OpenGL engines drew it: the models and groups before it are drawn "
           "without it, those after it with it (write the <transform> first to move them all)")
    assert s.warnings == [
        f"{sequential}:{line}: {seq}",
        f"{sequential}:{second}: more than one <transform> in a group; they are applied in "
        "order",
        f"{sequential}:{second}: {seq}"]
    np.testing.assert_allclose([w[:3, 3] for w in s.evaluate(0).world],
                               [(0, 0, 0), (3, 0, 0), (3, 2.5, 0), (6, 0, 0)])
    # the same bodies, each in a group of its own with its transform first
    apart = scene(tmp_path, "\n".join([at(0), at(3), at(3, 2.5), at(6)]), FRONT, "apart.xml")
    img = render(sequential, "sequential")
    np.testing.assert_array_equal(img, render(apart, "sequential_apart"))
    assert min(centre(img, 0)) > 200 and min(centre(img, 6)) > 200 and centre(img, -3) == [0, 0, 0]
    assert load_scene(apart).warnings == []


@pytest.mark.vulkan
def test_a_transform_after_the_only_models_still_moves_the_whole_group(tmp_path: Path) -> None:
    # No models after it: nothing a sequential engine would split, and the engines that drew
    # such a file as meant read the transform first; the course's rule, with a warning.
    late = scene(tmp_path, '<group>\n<models><model file="sphere.3d"/></models>\n'
                 f"{at(0, 2)}\n"
                 '<transform><translate x="3"/></transform>\n</group>', FRONT)
    s = load_scene(late)
    line = line_of(late, '<translate x="3"/>')
    assert s.warnings == [
        f"{late}:{line}: <transform> after models of its group (line {line - 7}): applied to "
        "the whole group, as if written first (an engine that draws in document order would "
        "not move what comes before it; write the <transform> first)"]
    np.testing.assert_allclose([w[:3, 3] for w in s.evaluate(0).world], [(3, 0, 0), (3, 2, 0)])
    first = scene(tmp_path, '<group>\n<transform><translate x="3"/></transform>\n'
                  f'<models><model file="sphere.3d"/></models>\n{at(0, 2)}\n</group>', FRONT,
                  "first.xml")
    np.testing.assert_array_equal(render(late, "transform_last"), render(first, "transform_first"))
    assert load_scene(first).warnings == []


def test_timed_ops_after_models_keep_the_earlier_models_still(tmp_path: Path) -> None:
    # A curve then a timed rotate with models between: the rotate is not fused into the
    # curve's node, so the models between follow the curve without spinning.
    pts = "".join(f'<point x="{x}" y="{y}"/>' for x, y in ((2, 0), (0, 2), (-2, 0), (0, -2)))
    path = tmp_path / "timed.xml"
    path.write_text(f'<world><group><transform><translate time="4">{pts}</translate>'
                    '</transform><models><model file="a.3d"/></models><transform>'
                    '<rotate time="2" z="1"/></transform><models><model file="b.3d"/>'
                    "</models></group></world>")
    s = load_scene(path, check_files=False)
    a, b = s.evaluate(0.5).world
    np.testing.assert_allclose(a[:3, 3], b[:3, 3], atol=1e-6)
    np.testing.assert_allclose(a[:3, :3], np.eye(3), atol=1e-6)
    np.testing.assert_allclose(b[:3, :3] @ (1, 0, 0), (0, 1, 0), atol=1e-6)  # a quarter turn


# ------------------------------------------------------------------ 4. limits OpenGL accepts

def spot_scene(tmp: Path, cutoff: str, dirz: str = "-1", name: str = "spot.xml") -> Path:
    return scene(tmp, at(), '<lights><light type="spot" posx="0" posy="0" posz="3" dirx="0" '
                 f'diry="0" dirz="{dirz}" cutoff="{cutoff}"/></lights>', name)


@pytest.mark.vulkan
def test_a_cutoff_0_spot_renders_and_lights_only_its_axis(tmp_path: Path) -> None:
    zero = spot_scene(tmp_path, "0")
    s = load_scene(zero)   # before the fix: "must be in (0, 180]"
    assert s.lights[0].cutoff == 0.0
    assert s.warnings == [f"{zero}:4: spot cutoff 0 lights only the exact axis of the spot, "
                          "as in OpenGL: nothing this light lights will show"]
    img = render(zero, "cutoff_0")
    away = render(spot_scene(tmp_path, "0", "1", "away.xml"), "cutoff_0_away")
    np.testing.assert_array_equal(img, away)          # nothing of the light shows
    sphere_px = block(img, 0)
    assert (sphere_px == 50).all(axis=1).sum() > 150   # the material's ambient
    wide = render(spot_scene(tmp_path, "10", name="ten.xml"), "cutoff_10")
    assert min(centre(wide, 0)) > 240


def test_cutoffs_opengl_refuses_warn_and_impossible_ones_are_errors(tmp_path: Path) -> None:
    wide = spot_scene(tmp_path, "120")
    assert load_scene(wide).warnings == [
        f"{wide}:4: spot cutoff 120: OpenGL refuses cutoffs between 90 and 180 (an OpenGL "
        "engine keeps 180 and lights all around); drawn as a cone of 120 degrees about the "
        "axis"]
    for bad in ("-1", "180.5"):
        with pytest.raises(SceneError, match=f"spot cutoff {bad} must be in \\[0, 180\\]"):
            load_scene(spot_scene(tmp_path, bad))
    assert load_scene(spot_scene(tmp_path, "180")).warnings == []


@pytest.mark.vulkan
def test_colours_and_shininess_beyond_the_course_range_are_drawn_as_written(
        tmp_path: Path) -> None:
    side = ('<lights><light type="directional" dirx="0.8660254" diry="0" dirz="0.5">'
            '<specular R="0" G="0" B="0"/></light></lights>')

    def model(r: str, shine: str = "0") -> str:
        return at(model=f'<model file="sphere.3d"><color><diffuse R="{r}" G="0" B="0"/>'
                  f'<ambient R="0" G="0" B="0"/><shininess value="{shine}"/></color></model>')

    bright = scene(tmp_path, model("400", "200"), side)
    s = load_scene(bright)   # before the fix: errors
    assert [w.split(": ", 1)[1] for w in s.warnings] == [
        "<diffuse> value 400 is outside 0..255: drawn as written, as OpenGL does (it does not "
        "clamp material and light colours)",
        "shininess 200 is outside 0..128, which OpenGL refuses (an OpenGL engine keeps its "
        "previous shininess): drawn as written"]
    assert s.materials[0].shininess == 200.0
    np.testing.assert_allclose(s.materials[0].diffuse[0], 400 / 255, rtol=1e-6)
    img = render(bright, "diffuse_400")
    usual = render(scene(tmp_path, model("255"), side, "usual.xml"), "diffuse_255")
    # facing the camera, the light comes in at 60 degrees: about half of the diffuse colour,
    # which 400 makes 400 / 255 times as bright (before the fix it was clamped to 255)
    lo, hi = centre(usual, 0)[0], centre(img, 0)[0]
    assert 110 < lo < 160 and abs(hi - lo * 400 / 255) <= 2
    with pytest.raises(SceneError, match=r"shininess -1 is outside 0\.\.128 \(a negative"):
        load_scene(scene(tmp_path, model("255", "-1"), side, "neg.xml"))


# ------------------------------------------------------------------ 6. the checker

def test_a_known_element_in_the_wrong_place_says_where_it_belongs(tmp_path: Path) -> None:
    path = tmp_path / "where.xml"
    write_model(tmp_path / "m.3d", sphere(1, 8, 4))
    path.write_text('<world>\n<color r="1"/>\n<camera><color/><lookat/></camera>\n'
                    '<group><models><model file="m.3d"/></models>\n<texture file="t.png"/>\n'
                    "<colr/>\n</group>\n<lights><light type=\"point\" posx=\"0\" posy=\"0\" "
                    'posz="0"><texture/></light></lights>\n</world>\n')
    diag = check_scene(path, open_files=False)
    got = [ln.split(": warning: ", 1)[1] for ln in diag.report_lines() if "warning" in ln]
    assert got == [
        # (a <light> takes a <color> since issue 30)
        "<color> does not belong inside <world> (ignored); <color> belongs inside <light>, "
        "<group>, <transform>, <models> or <model>",
        "<color> does not belong inside <camera> (ignored); <color> belongs inside <light>, "
        "<group>, <transform>, <models> or <model>",
        "<texture> does not belong inside <group> (ignored); <texture> belongs inside <model>",
        "unknown element <colr> inside <group> (ignored); did you mean <color>?",
        "<texture> does not belong inside <light> (ignored); <texture> belongs inside <model>",
    ]
    assert not any("did you mean <color>?" in g and g.startswith("<color>") for g in got)
    done = subprocess.run([sys.executable, "-m", "vkengine", "check", "--no-files", str(path)],
                          capture_output=True, text=True, timeout=120, cwd=ROOT)
    assert done.returncode == 0, done.stderr
    assert (f"{path}:2:1: warning: <color> does not belong inside <world> (ignored); <color> "
            "belongs inside <light>, <group>, <transform>, <models> or <model>") in done.stdout
    # a misspelt name whose nearest element does not belong here says where that one does
    path.write_text("<world><colour/></world>")
    (line,) = check_scene(path).report_lines()[:1]
    assert line.endswith("unknown element <colour> inside <world> (ignored); did you mean "
                         "<color>? (<color> belongs inside <light>, <group>, <transform>, "
                         "<models> or <model>)")


# ------------------------------------------------------------------ documentation

def test_the_dialect_table_is_the_generated_one() -> None:
    text = DOC.read_text()
    start, end, _ = PARTS[0]
    assert part(text, start, end) == dialects_markdown()
    assert regenerate(text) == text
    for rule in ("1/1.39", "glColor", "`<transform>`", 'cutoff="0"', "atof",
                 "in the wrong place"):
        assert rule in dialects_markdown(), rule
    done = subprocess.run([sys.executable, "-m", "vkengine.scene.doc", "--check"],
                          capture_output=True, text=True, timeout=120, cwd=ROOT)
    assert done.returncode == 0 and "up to date" in done.stdout, done.stdout + done.stderr
