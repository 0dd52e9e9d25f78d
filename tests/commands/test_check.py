"""``vkengine check``: every problem of a scene at once, ``file:line:col``, exit 0 or 1."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest
from conftest import ROOT

from generator import sphere, write_model
from vkengine.errors import SceneError
from vkengine.scene import load_scene
from vkengine.scene.loader import check_scene

pytestmark = pytest.mark.vulkan

FIVE = """<world>
    <window width="512" heigth="512"/>
    <camera>
        <positon x="3" y="2" z="1"/>
        <lookAt x="0" y="0" z="abc"/>
    </camera>
    <lights>
        <light type="laser" posX="1" posY="1" posZ="1"/>
    </lights>
    <group>
        <transform>
            <rotate time="1e-9" x="0" y="1" z="0"/>
        </transform>
        <models>
            <model file="sphere.3d" />
            <model file="corrupt.3d"/>
            <model file="missing.3d"/>
        </models>
    </group>
</world>
"""


def run_vkengine(*args: str | Path) -> subprocess.CompletedProcess[str]:
    env = dict(os.environ, PYTHONWARNINGS="error")
    return subprocess.run([sys.executable, "-m", "vkengine", *map(str, args)],
                          capture_output=True, text=True, cwd=ROOT, env=env, timeout=120)


def run_check(*args: str | Path) -> subprocess.CompletedProcess[str]:
    return run_vkengine("check", *args)


def col_of(text: str, line: int, needle: str) -> int:
    return text.splitlines()[line - 1].index(needle) + 1


def test_five_mistakes_in_one_run(tmp_path: Path) -> None:
    write_model(tmp_path / "sphere.3d", sphere(1, 8, 4))
    (tmp_path / "corrupt.3d").write_text("sphere 1 8 4\n0 0 0\n")
    scene = tmp_path / "five.xml"
    scene.write_text(FIVE)
    done = run_check(scene)
    assert done.returncode == 1, done.stderr
    assert done.stderr == ""
    out = done.stdout.splitlines()
    s = str(scene)
    expected = [
        (2, "heigth", "warning", 'unknown attribute "heigth" on <window> (ignored); did you '
         'mean "height"?'),
        (4, "<positon", "warning", "unknown element <positon> inside <camera> (ignored); did "
         "you mean <position>?"),
        (5, "z=", "error", '<lookAt> z="abc" is not a number'),
        (8, "type=", "error", 'unknown light type "laser"'),
        # (time="0" is a static rotate since issue 30: tests/scene/test_other_groups_habits.py)
        (12, "time=", "error", "<rotate> time 1e-09 is too short"),
        (16, "<model", "error", "cannot use the model file: " + str(tmp_path / "corrupt.3d")),
        (17, "file=", "error", "model file not found: " + str(tmp_path / "missing.3d")),
    ]
    for (line, needle, severity, message), got in zip(expected, out, strict=False):
        col = col_of(FIVE, line, needle)
        assert got.startswith(f"{s}:{line}:{col}: {severity}: {message}"), got
    assert len(out) == len(expected) + 1
    assert out[-1] == f"{s}: 5 errors, 2 warnings"


def test_clean_and_warnings_only_exit_zero(tmp_path: Path) -> None:
    write_model(tmp_path / "m.3d", sphere(1, 8, 4))
    clean = tmp_path / "clean.xml"
    clean.write_text('<world><group><models><model file="m.3d"/></models></group></world>')
    done = run_check(clean)
    assert (done.returncode, done.stdout) == (0, f"{clean}: no problems found\n")
    warned = tmp_path / "warned.xml"
    warned.write_text('<world><group><models><model file="m.3d" fille="x"/></models>'
                      "</group></world>")
    done = run_check(warned)
    assert done.returncode == 0
    assert done.stdout.splitlines()[-1] == f"{warned}: 0 errors, 1 warning"
    assert 'did you mean "file"?' in done.stdout


def test_rendering_stops_at_the_first_error_and_names_the_scene_line(tmp_path: Path) -> None:
    scene = tmp_path / "five.xml"
    scene.write_text(FIVE)
    with pytest.raises(SceneError, match=rf'^{scene}:5: <lookAt> z="abc" is not a number$'):
        load_scene(scene)
    # ... while check goes on: the same first error, then the others.
    diag = check_scene(scene, open_files=False)
    assert diag.errors == 6  # the three model files are not there either
    assert diag.problems[0].message.startswith('unknown attribute "heigth"')


def test_corrupt_model_when_rendering_names_the_scene_line(tmp_path: Path) -> None:
    (tmp_path / "corrupt.3d").write_text("ply\nformat ascii 1.0\nelement vertex 3\nend_header\n")
    scene = tmp_path / "s.xml"
    scene.write_text('<world>\n<lights><light type="point" posx="0" posy="0" posz="5"/>'
                     '</lights>\n<group><models>\n<model file="corrupt.3d"/>\n</models></group>'
                     "\n</world>\n")
    done = run_vkengine(scene, "-o", tmp_path / "x.png")
    assert done.returncode == 1
    lines = done.stderr.splitlines()
    assert len(lines) == 1, done.stderr
    assert lines[0].startswith(f"vkengine: {scene.resolve()}:4: {tmp_path / 'corrupt.3d'}:")
    assert not (tmp_path / "x.png").exists()


def test_syntax_errors_name_line_column_and_the_open_element(tmp_path: Path) -> None:
    scene = tmp_path / "tags.xml"
    scene.write_text("<world>\n  <group>\n    <models>\n  </group>\n</world>\n")
    done = run_check(scene)
    assert done.returncode == 1
    assert done.stdout.splitlines()[0] == (
        f"{scene}:4:5: error: XML syntax error: mismatched tag: </group> does not close "
        "<models>, opened at line 3, column 5")
    scene.write_text("<world>\n  <group>\n")
    done = run_check(scene)
    assert "the file ends inside <group>, opened at line 2, column 3" in done.stdout


def test_unknown_element_contents_are_still_checked(tmp_path: Path) -> None:
    scene = tmp_path / "s.xml"
    scene.write_text('<world>\n<grup>\n<models>\n<model fille="m.3d"/>\n</models>\n</grup>\n'
                     '<group><transform><rotat angle="x" y="1"/></transform></group>\n'
                     "</world>\n")
    diag = check_scene(scene)
    text = "\n".join(diag.report_lines())
    assert "unknown element <grup> inside <world> (ignored); did you mean <group>?" in text
    assert f'{scene}:4:8: warning: unknown attribute "fille" on <model>' in text
    assert "<rotat> inside <transform> (ignored); did you mean <rotate>?" in text
    # the misspelt rotate's bad angle is reported, as a warning since it is ignored
    assert '<rotat> angle="x" is not a number (inside the ignored <rotat>)' in text
    assert diag.errors == 0


def test_missing_scene_file_and_usage(tmp_path: Path) -> None:
    done = run_check(tmp_path / "none.xml")
    assert done.returncode == 1
    assert done.stdout.splitlines()[0] == f"{tmp_path / 'none.xml'}: error: scene file not found"
    assert run_check().returncode == 2


def test_corrupt_texture_is_reported_at_its_scene_line(tmp_path: Path) -> None:
    write_model(tmp_path / "m.3d", sphere(1, 8, 4))
    (tmp_path / "bad.png").write_bytes(b"\x89PNG\r\n\x1a\n" + b"\0" * 40)
    scene = tmp_path / "s.xml"
    scene.write_text('<world>\n<lights><light type="point" posx="0" posy="0" posz="5"/>'
                     '</lights>\n<group><models>\n<model file="m.3d">\n'
                     '  <texture file="bad.png"/>\n</model>\n</models></group>\n</world>\n')
    done = run_check(scene)
    assert done.returncode == 1
    first = done.stdout.splitlines()[0]
    assert first.startswith(f"{scene}:5:3: error: cannot use the texture file: "
                            f"{tmp_path / 'bad.png'}: "), first
    done = run_vkengine(scene, "-o", tmp_path / "x.png")
    assert done.returncode == 1
    (line,) = done.stderr.splitlines()
    assert line.startswith(f"vkengine: {scene.resolve()}:5: {tmp_path / 'bad.png'}: "), line
