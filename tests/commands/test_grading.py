"""The grading benchmark: the teacher's flow, with seeded mistakes, on both Mesa versions.

The flow of docs/usage.md ("Grading a class"): references from a solution by
``vkengine batch SOLUTION --references REFS --time 0,2``, a class of groups each with one
change to one scene of the solution, then one ``vkengine batch CLASS --out R --compare
REFS --report REP``. Every seeded mistake (``MISTAKES``: the kinds students make, on the
examples and on ``MOON``, a scene written for this test with a small object) must fail,
with its reason naming what is wrong; every unchanged scene and every scene changed in form
only (``SAME``) must pass. Run with the private Mesa 25 and with the system's Mesa 22.3
(``VKENGINE_SYSTEM_MESA=1``). The renders are 320x240 (``--size``) to keep the test short;
the detection rates in docs/usage.md are this test's.
"""

from __future__ import annotations

import json
import re
import subprocess
import tempfile
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest
from conftest import ROOT
from helpers.engine import ENV, VKENGINE
from PIL import Image

from vkengine.commands import examples as examples_cmd
from vkengine.commands import models

pytestmark = pytest.mark.vulkan

SCENES = ("01_primitives", "03_timed_rotation", "04_catmull_rom", "05_textures",
          "06_lights", "07_teapot", "moon")
SIZE = "320x240"
TIMES = "0,2"

MOON = """<world>
    <window width="640" height="480"/>
    <camera><position x="0" y="4" z="12"/><lookAt x="0" y="0" z="0"/>
        <up x="0" y="1" z="0"/><projection fov="50" near="1" far="100"/></camera>
    <lights><light type="point" posX="0" posY="0" posZ="0"/>
        <light type="directional" dirX="0" dirY="1" dirZ="1"/></lights>
    <group>
        <models><model file="models/sun.3d"> <!-- generator sphere 1.5 32 16 models/sun.3d -->
            <color><diffuse R="250" G="200" B="60"/><emissive R="120" G="80" B="0"/></color>
        </model></models>
    </group>
    <group>
        <transform><rotate time="10" x="0" y="1" z="0"/><translate x="5" y="0" z="0"/>
        </transform>
        <models><model file="models/planet.3d"> <!-- generator sphere 0.6 24 12 models/planet.3d -->
            <color><diffuse R="60" G="120" B="230"/></color>
        </model></models>
        <group>
            <transform><rotate time="3" x="0" y="1" z="0"/><translate x="1.1" y="0" z="0"/>
            </transform>
            <models><model file="models/moon.3d"> <!-- generator sphere 0.2 16 8 models/moon.3d -->
                <color><diffuse R="200" G="200" B="200"/></color>
            </model></models>
        </group>
    </group>
</world>
"""


def sub(old: str, new: str, count: int = 1) -> Callable[[str], str]:
    """An edit of the scene's text: ``old`` (a regex) replaced ``count`` times; it must
    be there (a benchmark case that changes nothing would pass for the wrong reason)."""
    def edit(text: str) -> str:
        out, n = re.subn(old, new, text, count=count)
        assert n == count, f"{old!r} found {n} times, not {count}"
        return out
    return edit


def flip_normals(folder: Path) -> None:
    """The normals of models/sphere.3d (binary PLY: x y z nx ny nz s t) turned inside out."""
    path = folder / "models" / "sphere.3d"
    data = path.read_bytes()
    end = data.index(b"end_header\n") + len(b"end_header\n")
    n = int(re.search(rb"element vertex (\d+)", data[:end]).group(1))
    v = np.frombuffer(data[end:end + n * 32], "<f4").reshape(n, 8).copy()
    v[:, 3:6] *= -1
    path.write_bytes(data[:end] + v.tobytes() + data[end + n * 32:])


