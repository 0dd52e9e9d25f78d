"""Malformed scenes give one-line ``file:LINE: ...`` errors; oddities give warnings."""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from vkengine.errors import SceneError
from vkengine.scene import load_scene
from vkengine.scene.diagnostics import SHOWN_PER_KIND as SHOWN

pytestmark = pytest.mark.vulkan

HEAD = """<world>
    <window width="512" height="512" />
    <camera>
        <position x="3" y="2" z="1" />
        <lookAt x="0" y="0" z="0" />
        <projection fov="60" near="1" far="1000" />
    </camera>
"""

PTS3 = '<point x="1"/>\n<point x="2"/>\n<point x="3" z="1"/>'
PTS4 = PTS3 + '\n<point y="3"/>'


def group(inner: str) -> str:
    return f"<group>\n{inner}\n<models><model file='m.3d'/></models>\n</group>"


def tr(inner: str) -> str:
    return group(f"<transform>\n{inner}\n</transform>")


def world(body: str, head: str = HEAD) -> str:
    return f"{head}{body}\n</world>\n"


# (id, document, text on the offending line, words the message must contain)
CASES = [
    ("unclosed", world("<group>\n<models>\n</group>"), "</group>", "syntax error"),
    # An unquoted value is read as TinyXML reads it (issue 30, tests/scene/test_course_years.py);
    # an attribute without a value is still an error.
    ("bad-attr-syntax", world('<group x>\n</group>'), "<group x>", "syntax error"),
    ("undefined-entity", world("<group>&nope;\n</group>"), "&nope;", "undefined entity"),
    ("junk-after-root", HEAD + "</world>\n<world/>\n", "<world/>", "syntax error"),
    # <scene>, the course's root of 2017/18 to 2019/20, is read (issue 30,
    # tests/scene/test_course_years.py)
    ("root-not-world", "<yaf>\n<group/>\n</yaf>\n", "<yaf>",
     "expected <world> (2020/21 to 2024/25) or <scene> (2017/18 to 2019/20)"),
    ("light-type", world('<lights>\n<light type="laser" posx="1" posy="1" posz="1"/>\n</lights>'),
     "laser", 'unknown light type "laser"'),
    ("light-no-type", world('<lights>\n<light posx="1"/>\n</lights>'), "<light ", '"type"'),
    ("light-missing-pos", world('<lights>\n<light type="point" posx="1" posy="1"/>\n</lights>'),
     "<light ", '"posz"'),
    ("light-zero-dir",
     world('<lights>\n<light type="DIRECTIONAL" dirX="0" dirY="0" dirZ="0"/>\n</lights>'),
     "<light ", "direction is zero"),
    (
        "spot-no-cutoff",
        world(
            '<lights>\n<light type="spot" posx="0" posy="0" posz="0" '
            'dirx="0" diry="-1" dirz="0"/>\n</lights>'
        ),
        "<light ",
        '"cutoff"',
    ),
    (
        "spot-cutoff-range",
        world(
            '<lights>\n<light type="spot" posx="0" posy="0" posz="0" '
            'dirx="0" diry="-1" dirz="0" cutoff="200"/>\n</lights>'
        ),
        "<light ",
        "cutoff 200",
    ),
    ("nan-number", world(tr('<translate x="abc" y="0" z="0"/>')), 'x="abc"', "not a number"),
    ("nan", world(tr('<translate x="nan"/>')), 'x="nan"', "not a finite number"),
    ("inf", world(tr('<scale x="inf"/>')), 'x="inf"', "not a finite number"),
    ("overflow", world(tr('<scale y="1e999"/>')), 'y="1e999"', "not a finite number"),
    ("rotate-no-angle", world(tr('<rotate x="1"/>')), "<rotate", '"angle" or "time"'),
    # rotate time="0" is a static rotate (issue 30, tests/scene/test_other_groups_habits.py).
    ("rotate-tiny-time", world(tr('<rotate time="1e-9" y="1"/>')), "<rotate", "too short"),
    # A negative curve time runs it backwards (issue 30, tests/scene/test_student_habits.py).
    ("too-large", world(tr('<translate x="1e300"/>')), 'x="1e300"', "too large"),
    ("scales-overflow", world(tr('<scale x="1e10"/>\n<scale y="1e10"/>')), 'y="1e10"',
     "exceeds the engine's range"),
    ("three-points", world(tr(f'<translate time="10" align="true">\n{PTS3}\n</translate>')),
     "<translate", "at least 4 <point>s, found 3"),
    ("curve-zero-time", world(tr(f'<translate time="0">\n{PTS4}\n</translate>')),
     "<translate", "must not be zero"),
    ("curve-bad-align", world(tr(f'<translate time="2" align="maybe">\n{PTS4}\n</translate>')),
     "<translate", "true or false"),
    ("points-without-time", world(tr(f"<translate>\n{PTS4}\n</translate>")),
     "<translate>", "needs a time"),
    (
        "point-bad-number",
        # no leading number: "1,5" is 1 as C's atof reads it (tests/scene/test_opengl_habits.py)
        world(tr(f'<translate time="2">\n{PTS3}\n<point x=",5"/>\n</translate>')),
        'x=",5"',
        "not a number",
    ),
    ("model-no-file", world("<group>\n<models>\n<model/>\n</models>\n</group>"), "<model/>",
     '"file"'),
    ("window-zero", world("", HEAD.replace('width="512"', 'width="0"')), "<window", "width"),
    ("window-negative", world("", HEAD.replace('height="512"', 'height="-5"')), "<window",
     "positive integer"),
    ("window-fraction", world("", HEAD.replace('width="512"', 'width="12.5"')), "<window",
     "positive integer"),
    ("near-ge-far", world("", HEAD.replace('far="1000"', 'far="1"')), "<projection",
     "less than far"),
    ("near-zero", world("", HEAD.replace('near="1"', 'near="0"')), "<projection",
     "must be positive"),
    ("fov-180", world("", HEAD.replace('fov="60"', 'fov="180"')), "<projection", "fov 180"),
    ("fov-0", world("", HEAD.replace('fov="60"', 'fov="0"')), "<projection", "fov 0"),
    ("eye-is-target",
     world("", HEAD.replace('<position x="3" y="2" z="1" />', '<position x="0" y="0" z="0"/>')),
     "<camera>", "same point"),
    # An up vector along the view is replaced, with a warning (tests/scene/test_student_habits.py).
    # A colour outside 0..255 and a shininess above 128 are drawn as written, with a
    # warning, as OpenGL accepts them or an engine can draw them
    # (tests/scene/test_opengl_habits.py);
    # a negative shininess cannot be drawn.
    (
        "shininess-range",
        world(
            "<group>\n<models>\n<model file='m.3d'>\n<color>\n"
            '<shininess value="-1"/>\n</color>\n</model>\n</models>\n</group>'
        ),
        "<shininess",
        "outside 0..128",
    ),
    ("attr-twice", world(tr('<translate x="1" X="2"/>')), "<translate", "twice"),
    (
        "doctype",
        '<?xml version="1.0"?>\n<!DOCTYPE world>\n<world/>\n',
        "<!DOCTYPE",
        "DOCTYPE",
    ),
]


