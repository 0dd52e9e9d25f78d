"""``vkengine batch`` as a user runs it: inputs, outputs, the table, failures, workers."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from helpers.reference import prepare_scene
from helpers.scenes import colour, model, scene_file
from PIL import Image

import vkengine

pytestmark = pytest.mark.vulkan

LIGHT = '<light type="directional" dirx="0" diry="0" dirz="1"/>'


def run_batch(*args: str, cwd: Path | None = None) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-W", "error::RuntimeWarning", "-m", "vkengine",
                           "batch", *args], capture_output=True, text=True, timeout=300,
                          cwd=cwd)


def scenes(tmp: Path) -> list[Path]:
    """Three scenes in ``tmp/scenes`` sharing sphere.3d; b spins."""
    d = tmp / "scenes"
    d.mkdir()
    a = scene_file(d, model("sphere.3d", colour(diffuse="255 255 255")), LIGHT).rename(d / "a.xml")
    b = scene_file(d, '<transform><rotate time="2" x="0" y="1" z="0"/></transform>'
                   + model("box.3d", colour(diffuse="255 0 0")), LIGHT).rename(d / "b.xml")
    c = scene_file(d, model("sphere.3d", colour(diffuse="0 255 0")), LIGHT).rename(d / "c.xml")
    return [a, b, c]


def image(path: Path) -> np.ndarray:
    with Image.open(path) as im:
        return np.asarray(im)


def test_batch_renders_a_glob_and_prints_a_table(tmp_path: Path) -> None:
    a, b, c = scenes(tmp_path)
    out = tmp_path / "out"
    done = run_batch(str(tmp_path / "scenes" / "*.xml"), "--out", str(out))
    assert done.returncode == 0, done.stdout + done.stderr
    assert done.stderr == ""   # no progress bar: stderr is not a terminal
    lines = done.stdout.splitlines()
    assert lines[0].split()[:3] == ["scene", "renders", "ms"]
    assert [row.split()[0] for row in lines[1:4]] == ["a", "b", "c"]
    assert all(row.split()[-1] == "ok" for row in lines[1:4])
    assert lines[-1].startswith("3 scenes, 3 renders in") and "0 failed" in lines[-1]
    for scene in (a, b, c):
        assert (image(out / f"{scene.stem}.png") == vkengine.render(scene)).all()


def test_batch_bad_scene_is_a_row_and_the_others_render(tmp_path: Path) -> None:
    a, _, c = scenes(tmp_path)
    bad = tmp_path / "scenes" / "bad.xml"
    bad.write_text("<world><group><models><model file='nowhere.3d'/></models></group></world>")
    out = tmp_path / "out"
    done = run_batch(str(a), str(bad), str(tmp_path / "missing.xml"), str(c), "--out", str(out))
    assert done.returncode == 1
    rows = {line.split()[0]: line for line in done.stdout.splitlines()[1:-1]}
    assert "error:" in rows["bad"] and "nowhere.3d" in rows["bad"]
    assert "error:" in rows["missing"] and "missing.xml" in rows["missing"]
    assert rows["a"].endswith("ok") and rows["c"].endswith("ok")
    assert sorted(p.name for p in out.iterdir()) == ["a.png", "c.png"]
    assert "2 failed" in done.stdout.splitlines()[-1]


def test_batch_time_samples_and_a_list_file(tmp_path: Path) -> None:
    _, b, _ = scenes(tmp_path)
    listing = tmp_path / "list.txt"
    listing.write_text("# two scenes\nscenes/b.xml\n\nscenes/a.xml  # the sphere\n")
    out = tmp_path / "out"
    done = run_batch(str(listing), "--out", str(out), "--time", "0,0.25", "--time", "0.5",
                     "--size", "40x30", "--format", "webp")
    assert done.returncode == 0, done.stdout + done.stderr
    names = sorted(p.name for p in out.iterdir())
    assert names == sorted(f"{s}_t{t}.webp" for s in "ab" for t in ("0", "0.25", "0.5"))
    with vkengine.Renderer() as r:
        for t in (0, 0.25, 0.5):
            want = r.render(b, time=t, size=(40, 30))
            got = image(out / f"b_t{t:g}.webp")
            assert (got[..., :3] == want[..., :3]).all()
    frames = [image(out / f"b_t{t}.webp").astype(int) for t in ("0", "0.25")]
    assert np.abs(frames[0] - frames[1]).max() > 30


def test_batch_with_workers_gives_the_same_images(tmp_path: Path) -> None:
    scenes(tmp_path)
    one, two = tmp_path / "one", tmp_path / "two"
    pattern = str(tmp_path / "scenes" / "*.xml")
    assert run_batch(pattern, "--out", str(one)).returncode == 0
    done = run_batch(pattern, "--out", str(two), "--jobs", "2")
    assert done.returncode == 0, done.stdout + done.stderr
    for p in sorted(one.iterdir()):
        assert (image(p) == image(two / p.name)).all()


def test_batch_compare_against_a_folder_of_references(tmp_path: Path) -> None:
    a, b, c = scenes(tmp_path)
    refs = tmp_path / "refs" / "deep"
    refs.mkdir(parents=True)
    # References made in the course's look (axes, Gouraud): a matches, b is an eighth of
    # a turn later.
    Image.fromarray(vkengine.render(a, axes=True, shading="gouraud")[..., :3]).save(
        refs / "a.png")
    Image.fromarray(vkengine.render(b, time=0.25, axes=True, shading="gouraud")[..., :3]).save(
        refs / "b.png")
    out = tmp_path / "out"
    done = run_batch(str(a), str(b), str(c), "--out", str(out), "--compare",
                     str(tmp_path / "refs"))
    assert done.returncode == 1, done.stdout + done.stderr
    rows = {line.split()[0]: line for line in done.stdout.splitlines()[1:-1]}
    assert rows["a"].endswith("pass") and " 0.00 " in rows["a"]
    assert "FAIL" in rows["b"] and (out / "b_diff.png").exists()
    assert rows["c"].endswith("ok (no reference)")
    assert "1 did not match" in done.stdout.splitlines()[-1]


def test_batch_usage_errors(tmp_path: Path) -> None:
    done = run_batch(str(tmp_path / "none" / "*.xml"), "--out", str(tmp_path / "o"))
    assert done.returncode == 2
    assert "no file matches" in done.stderr and "no scenes to render" in done.stderr
    done = run_batch(str(tmp_path), "--out", str(tmp_path / "o"), "--time", "nan")
    assert done.returncode == 2 and "--time" in done.stderr
    (tmp_path / "file").write_text("")
    done = run_batch(str(tmp_path), "--out", str(tmp_path / "file"))
    assert done.returncode == 2 and "--out" in done.stderr and "not a directory" in done.stderr


@pytest.mark.parametrize("name", ["phase2/test_2_1", "phase4/test_4_3"])
def test_batch_compare_course_scenes(tmp_path: Path, name: str, reference: Path) -> None:
    xml = prepare_scene(reference / f"{name}.xml", tmp_path / "scene")
    done = run_batch(str(xml), "--out", str(tmp_path / "out"), "--compare", str(reference))
    assert done.returncode == 0, done.stdout + done.stderr
    assert done.stdout.splitlines()[1].endswith("pass")


def test_batch_progress_bar_on_a_terminal(tmp_path: Path) -> None:
    """stderr on a terminal (a pseudo-terminal here) gets the progress bar; elsewhere
    nothing (the other tests check an empty stderr)."""
    import os
    import pty

    scenes(tmp_path)
    master, slave = pty.openpty()
    proc = subprocess.Popen([sys.executable, "-m", "vkengine", "batch",
                             str(tmp_path / "scenes"), "--out", str(tmp_path / "out")],
                            stdout=subprocess.PIPE, stderr=slave, text=True)
    os.close(slave)
    chunks = []
    while True:
        try:
            data = os.read(master, 4096)
        except OSError:   # EIO: the child closed the terminal
            break
        if not data:
            break
        chunks.append(data)
    os.close(master)
    out, _ = proc.communicate(timeout=120)
    assert proc.returncode == 0, out
    bar = b"".join(chunks).decode()
    assert "\r[" in bar and "] 3/3 scenes" in bar and "#" * 30 in bar
    assert "\r[" not in out