# group -> (scene, edit of its XML, what the row must say, an edit of its files after models)
MISTAKES: dict[str, tuple[str, Callable[[str], str], str, Callable[[Path], None] | None]] = {
    "colour": ("01_primitives", sub(r'<diffuse R="220" G="60" B="50"/>',
                                    '<diffuse R="60" G="200" B="50"/>'), "box.3d", None),
    "texture": ("05_textures", sub("textures/earth.png", "textures/mars.png"), "", None),
    "position": ("01_primitives", sub(r'translate x="1.5" y="0" z="-1.8"',
                                      'translate x="1.75" y="0" z="-1.8"'), "sphere.3d", None),
    "rotation": ("01_primitives", sub(r'rotate angle="30" x="0" y="1" z="0"',
                                      'rotate angle="45" x="0" y="1" z="0"'), "box.3d", None),
    "scale": ("01_primitives", sub(r'(<translate x="4.5" y="-1" z="-1.8"/>)',
                                   r'\1<scale x="1.15" y="1.15" z="1.15"/>'), "cone.3d", None),
    "missing": ("moon", sub(r"(?s)<group>\s*<transform><rotate time=\"3\".*?</group>", "",
                            ), "missing: planet.3d, moon.3d at line 12 of the reference", None),
    "light_colour": ("06_lights", sub(r'R="255" G="140" B="40"', 'R="255" G="200" B="160"'),
                     "", None),
    "light_position": ("06_lights", sub(r'posX="-2.2" posY="1.6" posZ="1.6"',
                                        'posX="-1.4" posY="1.6" posZ="1.6"'), "", None),
    "specular": ("07_teapot", sub(r'<specular R="255" G="255" B="255"/><shininess value="80"/>',
                                  ""), "teapot", None),
    "path_point": ("04_catmull_rom", sub(r'<point x="3.182" y="2.095" z="2.6"/>',
                                         '<point x="3.182" y="2.6" z="2.6"/>'), "", None),
    "rotation_time": ("03_timed_rotation", sub(r'rotate time="6"', 'rotate time="5"'),
                      "cube.3d", None),
    "model_size": ("01_primitives", sub(r"generator sphere 1 32 16",
                                        "generator sphere 1.1 32 16"), "sphere.3d", None),
    "model_slices": ("01_primitives", sub(r"generator sphere 1 32 16",
                                          "generator sphere 1 10 16"), "sphere.3d", None),
    "normals": ("01_primitives", lambda text: text, "sphere.3d", flip_normals),
    "moon_colour": ("moon", sub(r'<diffuse R="200" G="200" B="200"/>',
                                '<diffuse R="200" G="170" B="120"/>'), "moon.3d", None),
}

# group -> (scene, an edit that changes the form only)
SAME: dict[str, tuple[str, Callable[[str], str]]] = {
    "unchanged_primitives": ("01_primitives", lambda text: text),
    "unchanged_moon": ("moon", lambda text: text),
    "unchanged_path": ("04_catmull_rom", lambda text: text),
    "comments": ("01_primitives", sub(r"(?m)^    <group>$",
                                    "    <!-- a group of mine -->\n    <group>", 7)),
    "whitespace": ("03_timed_rotation", lambda text: re.sub(r"\n\s*", "\n\t  ", text)),
    "attribute_order": ("06_lights", lambda text: re.sub(
        r'x="([^"]*)" y="([^"]*)" z="([^"]*)"', r'z="\3" x="\1" y="\2"', text)),
    "split_transform": ("01_primitives", sub(
        r'<translate x="-4.5" y="0" z="-1.8"/>',
        '<translate x="-2.25" y="0" z="-0.9"/><translate x="-2.25" y="0" z="-0.9"/>')),
}


def scene_text(name: str) -> str:
    return MOON if name == "moon" else (ROOT / "examples" / f"{name}.xml").read_text("utf-8")


def make_group(folder: Path, scene: str, text: str) -> Path:
    """``folder`` with the examples' textures and the scene ``text`` as SCENE.xml, its
    models made from its own generator comments (``vkengine models``)."""
    folder.parent.mkdir(parents=True, exist_ok=True)   # copy_examples makes DIR, not its parents
    examples_cmd.copy_examples(folder, ROOT / "examples")
    for xml in folder.glob("*.xml"):
        xml.unlink()
    path = folder / f"{scene}.xml"
    path.write_text(text, encoding="utf-8")
    assert models.run(path) == 0
    return path


