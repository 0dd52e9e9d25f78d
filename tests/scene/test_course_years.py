"""Every year's course syntax (issue 30 §4): the statements of 2017/18 to 2019/20 (one text,
also written by groups of 2020/21) describe a ``<scene>`` root, transforms directly in a
``<group>``, ``<rotate angle axisX axisY axisZ>``, upper-case ``X Y Z`` and colours and
texture as ``<model>`` attributes (``diffR="0.8"``, 0..1); the statements of 2020/21 on,
today's ``<world>``. Small files written after the statements' examples are read and drawn
as the same scene written in today's syntax (the pictures are saved in
tests/_artifacts/course_years/)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from conftest import ARTIFACTS
from PIL import Image

import vkengine
from generator import sphere, write_model
from vkengine.scene import load_scene
from vkengine.scene.legacy import ROOTS
from vkengine.scene.schema import DIALECTS
from vkengine.scene.years import YEARS

pytestmark = pytest.mark.cpu

SHOTS = ARTIFACTS / "course_years"
SIZE = (120, 90)
POINTS = "".join(f'<point X="{x}" Y="0" Z="{z}"/>' for x, z in ((1, 0), (0, 1), (-1, 0), (0, -1)))
CAMERA = ('<camera><position x="0" y="1" z="6"/><lookAt x="0" y="0" z="0"/>'
          '<up x="0" y="1" z="0"/><projection fov="60" near="1" far="100"/></camera>')
OLD = f"""<scene>
 {CAMERA}
 <lights><light type="POINT" posX="0" posY="0" posZ="8"/></lights>
 <group>
  <translate X="-1.5" Y="0" Z="0"/>
  <rotate angle="90" axisX="0" axisY="1" axisZ="0"/>
  <scale X="0.6" Y="0.6" Z="0.6"/>
  <models>
   <model file="ball.3d" diffR="0.8" diffG="0.2" diffB="0.2" specR="1" specG="1" specB="1"
          shin="20"/>
  </models>
  <group>
   <translate time="4">{POINTS}</translate>
   <rotate time="5" axisX="0" axisY="1" axisZ="0"/>
   <models><model file="ball.3d" texture="brick.png"/></models>
  </group>
 </group>
 <group>
  <translate X="1.8"/>
  <models><model file="ball.3d" emisR="0.1" emisG="0.3" emisB="0.9"/></models>
 </group>
</scene>
"""
NEW = f"""<world>
 {CAMERA}
 <lights><light type="point" posx="0" posy="0" posz="8"/></lights>
 <group>
  <transform>
  <translate x="-1.5" y="0" z="0"/>
  <rotate angle="90" x="0" y="1" z="0"/>
  <scale x="0.6" y="0.6" z="0.6"/>
  </transform>
  <models>
   <model file="ball.3d"><color><diffuse R="204" G="51" B="51"/>
          <specular R="255" G="255" B="255"/><shininess value="20"/></color></model>
  </models>
  <group>
   <transform><translate time="4">{POINTS.replace(' X=', ' x=').replace(' Z=', ' z=')}
   </translate><rotate time="5" x="0" y="1" z="0"/></transform>
   <models><model file="ball.3d"><texture file="brick.png"/></model></models>
  </group>
 </group>
 <group>
  <transform><translate x="1.8"/></transform>
  <models><model file="ball.3d"><color><emissive R="25.5" G="76.5" B="229.5"/></color>
  </model></models>
 </group>