def line_of(text: str, needle: str) -> int:
    return next(i for i, line in enumerate(text.splitlines(), 1) if needle in line)


def expect_error(path: Path, line: int, *words: str, check_files: bool = False) -> str:
    with pytest.raises(SceneError) as info:
        load_scene(path, check_files=check_files)
    message = str(info.value)
    assert "\n" not in message
    assert message.startswith(f"{path}:{line}: "), message
    for w in words:
        assert w in message, message
    return message


def test_there_are_at_least_twenty_cases() -> None:
    assert len(CASES) >= 20


@pytest.mark.parametrize(("doc", "needle", "words"), [c[1:] for c in CASES],
                         ids=[c[0] for c in CASES])
def test_malformed_scene(tmp_path: Path, doc: str, needle: str, words: str) -> None:
    path = tmp_path / "broken_scene.xml"
    path.write_text(doc)
    expect_error(path, line_of(doc, needle), words)


def test_a_bad_scene_is_caught_as_an_engine_error_of_one_line(tmp_path: Path) -> None:
    """What a program using the engine sees: ``except vkengine.EngineError`` catches a bad
    scene, and the message is one line naming the file and the line of the mistake."""
    import vkengine

    doc = world('<group>\n<models>\n<model fiel="a.3d"/>\n</models>\n</group>')
    path = tmp_path / "bad.xml"
    path.write_text(doc)
    try:
        load_scene(path)
    except vkengine.EngineError as err:
        message = str(err)
    else:
        pytest.fail("a <model> without a file was loaded")
    assert "\n" not in message
    assert message == f'{path}:{line_of(doc, "fiel=")}: <model> needs attribute "file"', message