@pytest.fixture(scope="module")
def classroom(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The solution, and the class: one folder per group of ``MISTAKES`` and ``SAME``."""
    root = tmp_path_factory.mktemp("grading")
    solution = root / "solution"
    examples_cmd.copy_examples(solution, ROOT / "examples")
    for xml in solution.glob("*.xml"):
        if xml.stem not in SCENES:
            xml.unlink()
    (solution / "moon.xml").write_text(MOON, encoding="utf-8")
    for name in SCENES:
        assert models.run(solution / f"{name}.xml") == 0
    for group, (scene, edit, _, after) in MISTAKES.items():
        make_group(root / "class" / group, scene, edit(scene_text(scene)))
        if after is not None:
            after(root / "class" / group)
    for group, (scene, edit) in SAME.items():
        text = edit(scene_text(scene))
        if group.startswith("unchanged"):
            assert text == scene_text(scene)
        else:
            assert text != scene_text(scene)
        make_group(root / "class" / group, scene, text)
    return root


def run(*args: str, mesa: str, cwd: Path) -> subprocess.CompletedProcess:
    env = dict(ENV)
    env.pop("VKENGINE_SYSTEM_MESA", None)
    if mesa == "22.3":
        env["VKENGINE_SYSTEM_MESA"] = "1"   # Debian's own Mesa, not the private one
    return subprocess.run([*VKENGINE, *args], capture_output=True, text=True, env=env,
                          cwd=cwd, timeout=600)


_GRADED: dict[tuple[Path, str], dict] = {}


@pytest.fixture(scope="module", params=["25", "22.3"])
def graded(request: pytest.FixtureRequest, classroom: Path) -> dict:
    return grade(classroom, request.param)


def grade(classroom: Path, mesa: str) -> dict:
    """The teacher's three commands (the models were made with the class), with one Mesa:
    the references, then the class graded into a report; its rows by group. Once per
    class and Mesa."""
    if (classroom, mesa) not in _GRADED:
        _GRADED[classroom, mesa] = _grade(classroom, mesa)
    return _GRADED[classroom, mesa]


def _grade(classroom: Path, mesa: str) -> dict:
    refs, out, rep = (classroom / f"{d}_{mesa}" for d in ("refs", "renders", "report"))
    made = run("batch", "solution", "--references", str(refs), "--time", TIMES, "--size",
               SIZE, mesa=mesa, cwd=classroom)
    assert made.returncode == 0, made.stderr + made.stdout
    assert "grade with: vkengine batch CLASS" in made.stdout
    done = run("batch", "class", "--out", str(out), "--compare", str(refs), "--report",
               str(rep), mesa=mesa, cwd=classroom)
    assert done.returncode == 1, done.stderr + done.stdout
    results = json.loads((rep / "results.json").read_text("utf-8"))
    rows: dict[str, list[dict]] = {}
    for row in results["rows"]:
        rows.setdefault(row["group"], []).append(row)
    return {"mesa": mesa, "report": rep, "results": results, "rows": rows,
            "stdout": done.stdout}


def test_teachers_flow_fails_every_mistake_and_passes_every_unchanged_scene(
        graded: dict) -> None:
    rows = graded["rows"]
    assert set(rows) == set(MISTAKES) | set(SAME)
    for group in rows:
        # Each group's scene is compared at both of the references' times, at their size
        # (the class batch is given neither: it takes them from the references).
        assert sorted(r["time"] for r in rows[group]) == [0.0, 2.0], group
        assert all(r["status"] in ("pass", "fail") for r in rows[group]), rows[group]
    caught = {g for g in MISTAKES if any(r["status"] == "fail" for r in rows[g])}
    passed = {g for g in SAME if all(r["status"] == "pass" for r in rows[g])}
    assert caught == set(MISTAKES), f"mistakes that passed: {set(MISTAKES) - caught}"
    assert passed == set(SAME), {g: [r["reason"] for r in rows[g]] for g in set(SAME) - passed}
    for group, (_, _, says, _) in MISTAKES.items():
        failing = [r for r in rows[group] if r["status"] == "fail"]
        assert all(r["reason"] for r in failing), group
        assert any(says in r["reason"] for r in failing), (group, [r["reason"] for r in failing])
        assert all(r["failed_objects"] for r in failing), group
    for r in (r for g in SAME for r in rows[g]):
        assert r["reason"] == "" and r["failed_objects"] == [] and r["notes"] == []
    # A group fails when any of its times does; the summary counts scenes so.
    status = {g["group"]: g["status"] for g in graded["results"]["groups"]}
    assert status == {**dict.fromkeys(MISTAKES, "fail"), **dict.fromkeys(SAME, "pass")}
    assert graded["results"]["summary"]["fail"] == len(MISTAKES)
    assert graded["results"]["summary"]["pass"] == len(SAME)
    with Image.open(graded["report"] / rows["colour"][0]["images"]["render"]) as im:
        assert im.size == (320, 240)


def test_a_teacher_reads_what_is_wrong_in_each_failing_row(classroom: Path) -> None:
    """In the browser: every failing row of the class (graded with Mesa 25) says, under
    the scene's name, which object failed and how; no passing row says anything."""
    graded = grade(classroom, "25")
    from helpers.chromium import browser
    from selenium.webdriver.common.by import By

    with tempfile.TemporaryDirectory(prefix="vkengine-chromium-") as profile:
        driver = browser(Path(profile))
        try:
            driver.get((graded["report"] / "index.html").resolve().as_uri())
            seen = {}
            for table in driver.find_elements(By.CSS_SELECTOR, "table.scenes"):
                group = table.get_attribute("data-group")
                for body in table.find_elements(By.CSS_SELECTOR, ":scope > tbody"):
                    whys = body.find_elements(By.CSS_SELECTOR, ".why")
                    status = body.get_attribute("class")
                    assert (status == "fail") == bool(whys), (group, status)
                    if whys:
                        assert whys[0].is_displayed()
                        seen.setdefault(group, []).append(whys[0].text)
        finally:
            driver.quit()
    assert set(seen) == set(MISTAKES)
    for group, (_, _, says, _) in MISTAKES.items():
        assert any(says in text for text in seen[group]), (group, seen[group])
        assert all(re.search(r"(differs|missing|extra)", t) for t in seen[group]), seen[group]