</world>
"""


def files(tmp_path: Path) -> None:
    write_model(tmp_path / "ball.3d", sphere(1, 24, 12))
    Image.new("RGB", (8, 8), (40, 220, 90)).save(tmp_path / "brick.png")


@pytest.mark.vulkan
def test_the_2017_to_2020_syntax_is_read_as_its_statement_describes(tmp_path: Path) -> None:
    files(tmp_path)
    old, new = tmp_path / "old.xml", tmp_path / "new.xml"
    old.write_text(OLD)
    new.write_text(NEW)
    s = load_scene(old)   # before: "the root element is <scene>, expected <world>"
    assert s.warnings == [
        f"{old}:1: <scene>: the course's syntax of 2017/18 to 2019/20, read as its statement "
        "describes it (transforms directly in <group>, rotate axisX axisY axisZ, colours as "
        "diffR ... on the 0..1 scale and texture as attributes of <model>); without a "
        "<camera>, it is seen from (1, 1, 1), as the 2020/21 statement's (10, 10, 10), far "
        "enough to hold the whole scene"]
    assert load_scene(new).warnings == []
    assert s.instance_count == 3 and s.animated
    for t in (0.0, 1.5):
        img = vkengine.render(old, t, SIZE)
        SHOTS.mkdir(parents=True, exist_ok=True)
        Image.fromarray(img).save(SHOTS / f"scene_2017_t{t:g}.png")
        np.testing.assert_array_equal(img, vkengine.render(new, t, SIZE))
        assert len(np.unique(img[..., :3].reshape(-1, 3), axis=0)) > 20   # lit, textured


@pytest.mark.vulkan
def test_phase_1_of_2017_models_directly_in_scene(tmp_path: Path) -> None:
    files(tmp_path)
    old = tmp_path / "phase1.xml"
    old.write_text(f'<scene>\n{CAMERA}\n <model file="ball.3d" />\n <model file="ball.3d" />\n'
                   "</scene>\n")
    new = tmp_path / "phase1_new.xml"
    new.write_text(f'<world>{CAMERA}<group><models><model file="ball.3d"/><model file="ball.3d"/>'
                   "</models></group></world>")
    s = load_scene(old)
    assert s.instance_count == 2 and len(s.warnings) == 1
    img = vkengine.render(old, 0, SIZE)
    Image.fromarray(img).save(SHOTS / "phase1_2017.png")
    np.testing.assert_array_equal(img, vkengine.render(new, 0, SIZE))
    assert set(np.unique(img[..., :3])) == {0, 255}   # the course's white wireframe


@pytest.mark.vulkan
def test_a_scene_without_camera_is_framed(tmp_path: Path) -> None:
    # The 2017/18 syntax has no camera: a solar system 40 units wide, seen from (1, 1, 1)
    # (the course's default camera, at (0, 0, 5), would stand inside the sun).
    write_model(tmp_path / "ball.3d", sphere(1, 24, 12))
    path = tmp_path / "solar.xml"
    path.write_text('<scene>\n<group><scale X="6" Y="6" Z="6"/><models><model file="ball.3d"/>'
                    '</models></group>\n<group><translate X="20"/><models>'
                    '<model file="ball.3d"/></models></group>\n'
                    '<group><translate Z="-20"/><models><model file="ball.3d"/></models>'
                    "</group>\n</scene>\n")
    s = load_scene(path)
    assert not s.camera_written
    img = vkengine.render(path, 0, SIZE)
    Image.fromarray(img).save(SHOTS / "framed_2017.png")
    drawn = img[..., :3].max(axis=2) > 0
    ys, xs = np.nonzero(drawn)
    assert drawn.mean() > 0.02
    assert xs.min() > 2 and xs.max() < SIZE[0] - 3 and ys.min() > 2 and ys.max() < SIZE[1] - 3
    # the sun in the middle; the planets on either side of it
    assert drawn[SIZE[1] // 2, SIZE[0] // 2]


def test_axis_and_align_spellings_in_every_year(tmp_path: Path) -> None:
    files(tmp_path)
    path = tmp_path / "axis.xml"
    body = ('<world><group><transform><translate time="4" {align}>' + POINTS +
            '</translate><rotate angle="90" {axis}/></transform>'
            '<models><model file="ball.3d"/></models></group></world>')
    path.write_text(body.format(align='alignAxis="true"', axis='axisX="0" axisY="0" axisZ="1"'))
    s = load_scene(path)
    assert s.warnings == [] and s.paths[0].align
    plain = tmp_path / "plain.xml"
    plain.write_text(body.format(align='align="true"', axis='x="0" y="0" z="1"'))
    np.testing.assert_allclose(s.evaluate(1.2).world, load_scene(plain).evaluate(1.2).world)
    # <scale scaleX= .../> of some groups (2020/21)
    path.write_text('<world><group><transform><scale scaleX="2" scaleY="3" scaleZ="4"/>'
                    '</transform><models><model file="ball.3d"/></models></group></world>')
    s = load_scene(path)
    assert s.warnings == [] and np.diag(s.evaluate(0).world[0]).tolist() == [2, 3, 4, 1]


def test_the_dialect_table_covers_every_year() -> None:
    # Each course year has its row in the table of docs/scene-format.md, saying how it is read.
    years = [y for y, *_ in YEARS]
    assert years == ["2017/18", "2018/19", "2019/20", "2020/21", "2021/22", "2022/23",
                     "2023/24", "2024/25"]
    assert all(all(row) for row in YEARS)
    assert set(ROOTS) == {"world", "scene"}
    assert any("axisX" in w for w, _ in DIALECTS)


@pytest.mark.vulkan
def test_unquoted_values_of_the_2020_statement_as_tinyxml_reads_them(tmp_path: Path) -> None:
    files(tmp_path)
    # The 2020/21 statement's example, as written there (also `y=1,`).
    text = ("<world>\n<camera>\n<position x=0 y=0 z=6 />\n<lookAt x=0 y=0 z=0 />\n"
            "<up x=0 y=1, z=0 />\n<projection fov=60 near=1 far=1000 />\n</camera>\n"
            "<group>\n<transform>\n<translate x=1  y=0 z =0 />\n</transform>\n<models>\n"
            '<model file="ball.3d" />\n</models>\n</group>\n</world>\n')
    path = tmp_path / "unquoted.xml"
    path.write_text(text)
    s = load_scene(path)   # before: "XML syntax error: not well-formed (invalid token)"
    assert s.warnings[0] == (f"{path}:3: attribute values without quotes (x=10): not XML, read "
                             'as TinyXML reads them, with the quotes added; write x="10"')
    assert "took 1 from '1,'" in s.warnings[1]
    quoted = tmp_path / "quoted.xml"
    quoted.write_text(
        '<world>\n<camera>\n<position x="0" y="0" z="6" />\n<lookAt x="0" y="0" z="0" />\n'
        '<up x="0" y="1" z="0" />\n<projection fov="60" near="1" far="1000" />\n</camera>\n'
        '<group>\n<transform>\n<translate x="1" y="0" z="0" />\n</transform>\n<models>\n'
        '<model file="ball.3d" />\n</models>\n</group>\n</world>\n')
    img = vkengine.render(path, 0, SIZE)
    Image.fromarray(img).save(SHOTS / "unquoted_2020.png")
    np.testing.assert_array_equal(img, vkengine.render(quoted, 0, SIZE))
    # Broken otherwise, it stays the syntax error it was.
    path.write_text(text.replace("</group>", ""))
    try:
        load_scene(path)
    except vkengine.SceneError as err:
        assert "XML syntax error" in str(err)
    else:
        raise AssertionError("a broken file loaded")


def test_old_lights_and_colour_spellings(tmp_path: Path) -> None:
    files(tmp_path)
    path = tmp_path / "lights.xml"
    path.write_text('<scene><lights>\n<light type="SPOT" angle="30" posZ="8"/>\n'
                    '<light type="POINT" ambiR="0.2" ambiG="0.2" ambiB="0.2" posY="3"/>\n'
                    '<light type="DIRECTIONAL"/>\n<light type="SPOT" posZ="5" dirZ="-1"/>\n'
                    '</lights><group><models><model file="ball.3d" emitR="1" emitG="0" '
                    'emitB="0" shine="30"/></models></group></scene>')
    s = load_scene(path)
    assert len(s.warnings) == 1   # the syntax's own line: every attribute was read
    spot, point, sun, wide = s.lights
    assert spot.cutoff == 30 and spot.position.tolist() == [0, 0, 8]
    assert spot.direction.tolist() == [0, 0, -1]          # OpenGL's default spot direction
    np.testing.assert_allclose(point.ambient, 0.2, rtol=1e-6)
    assert point.position.tolist() == [0, 3, 0]           # a coordinate not written is 0
    assert sun.direction.tolist() == [0, 0, 1]            # OpenGL's default light position
    assert wide.cutoff == 180                             # GL_SPOT_CUTOFF's default
    m = s.materials[0]
    assert m.emissive.tolist() == [1, 0, 0] and m.shininess == 30


def test_a_lights_x_y_z_is_its_position_in_the_old_syntax_only(tmp_path: Path) -> None:
    files(tmp_path)
    path = tmp_path / "xyz.xml"
    body = ('<{root}><lights><light type="POINT" X="1" Y="2" Z="3"/></lights><group><models>'
            '<model file="ball.3d"/></models></group></{root}>')
    path.write_text(body.format(root="scene"))
    assert load_scene(path).lights[0].position.tolist() == [1, 2, 3]
    path.write_text(body.format(root="world"))   # today's syntax: posX posY posZ
    try:
        load_scene(path)
    except vkengine.SceneError as err:
        assert 'needs attribute "posx"' in str(err)
    else:
        raise AssertionError("x y z were read as a position in <world>")


def test_values_in_the_typographic_quotes_of_the_statements_pdf(tmp_path: Path) -> None:
    files(tmp_path)
    # Copied from the 2017/18 statement's PDF: <model file=”sphere.3d” />.
    path = tmp_path / "curly.xml"
    path.write_text("<scene>\n <model file=\u201dball.3d\u201d />\n"
                    " <model file=\u201cball.3d\u201d />\n</scene>\n", encoding="utf-8")
    s = load_scene(path)   # before: an XML syntax error
    assert s.model_files == [(tmp_path / "ball.3d").resolve()] and s.instance_count == 2
    assert s.warnings[0].startswith(f"{path}:2: attribute values without quotes")