def test_missing_model_and_texture_files(tmp_path: Path) -> None:
    doc = world(
        "<group>\n<models>\n<model file='sub/there.3d'>\n<texture file = 'nope.png'/>\n"
        "</model>\n<model file='missing.3d'/>\n</models>\n</group>"
    )
    path = tmp_path / "s.xml"
    path.write_text(doc)
    (tmp_path / "sub").mkdir()
    (tmp_path / "sub" / "there.3d").write_text("")
    msg = expect_error(path, line_of(doc, "nope.png"), "texture file not found",
                       check_files=True)
    assert str(tmp_path.resolve() / "nope.png") in msg
    (tmp_path / "nope.png").write_bytes(b"")
    msg = expect_error(path, line_of(doc, "missing.3d"), "model file not found",
                       check_files=True)
    assert str(tmp_path.resolve() / "missing.3d") in msg
    scene = load_scene(path, check_files=False)
    assert scene.model_files[0] == (tmp_path / "sub" / "there.3d").resolve()
    assert scene.materials[0].texture == (tmp_path / "nope.png").resolve()


def test_missing_unreadable_and_non_utf8_files(tmp_path: Path) -> None:
    missing = tmp_path / "nothing.xml"
    with pytest.raises(SceneError, match=r"nothing\.xml: scene file not found$"):
        load_scene(missing)
    with pytest.raises(SceneError, match="is a directory"):
        load_scene(tmp_path)
    # A file not UTF-8 without a declaration is read as Windows-1252 (issue 30,
    # tests/scene/test_student_habits.py); one declared UTF-8 is still an error.
    bad = tmp_path / "latin.xml"
    bad.write_bytes(b'<?xml version="1.0" encoding="UTF-8"?>\n<world>\n<!-- caf\xe9 -->\n'
                    b"</world>\n")
    expect_error(bad, 3, "not UTF-8")
    empty = tmp_path / "empty.xml"
    empty.write_bytes(b"")
    expect_error(empty, 1, "syntax error")


def test_entity_expansion_bomb_is_refused(tmp_path: Path) -> None:
    lol = "".join(
        f'<!ENTITY lol{i} "{f"&lol{i - 1};" * 10}">\n' for i in range(1, 10)
    )
    doc = f'<?xml version="1.0"?>\n<!DOCTYPE world [\n<!ENTITY lol0 "lol">\n{lol}]>\n'
    doc += "<world><group>&lol9;</group></world>\n"
    path = tmp_path / "bomb.xml"
    path.write_text(doc)
    expect_error(path, 2, "DOCTYPE")


def test_external_entity_is_refused(tmp_path: Path) -> None:
    secret = tmp_path / "secret.txt"
    secret.write_text("TOPSECRET")
    doc = (
        '<?xml version="1.0"?>\n'
        f'<!DOCTYPE world [<!ENTITY x SYSTEM "file://{secret}">]>\n'
        "<world>&x;</world>\n"
    )
    path = tmp_path / "xxe.xml"
    path.write_text(doc)
    msg = expect_error(path, 2, "not allowed")
    assert "TOPSECRET" not in msg


def test_external_dtd_is_refused(tmp_path: Path) -> None:
    doc = '<?xml version="1.0"?>\n<!DOCTYPE world SYSTEM "http://example.com/w.dtd">\n<world/>'
    path = tmp_path / "dtd.xml"
    path.write_text(doc)
    expect_error(path, 2, "DOCTYPE")


def test_unknown_elements_and_attributes_are_warnings(tmp_path: Path) -> None:
    doc = world(
        '<foo bar="1"/>\n<group>\n<transform>\n<shear x="1"/>\n'
        '<translate x="1" w="2"/>\n</transform>\n<models>\n<model file="m.3d"/>\n</models>\n'
        "<sound/>\nstray text\n</group>"
    )
    path = tmp_path / "warn.xml"
    path.write_text(doc)
    scene = load_scene(path, check_files=False)
    assert scene.instance_count == 1
    w = scene.warnings
    assert f"{path}:{line_of(doc, '<foo')}: unknown element <foo> inside <world> (ignored)" in w
    assert any(
        m.startswith(f"{path}:{line_of(doc, '<shear')}: unknown element <shear>") for m in w
    )
    assert any(
        m.startswith(f"{path}:{line_of(doc, 'w=')}: unknown attribute \"w\"") for m in w
    )
    assert any(m.startswith(f"{path}:{line_of(doc, '<sound')}: unknown element") for m in w)
    assert any(
        m.startswith(f"{path}:{line_of(doc, 'stray')}: unexpected text") for m in w
    )
    assert len(w) == 5
    np.testing.assert_allclose(scene.evaluate(0).world[0][:3, 3], (1, 0, 0))


