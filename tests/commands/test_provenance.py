"""A picture remembers how it was made (vkengine/provenance.py): the PNG text chunks every
render carries, and ``vkengine compare`` / ``batch --compare`` reading them back."""

from __future__ import annotations

import json
import subprocess
from pathlib import Path

import numpy as np
import pytest
from helpers.engine import ENV, VKENGINE
from helpers.scenes import colour, model, scene_file
from PIL import Image

from vkengine.errors import EngineError
from vkengine.io import write_image
from vkengine.provenance import Look, look_of, parse_look, read_look

pytestmark = pytest.mark.vulkan

LIGHT = '<light type="directional" dirx="0.3" diry="0.5" dirz="1"/>'


def two_objects(tmp: Path, box: str = "60 120 230", name: str = "two.xml") -> Path:
    body = (f'<group><transform><translate x="-1.2" y="0" z="0"/></transform>'
            f"{model('sphere.3d', colour(diffuse='230 230 230'))}</group>"
            f'<group><transform><rotate time="4" x="0" y="1" z="0"/>'
            f'<translate x="1.3" y="0" z="0"/></transform>'
            f"{model('box.3d', colour(diffuse=box))}</group>")
    return scene_file(tmp, body, LIGHT, size=160).rename(tmp / name)


def cli(*args: str, cwd: Path | None = None) -> subprocess.CompletedProcess:
    return subprocess.run([*VKENGINE, *args], capture_output=True, text=True, env=ENV,
                          cwd=cwd, timeout=300)


def test_a_look_reads_back_from_its_text() -> None:
    look = look_of("dir/scene.xml", 1.25, (320, 240), {"shading": "gouraud", "axes": True,
                                                       "polygon": "line", "samples": 4,
                                                       "lod": False})
    again = parse_look(look.text(), "x.png")
    assert again is not None and again.scene == "scene.xml"
    assert again == look   # every field but the software's name, which is no pixel
    assert again != Look("scene.xml", 1.25, (320, 240))
    assert (again.time, again.size, again.shading, again.axes, again.polygon, again.msaa,
            again.lod) == (1.25, (320, 240), "gouraud", True, "line", 4, False)
    assert again.text()["Software"].startswith("vkengine ")
    assert parse_look({"Software": "GIMP", "Comment": "x"}, "x.png") is None


@pytest.mark.parametrize("change, says", [
    ({"vkengine.time": "soon"}, "do not read"),
    ({"vkengine.shading": "flat"}, "shading"),
    ({"vkengine.axes": "yes"}, "expected 0 or 1"),
    ({"vkengine.size": "0x10"}, "out of range"),
])
def test_text_chunks_that_do_not_read_are_one_line(change: dict, says: str) -> None:
    text = {**look_of("s.xml", 0, (8, 8), {}).text(), **change}
    with pytest.raises(EngineError, match=says) as err:
        parse_look(text, "ref.png")
    assert str(err.value).startswith("ref.png: ") and "\n" not in str(err.value)
    partial = {k: v for k, v in text.items() if k != "vkengine.size"}
    with pytest.raises(EngineError, match="lack size"):
        parse_look(partial, "ref.png")


def test_write_image_puts_the_text_in_a_png_only(tmp_path: Path) -> None:
    pixels = np.zeros((4, 6, 3), np.uint8)
    look = look_of("s.xml", 2.0, (6, 4), {})
    png = write_image(tmp_path / "a.png", pixels, look.text())
    assert read_look(png) == look
    jpg = write_image(tmp_path / "a.jpg", pixels, look.text())
    assert read_look(jpg) is None
    assert read_look(write_image(tmp_path / "b.png", pixels)) is None
    with Image.open(png) as im:   # still an ordinary PNG
        assert im.size == (6, 4) and im.info["vkengine.time"] == "2.0"