def test_case_insensitive_names_and_spaced_attributes(tmp_path: Path) -> None:
    doc = world(
        '<LIGHTS>\n<Light TYPE = "Spot" POSX="1" posY="2" PosZ="3" dirx="0" DIRY="-2" '
        'dirz="0" CutOff="30"/>\n</LIGHTS>\n'
        '<group>\n<transform>\n<Translate X = "1" Y="2"/>\n<ROTATE ANGLE="90" Z="1"/>\n'
        "</transform>\n<models>\n<model FILE='m.3d'>\n<COLOR><Diffuse r='255'/></COLOR>\n"
        "</model>\n</models>\n</group>"
    )
    path = tmp_path / "case.xml"
    path.write_text(doc)
    scene = load_scene(path, check_files=False)
    assert scene.warnings == []
    (light,) = scene.lights
    assert light.kind == "spot" and light.cutoff == 30.0
    np.testing.assert_array_equal(light.position, (1, 2, 3))
    np.testing.assert_array_equal(light.direction, (0, -1, 0))
    w = scene.evaluate(0).world[0]
    np.testing.assert_allclose(w[:3, 3], (1, 2, 0), atol=1e-6)
    np.testing.assert_allclose(w[:3, 0], (0, 1, 0), atol=1e-6)
    (mat,) = scene.materials
    # a partly given colour: R from the file, G and B (and the rest) from the defaults
    np.testing.assert_allclose(mat.diffuse, np.array([255, 200, 200]) / 255, atol=1e-7)
    np.testing.assert_allclose(mat.ambient, np.full(3, 50 / 255), atol=1e-7)


def test_defaults_empty_world_and_several_root_groups(tmp_path: Path) -> None:
    path = tmp_path / "empty.xml"
    path.write_text("<world/>")
    scene = load_scene(path)
    assert (scene.width, scene.height) == (512, 512)
    np.testing.assert_array_equal(scene.camera.position, (0, 0, 5))
    assert (scene.camera.fov, scene.camera.near, scene.camera.far) == (60, 1, 1000)
    assert scene.instance_count == 0 and not scene.has_lights and not scene.paths
    frame = scene.evaluate(1.0)
    assert frame.world.shape == (0, 4, 4) and frame.normal.shape == (0, 3, 3)
    doc = (
        "<world>\n<group><transform><translate x='1'/></transform>"
        "<models><model file='a.3d'/></models></group>\n"
        "<group><transform><translate x='2'/></transform>"
        "<models><model file='b.3d'/><model file='a.3d'/></models></group>\n</world>"
    )
    path.write_text(doc)
    scene = load_scene(path, check_files=False)
    assert scene.instance_model.tolist() == [0, 1, 0]
    np.testing.assert_allclose(scene.evaluate(0).world[:, 0, 3], (1, 2, 2))


def test_deep_nesting_of_ten_thousand_animated_groups(tmp_path: Path) -> None:
    depth = 10_000
    doc = (
        "<world>"
        + "<group><transform><rotate time='10000' z='1'/></transform>"
        "<models><model file='m.3d'/></models>\n" * depth
        + "</group>" * depth
        + "</world>"
    )
    path = tmp_path / "deep.xml"
    path.write_text(doc)
    scene = load_scene(path, check_files=False)
    assert scene.instance_count == depth
    # after 2.5 s each level has turned 2.5 * 360 / 10000 degrees: the deepest 2.5 turns
    world = scene.evaluate(2.5).world
    np.testing.assert_allclose(world[-1][:3, :3], np.diag((-1, -1, 1)), atol=1e-5)
    a = np.radians(0.09 * 5000)
    c, s = np.cos(a), np.sin(a)
    np.testing.assert_allclose(world[4999][:2, :2], [[c, -s], [s, c]], atol=1e-5)


def test_deep_nesting_of_static_groups(tmp_path: Path) -> None:
    depth = 10_000
    doc = (
        "<world>"
        + "<group><transform><translate x='0.001'/></transform>\n" * depth
        + "<models><model file='m.3d'/></models>"
        + "</group>" * depth
        + "</world>"
    )
    path = tmp_path / "deep_static.xml"
    path.write_text(doc)
    scene = load_scene(path, check_files=False)
    np.testing.assert_allclose(scene.evaluate(0).world[0][0, 3], 10.0, rtol=1e-6)


def test_messages_use_the_path_as_given(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    (tmp_path / "rel.xml").write_text("<world>\n<group>\n<oops>\n</group>\n</world>")
    monkeypatch.chdir(tmp_path)
    with pytest.raises(SceneError) as info:
        load_scene("rel.xml")
    assert re.match(r"^rel\.xml:4: XML syntax error: mismatched tag: </group> does not close "
                    r"<oops>, opened at line 3, column 1$", str(info.value))


# ------------------------------------------------------------------ hardening (issue 13)

def run_engine(*args: str | Path, cwd: Path) -> subprocess.CompletedProcess[str]:
    """``python -W error -m vkengine ARGS``: any numpy or Python warning is an error."""
    env = dict(os.environ, PYTHONWARNINGS="error")
    return subprocess.run([sys.executable, "-W", "error", "-m", "vkengine", *map(str, args)],
                          capture_output=True, text=True, cwd=cwd, env=env, timeout=120)


def test_a_huge_attribute_value_is_quoted_cut(tmp_path: Path) -> None:
    huge = ",7" * 25_000_000  # 50 MB, no leading number (atof would read 0)
    path = tmp_path / "huge.xml"
    path.write_text(world(tr(f'<translate x="{huge}"/>')))
    msg = expect_error(path, line_of(world(tr('<translate x="')), '<translate'), "not a number",
                       "(50,000,000 characters)")
    assert len(msg) < len(str(path)) + 200
    # a huge unknown name too
    path.write_text(world(f"<{'q' * 1_000_000} a='1'/>"))
    scene = load_scene(path)
    (warning,) = scene.warnings
    assert len(warning) < len(str(path)) + 200 and "(1,000,000 characters)" in warning


def test_two_hundred_thousand_unknown_attributes_give_a_handful_of_lines(
        tmp_path: Path) -> None:
    attrs = " ".join(f'u{i}="1"' for i in range(200_000))
    path = tmp_path / "many.xml"
    (tmp_path / "m.3d").write_text("")
    path.write_text(world(f"<group {attrs}>\n<models><model file='m.3d'/></models>\n</group>"))
    scene = load_scene(path, check_files=False)
    assert len(scene.warnings) == SHOWN + 1
    assert scene.warnings[-1] == (f'{path}: 199,990 more warnings like "unknown attribute" '
                                  "(not shown)")
    done = run_engine("check", "--no-files", path, cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    assert len(done.stdout) < 3000 and len(done.stdout.splitlines()) == SHOWN + 2
    assert done.stdout.splitlines()[-1] == f"{path}: 0 errors, 200,000 warnings"
    # and as many unknown elements
    path.write_text(world("<group>" + "<x/>" * 200_000 + "</group>"))
    assert len(load_scene(path).warnings) == SHOWN + 1


@pytest.mark.parametrize(("body", "words"), [
    (tr('<translate x="1e300"/>'), 'x="1e300" is too large'),
    (tr('<scale x="1e12"/>') .replace("<transform>", "<transform><scale y='1e12'/>"),
     "exceeds the engine's range"),
    (group(group(group('<transform><scale x="1e7" y="1e7" z="1e7"/></transform>'))
           .replace("<group>", '<group><transform><scale x="1e7"/></transform>', 1)
           .replace("<group>", '<group><transform><scale x="1e7"/></transform>', 1)),
     "exceeds the engine's range"),
    (tr(f'<translate time="10">\n{PTS3}\n<point x="-1e300"/>\n</translate>'), "too large"),
    (tr(f'<translate time="10">\n{PTS3}\n<point x="-1e18"/>\n</translate>\n'
        '<scale x="10"/>'), "exceeds the engine's range"),
    (tr('<rotate time="1e-300" y="1"/>'), "too short"),
    (tr('<rotate angle="1e300" y="1"/>'), "too large"),
])
def test_extreme_values_are_one_line_and_no_numpy_warning(tmp_path: Path, body: str,
                                                          words: str) -> None:
    path = tmp_path / "extreme.xml"
    path.write_text(world(body))
    done = run_engine(path, "-o", tmp_path / "x.png", cwd=tmp_path)
    assert done.returncode == 1
    # The first error, then (the scene has more: its model is missing) where to see them all.
    line, hint = done.stderr.splitlines()
    assert line.startswith(f"vkengine: {path}:") and words in line, line
    assert hint.startswith("vkengine: (the scene has ") and f"vkengine check {path}" in hint
    assert not (tmp_path / "x.png").exists()


def test_extreme_camera_gets_the_right_diagnosis(tmp_path: Path) -> None:
    path = tmp_path / "camera.xml"
    path.write_text(world("", HEAD.replace('<position x="3" y="2" z="1" />',
                                           '<position x="1e300" y="1e300" z="0"/>')))
    done = run_engine(path, "-o", tmp_path / "x.png", cwd=tmp_path)
    assert done.returncode == 1
    assert done.stderr == (f'vkengine: {path}:4: <position> x="1e300" is too large: the '
                           "engine's range is +-1e+18 (the GPU computes in float32)\n"
                           f"vkengine: (the scene has 2 more problems: run 'vkengine check "
                           f"{path}' to list every problem in the scene)\n")


def test_large_values_within_the_range_render_without_warnings(tmp_path: Path) -> None:
    from generator import sphere, write_model

    write_model(tmp_path / "m.3d", sphere(1, 8, 4))
    far = HEAD.replace('<position x="3" y="2" z="1" />', '<position x="1e17" y="0" z="3"/>')
    far = far.replace('<lookAt x="0" y="0" z="0" />', '<lookAt x="1e17" y="0" z="0"/>')
    far = far.replace('far="1000"', 'far="1e7"')
    body = group('<transform><translate x="1e17"/>'
                 f'<translate time="100">\n{PTS3}\n<point x="1e14"/></translate>'
                 '<rotate time="1e18" y="1"/><scale x="1e3" y="1e-15" z="1e16"/></transform>')
    path = tmp_path / "large.xml"
    path.write_text(world('<lights><light type="point" posx="1e17" posy="1e17" posz="1e17"/>'
                          f"</lights>\n{body}", far))
    done = run_engine(path, "-o", tmp_path / "x.png", "--time", "1e9", cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    assert "warning" not in done.stderr.lower(), done.stderr


def test_file_names_the_system_rejects_are_one_line(tmp_path: Path) -> None:
    long = "m" * 300 + ".3d"
    doc = world(f"<group>\n<models>\n<model file='{long}'/>\n</models>\n</group>")
    path = tmp_path / "long.xml"
    path.write_text(doc)
    msg = expect_error(path, line_of(doc, "<model file"), "cannot be used", "too long",
                       check_files=True)
    assert len(msg) < len(str(path)) + 200
    doc = world(f"<group>\n<models>\n<model file='m.3d'>\n<texture file='{'t/' * 3000}x.png'/>"
                "\n</model>\n</models>\n</group>")
    path.write_text(doc)
    (tmp_path / "m.3d").write_text("")
    expect_error(path, line_of(doc, "<texture"), "texture file name", "too long",
                 check_files=True)
    with pytest.raises(SceneError, match="NUL byte"):
        load_scene(str(tmp_path / "a\0b.xml"))
    with pytest.raises(SceneError, match="too long"):
        load_scene(tmp_path / ("s" * 300 + ".xml"))
    done = run_engine(long, "-o", "x.png", cwd=tmp_path)
    assert done.returncode == 1 and len(done.stderr.splitlines()) == 1, done.stderr


def test_a_deep_depth_range_renders_with_one_warning(tmp_path: Path) -> None:
    """far / near beyond float32's comfortable depth range (OpenGL engines draw it) is a
    warning, not a refusal, and the frustum's far plane does not divide by zero."""
    from generator import sphere, write_model

    write_model(tmp_path / "m.3d", sphere(1, 8, 4))
    path = tmp_path / "deep.xml"
    path.write_text(world(group(""), HEAD.replace('far="1000"', 'far="1e9"')))
    done = run_engine(path, "-o", tmp_path / "x.png", cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and "far / near = 1e+09" in lines[0], done.stderr