def test_the_command_line_render_carries_its_look(tmp_path: Path) -> None:
    scene = two_objects(tmp_path)
    done = cli(str(scene), "-o", str(tmp_path / "r.png"), "--time", "1.5", "--axes",
               "--shading", "gouraud")
    assert done.returncode == 0, done.stderr
    look = read_look(tmp_path / "r.png")
    assert look is not None
    assert (look.scene, look.time, look.size, look.axes, look.shading) == (
        "two.xml", 1.5, (160, 160), True, "gouraud")


def test_compare_renders_an_own_reference_in_its_look_and_names_the_object(
        tmp_path: Path) -> None:
    scene = two_objects(tmp_path)
    ref = tmp_path / "ref.png"
    assert cli(str(scene), "-o", str(ref), "--time", "1", "--axes").returncode == 0
    same = cli("compare", str(scene), str(ref), "--json")
    assert same.returncode == 0, same.stdout + same.stderr
    result = json.loads(same.stdout)
    assert result["job"] == "own reference" and result["mae"] == 0 and result["iou"] == 1
    assert "t=1 s" in result["render"] and result["notes"] == []
    assert [o["passed"] for o in result["objects"]] == [True, True]
    (tmp_path / "g").mkdir()
    wrong = two_objects(tmp_path / "g", box="230 60 60")
    done = cli("compare", str(wrong), str(ref))
    assert done.returncode == 1
    why = [line for line in done.stdout.splitlines() if line.startswith("why: ")]
    assert len(why) == 1 and "box.3d at line" in why[0] and "colour differs" in why[0], \
        done.stdout
    # A time that is not the reference's: a note, and the figures at that time.
    other = cli("compare", str(scene), str(ref), "--time", "2")
    assert "note: --time 2.0 given: the reference was made with 1.0" in other.stdout
    # Another scene's file name: compared all the same, with a note.
    renamed = tmp_path / "renamed.xml"
    renamed.write_bytes(scene.read_bytes())
    note = cli("compare", str(renamed), str(ref))
    assert note.returncode == 0
    assert "note: the reference was made from two.xml, not renamed.xml" in note.stdout


def test_batch_references_refuse_another_format_or_both_folders(tmp_path: Path) -> None:
    scene = two_objects(tmp_path)
    for args, says in ((["--references", "r", "--format", "jpg"], "references are PNG"),
                       (["--references", "r", "--out", "o"], "give one"),
                       ([], "--out DIR (or --references DIR) is required")):
        done = cli("batch", str(scene), *args, cwd=tmp_path)
        assert done.returncode == 2 and says in done.stderr, done.stderr
        assert len(done.stderr.strip().splitlines()) == 1
    assert not (tmp_path / "r").exists() and not (tmp_path / "o").exists()


def test_batch_compares_each_time_and_tells_the_failing_one(tmp_path: Path) -> None:
    """References at t=0 and t=2 of a box turning once in 4 s; the group's box turns in
    2 s: the same at t=0, a quarter turn off at t=2. Only the t=2 row fails, naming it."""
    solution, group = tmp_path / "solution", tmp_path / "class" / "g1"
    solution.mkdir()
    group.mkdir(parents=True)
    two_objects(solution)
    two_objects(group).write_text(two_objects(group).read_text().replace(
        'rotate time="4"', 'rotate time="3"'))
    made = cli("batch", str(solution), "--references", str(tmp_path / "refs"), "--time", "0,2")
    assert made.returncode == 0, made.stderr
    assert sorted(p.name for p in (tmp_path / "refs").iterdir()) == ["two_t0.png",
                                                                     "two_t2.png"]
    done = cli("batch", str(tmp_path / "class"), "--out", str(tmp_path / "out"), "--compare",
               str(tmp_path / "refs"), "--report", str(tmp_path / "rep"))
    assert done.returncode == 1, done.stdout + done.stderr
    rows = json.loads((tmp_path / "rep" / "results.json").read_text())["rows"]
    assert [(r["time"], r["status"]) for r in rows] == [(0.0, "pass"), (2.0, "fail")]
    assert "box.3d at line" in rows[1]["reason"] and rows[1]["failed_objects"]
    assert rows[0]["reason"] == "" and rows[0]["failed_objects"] == []
    assert "FAIL: box.3d at line" in done.stdout
