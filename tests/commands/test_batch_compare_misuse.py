"""``vkengine batch`` and ``vkengine compare`` on what users get wrong: names the system
refuses, outputs that would collide or land on the inputs, symbolic-link loops, big images,
scenes the object regions once failed on, usage errors, empty reference folders and sizes a
format cannot hold. Each ends in one line and a non-zero exit, nothing written, or works."""

from __future__ import annotations

import json
import subprocess
import sys
import tracemalloc
from pathlib import Path

import numpy as np
import pytest
from helpers.scenes import colour, model, scene_file
from PIL import Image

import vkengine
from vkengine.commands import compare as cmp
from vkengine.errors import EngineError

pytestmark = pytest.mark.vulkan

LIGHT = '<light type="directional" dirx="0" diry="0" dirz="1"/>'


def run(*args: str, cwd: Path | None = None, timeout: float = 180
        ) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-W", "error::RuntimeWarning", "-m", "vkengine",
                           *args], capture_output=True, text=True, timeout=timeout, cwd=cwd)


def one_line_error(done: subprocess.CompletedProcess, *parts: str) -> None:
    """Exit 1 or 2, stderr one line with every part, no traceback."""
    assert done.returncode in (1, 2), done.stdout + done.stderr
    assert done.stderr.count("\n") == 1, done.stderr
    assert "Traceback" not in done.stderr and "Error:" not in done.stderr.split(": ", 1)[0]
    for part in parts:
        assert part in done.stderr, done.stderr


def sphere_scene(folder: Path, name: str, rgb: str = "255 255 255", size: int = 32) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    path = scene_file(folder, model("sphere.3d", colour(diffuse=rgb)), LIGHT, size=size)
    return path.rename(folder / name)


def image(path: Path) -> np.ndarray:
    with Image.open(path) as im:
        return np.asarray(im)


# -- 1. names the system refuses --------------------------------------------------------------

def test_batch_names_the_system_refuses_are_one_line(tmp_path: Path) -> None:
    """Each name the system refuses is one short line; the batch goes on with the scenes it
    can do (issue 32 §14: one long name once aborted every group's render)."""
    scene = sphere_scene(tmp_path, "a.xml")
    out = tmp_path / "out"
    long = "a" * 300
    done = run("batch", str(tmp_path / f"{long}.xml"), "--out", str(out))
    assert done.returncode == 2 and "too long" in done.stderr, done.stderr
    assert all(len(line) < 200 for line in done.stderr.splitlines()), done.stderr
    assert "no scenes to render" in done.stderr and not out.exists()
    done = run("batch", str(scene), "--out", str(tmp_path / long))
    one_line_error(done, "--out", "too long")
    assert len(done.stderr) < 300
    listing = tmp_path / "list.txt"
    listing.write_bytes(b"a.xml\nb\0c.xml\n")
    done = run("batch", str(listing), str(tmp_path / f"{long}.xml"), "--out", str(out))
    assert done.returncode == 1, done.stdout + done.stderr
    assert f"{listing}:2:" in done.stderr and "NUL" in done.stderr, done.stderr
    assert done.stderr.count("\n") == 2 and "Traceback" not in done.stderr, done.stderr
    assert (out / "a.png").is_file()   # the list's good line was rendered
    # A scene whose output name (its stem and _t<T>.png) the system would refuse: the name
    # is cut to fit (its start, a hash, its end), and it renders.
    stem = "s" * 250
    sphere_scene(tmp_path / "long", f"{stem}.xml")
    out2 = tmp_path / "out2"
    done = run("batch", str(tmp_path / "long"), "--out", str(out2), "--time", "0,0.5")
    assert done.returncode == 0, done.stdout + done.stderr
    names = sorted(p.name for p in out2.iterdir())
    assert len(names) == 2 and all(len(n.encode()) <= 255 for n in names), names
    assert {n.rpartition("_")[2] for n in names} == {"t0.png", "t0.5.png"}


# -- 2. output names collide -----------------------------------------------------------------

def test_batch_output_names_are_unique(tmp_path: Path) -> None:
    """a/x.xml and b/a/x.xml were both a_x.png (one render lost, both rows ok); a scene
    named like another's diff picture took its name too."""
    colours = {"a/x.xml": "255 0 0", "b/a/x.xml": "0 255 0", "c/a_x.xml": "0 0 255",
               "d/A_X.xml": "255 255 0", "e/x_1.xml": "0 255 255"}
    scenes = [sphere_scene(tmp_path / Path(rel).parent, Path(rel).name, rgb)
              for rel, rgb in colours.items()]
    out = tmp_path / "out"
    done = run("batch", *map(str, scenes), "--out", str(out))
    assert done.returncode == 0, done.stdout + done.stderr
    rows = done.stdout.splitlines()[1:-1]
    names = [row.split()[0] for row in rows]
    assert len(names) == len(set(n.casefold() for n in names)) == len(scenes)
    files = sorted(out.iterdir())
    assert len(files) == len(scenes)
    for scene, name in zip(scenes, names, strict=True):
        assert (image(out / f"{name}.png") == vkengine.render(scene)).all()


# -- 3. outputs over inputs ------------------------------------------------------------------

def test_batch_refuses_to_write_over_its_references(tmp_path: Path) -> None:
    scene = sphere_scene(tmp_path / "scenes", "a.xml")
    refs = tmp_path / "refs"
    refs.mkdir()
    other = np.zeros((32, 32, 3), np.uint8)
    Image.fromarray(other).save(refs / "a.png")
    before = (refs / "a.png").read_bytes()
    for out, refdir in ((refs, refs), (tmp_path, refs)):
        done = run("batch", str(scene), "--out", str(out), "--compare", str(refdir))
        one_line_error(done, "--out", "--compare")
        assert (refs / "a.png").read_bytes() == before
        assert sorted(p.name for p in refs.iterdir()) == ["a.png"]


def test_batch_refuses_to_write_over_a_texture_of_its_scenes(tmp_path: Path) -> None:
    """``earth.xml`` textured with ``earth.png`` beside it: a batch into that folder would
    name its render ``earth.png``; also a render named like another scene's texture."""
    folder = tmp_path / "scenes"
    folder.mkdir()
    Image.fromarray(np.full((8, 8, 3), 90, np.uint8)).save(folder / "earth.png")
    earth = scene_file(folder, model("sphere.3d", texture="earth.png"), LIGHT, size=32)
    earth = earth.rename(folder / "earth.xml")
    texture = (folder / "earth.png").read_bytes()
    done = run("batch", str(earth), "--out", str(folder))
    one_line_error(done, "earth.png would be written over", str(folder / "earth.png"),
                   "earth.xml")
    assert (folder / "earth.png").read_bytes() == texture
    # Another scene's texture: box.png is a.xml's, and box.xml's render would be box.png.
    Image.fromarray(np.full((8, 8, 3), 10, np.uint8)).save(folder / "box.png")
    a = scene_file(folder, model("sphere.3d", texture="box.png"), LIGHT, size=32)
    a = a.rename(folder / "a.xml")
    box = scene_file(folder, model("box.3d"), LIGHT, size=32).rename(folder / "box.xml")
    before = (folder / "box.png").read_bytes()
    done = run("batch", str(a), str(box), "--out", str(folder))
    one_line_error(done, "box.png would be written over", "read by", "a.xml")
    assert (folder / "box.png").read_bytes() == before
    # The same where a.xml's model is missing (a.xml fails, box.xml would still write).
    a.write_text(a.read_text().replace('file="sphere.3d"', 'file="nope.3d"'))
    done = run("batch", str(a), str(box), "--out", str(folder))
    one_line_error(done, "box.png would be written over", "read by", "a.xml")
    assert (folder / "box.png").read_bytes() == before
    assert sorted(p.name for p in folder.iterdir()) == [
        "a.xml", "box.3d", "box.png", "box.xml", "earth.png", "earth.xml", "plane.3d",
        "sphere.3d"]


def test_compare_refuses_to_write_the_diff_over_an_input(tmp_path: Path) -> None:
    a = np.zeros((32, 32, 3), np.uint8)
    b = a.copy()
    b[8:20, 8:20] = 200
    Image.fromarray(a).save(tmp_path / "a.png")
    Image.fromarray(b).save(tmp_path / "ref.png")
    (tmp_path / "link.png").symlink_to(tmp_path / "ref.png")
    before = {p: (tmp_path / p).read_bytes() for p in ("a.png", "ref.png")}
    for out in ("ref.png", "a.png", "link.png", "./ref.png"):
        done = run("compare", "a.png", "ref.png", "--out", out, cwd=tmp_path)
        one_line_error(done, f"--out {Path(out)}")
        assert done.returncode == 2
        assert {p: (tmp_path / p).read_bytes() for p in before} == before


# -- 4. symbolic-link loops --------------------------------------------------------------------

def test_batch_glob_and_folder_through_link_loops(tmp_path: Path) -> None:
    d = tmp_path / "d"
    sphere_scene(d / "sub", "a.xml")
    for name, target in (("l1", "."), ("l2", "."), ("l3", ".."), ("sub/up", "..")):
        (d / name).symlink_to(target)
    for arg in (str(d / "**" / "*.xml"), str(d)):
        done = run("batch", arg, "--out", str(tmp_path / "out"), timeout=60)
        assert done.returncode == 0, done.stdout + done.stderr
        assert [row.split()[0] for row in done.stdout.splitlines()[1:-1]] == ["a"]


# -- 5. compare memory and big images --------------------------------------------------------

def _old_measure(a: np.ndarray, b: np.ndarray) -> tuple[float, float, np.ndarray]:
    """The figures as first written: whole images in float64 (MAE, IoU, per-pixel diff)."""
    def blur(img: np.ndarray) -> np.ndarray:
        radius = int(np.ceil(3 * cmp.SIGMA))
        x = np.arange(-radius, radius + 1)
        k = np.exp(-(x ** 2) / (2 * cmp.SIGMA ** 2))
        k /= k.sum()
        out = img.astype(np.float64)
        for axis in (0, 1):
            pad = [(0, 0)] * 3
            pad[axis] = (radius, radius)
            padded = np.pad(out, pad, mode="edge")
            acc = np.zeros_like(out)
            window = [slice(None)] * 3
            for i, w in enumerate(k):
                window[axis] = slice(i, i + out.shape[axis])
                acc += w * padded[tuple(window)]
            out = acc
        return out

    fa, fb = blur(a), blur(b)
    ma = cmp.max_filter(fa @ cmp.LUMA > cmp.DRAWN_LUMA, cmp.DILATE)
    mb = cmp.max_filter(fb @ cmp.LUMA > cmp.DRAWN_LUMA, cmp.DILATE)
    diff = np.abs(fa - fb).mean(axis=2)
    return float(diff.mean()), float((ma & mb).sum() / (ma | mb).sum()), diff


def _pair(n: int) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(n)
    a = np.zeros((n, n, 3), np.uint8)
    yy, xx = np.mgrid[0:n, 0:n]
    a[(xx - n / 2) ** 2 + (yy - n / 3) ** 2 < (n / 4) ** 2] = (200, 120, 60)
    a[::37] = 255
    b = np.clip(np.roll(a, 2, axis=1).astype(int) + rng.integers(-20, 20, a.shape), 0, 255)
    return a, b.astype(np.uint8)


def test_compare_figures_unchanged_and_memory_bounded() -> None:
    for n in (37, 300):
        a, b = _pair(n)
        mae, iou, diff = _old_measure(a, b)
        m = cmp.measure(a, b)
        assert (m.mae(), m.iou()) == pytest.approx((mae, iou), rel=1e-12, abs=1e-12)
        region = np.zeros((n, n), bool)
        region[: n // 2, n // 3:] = True
        assert m.mae(region) == pytest.approx(diff[region].mean(), rel=1e-6)
    a, b = _pair(2048)   # the inputs are 6 bytes a pixel; measure's own arrays about 8
    tracemalloc.start()
    try:
        tracemalloc.reset_peak()
        base = tracemalloc.get_traced_memory()[0]
        m = cmp.measure(a, b)
        m.mae(), m.iou()
        peak = tracemalloc.get_traced_memory()[1] - base
    finally:
        tracemalloc.stop()
    assert peak / a.shape[0] / a.shape[1] < 10, f"{peak / 1024 ** 2:.0f} MiB"


def test_compare_out_picture_is_built_without_full_size_arrays() -> None:
    """``compare --out``'s picture is pasted band by band into one Pillow image: the arrays
    numpy allocates on the way are a band's (a few MB, under 2 bytes a pixel at 2048x2048;
    a full-size array of the picture, as before, is 9 bytes a pixel and the heat map 3 more),
    and the picture is render | reference | heat map as before."""
    a, b = _pair(2048)
    tracemalloc.start()
    try:
        tracemalloc.reset_peak()
        base = tracemalloc.get_traced_memory()[0]
        picture = cmp.side_by_side_picture(a, b)
        peak = tracemalloc.get_traced_memory()[1] - base
    finally:
        tracemalloc.stop()
    assert peak / a.shape[0] / a.shape[1] < 2, f"{peak / 1024 ** 2:.0f} MiB"
    px = np.asarray(picture)
    w = a.shape[1]
    assert px.shape == (2048 + 16, 3 * w + 8, 3)
    assert np.array_equal(px[16:, :w], a[..., :3])
    assert np.array_equal(px[16:, w + 4:2 * w + 4], b[..., :3])
    assert np.array_equal(px[16:, 2 * w + 8:], cmp.heat_map(a, b))


def test_compare_image_over_the_pixel_limit_is_one_line(tmp_path: Path,
                                                         monkeypatch: pytest.MonkeyPatch) -> None:
    """Pillow only warns between one and two times its limit (the warning was printed and the
    image compared); over twice it raised. Both are one EngineError, no warning."""
    import warnings

    from PIL import Image as PILImage

    path = tmp_path / "big.png"
    Image.fromarray(np.zeros((40, 40, 3), np.uint8)).save(path)
    for limit in (1000, 500):   # 1600 pixels: 1.6 and 3.2 times the limit
        monkeypatch.setattr(PILImage, "MAX_IMAGE_PIXELS", limit)
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            with pytest.raises(EngineError, match=r"big\.png: .*limit of"):
                cmp.read_image(path)


def test_compare_out_of_memory_is_one_line(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                           capsys: pytest.CaptureFixture) -> None:
    Image.fromarray(np.zeros((8, 8, 3), np.uint8)).save(tmp_path / "a.png")

    def no_memory(*args: object, **kwargs: object) -> None:
        raise MemoryError

    monkeypatch.setattr(cmp, "measure", no_memory)
    a = str(tmp_path / "a.png")
    assert cmp.main([a, a]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "not enough memory" in err and "a.png" in err


def test_batch_out_of_memory_in_compare_fails_that_row(tmp_path: Path,
                                                      monkeypatch: pytest.MonkeyPatch,
                                                      capsys: pytest.CaptureFixture) -> None:
    """A ``MemoryError`` while a worker compares is that scene's error, one row: the other
    scene is rendered and compared, the table printed, exit 1, no traceback."""
    from vkengine.commands import batch

    a = sphere_scene(tmp_path / "scenes", "a.xml")
    b = sphere_scene(tmp_path / "scenes", "b.xml", rgb="255 0 0")
    refs = tmp_path / "refs"
    refs.mkdir()
    for name in ("a", "b"):
        Image.fromarray(np.zeros((32, 32, 3), np.uint8)).save(refs / f"{name}.png")
    real, calls = cmp.measure, []

    def measure(render: np.ndarray, reference: np.ndarray, *args: object) -> object:
        calls.append(1)
        if len(calls) == 2:   # b's comparison (one worker: the scenes in order)
            raise MemoryError
        return real(render, reference, *args)

    monkeypatch.setattr(cmp, "measure", measure)
    code = batch.main([str(a), str(b), "--out", str(tmp_path / "out"), "--compare", str(refs)])
    out, err = capsys.readouterr()
    assert code == 1, out + err
    assert f"{b}: not enough memory to render and compare it" in out
    assert "Traceback" not in out + err
    assert (tmp_path / "out" / "a.png").is_file()


# -- 6. --objects on scenes the regions' copy got wrong ------------------------------------------

def test_compare_objects_with_a_sibling_texture_and_many_groups(tmp_path: Path) -> None:
    Image.fromarray(np.full((4, 4, 3), 180, np.uint8)).save(tmp_path / "tex8.png")
    body = ('<models><model file="sphere.3d"/><texture file="tex8.png"/></models>'
            '<group><transform><translate x="2" y="0" z="0"/></transform>'
            '<models><model file="box.3d"/></models></group>'
            '<group><models><model file="box.3d"/></models></group>')
    scene = scene_file(tmp_path, body, LIGHT, size=64).rename(tmp_path / "tex.xml")
    ref = tmp_path / "ref.png"
    Image.fromarray(vkengine.render(scene, axes=True, shading="gouraud")[..., :3]).save(ref)
    done = run("compare", str(scene), str(ref), "--objects", "--json")
    assert done.returncode == 0, done.stdout + done.stderr
    assert len(json.loads(done.stdout)["objects"]) == 3
    # 220 top-level groups: more than the 215 colours of one pass.
    n = 220
    groups = "".join(f'<group><transform><translate x="{(i % 20) * 0.5 - 5}" '
                     f'y="{(i // 20) * 0.5 - 3}" z="0"/><scale x="0.2" y="0.2" z="0.2"/>'
                     f'</transform><models><model file="box.3d"/>'
                     f'<texture file="tex8.png"/></models></group>' for i in range(n))
    world = (f'<world><window width="160" height="120"/><camera><position x="0" y="0" z="12"/>'
             '<lookAt x="0" y="0" z="0"/><up x="0" y="1" z="0"/><projection fov="60" '
             f'near="1" far="100"/></camera><lights>{LIGHT}</lights>{groups}</world>')
    many = tmp_path / "many.xml"
    many.write_text(world)
    ref = tmp_path / "many.png"
    Image.fromarray(vkengine.render(many, axes=True, shading="gouraud")[..., :3]).save(ref)
    done = run("compare", str(many), str(ref), "--objects", "--json")
    assert done.returncode == 0, done.stdout + done.stderr
    objects = json.loads(done.stdout)["objects"]
    assert len(objects) == n and all(o["pixels"] > 0 for o in objects)
    assert "vkengine-compare-" not in done.stdout + done.stderr


# -- 7. usage errors are one line ------------------------------------------------------------------

@pytest.mark.parametrize("command", ["compare", "batch", "check"])
def test_usage_errors_are_one_line(command: str) -> None:
    for args in ([], ["--no-such-option", "x"]):
        done = run(command, *args, timeout=60)
        assert done.returncode == 2
        assert done.stderr.count("\n") == 1 and "usage:" not in done.stderr, done.stderr


# -- 8. --compare with nothing to compare ---------------------------------------------------------

def test_batch_compare_with_no_matching_reference_fails(tmp_path: Path) -> None:
    scene = sphere_scene(tmp_path / "scenes", "a.xml")
    refs = tmp_path / "refs"
    refs.mkdir()
    out = tmp_path / "out"
    done = run("batch", str(scene), "--out", str(out), "--compare", str(refs))
    one_line_error(done, f"--compare {refs}", "no .png")
    assert not out.exists()
    Image.fromarray(np.zeros((32, 32, 3), np.uint8)).save(refs / "other.png")
    done = run("batch", str(scene), "--out", str(out), "--compare", str(refs))
    one_line_error(done, f"--compare {refs}", "a.xml")
    assert not out.exists()


# -- 9. sizes a format cannot hold -----------------------------------------------------------

def test_batch_size_beyond_the_format_is_refused_before_rendering(tmp_path: Path) -> None:
    scene = sphere_scene(tmp_path / "scenes", "a.xml")
    out = tmp_path / "out"
    done = run("batch", str(scene), "--out", str(out), "--format", "webp",
               "--size", "16384x8")
    one_line_error(done, "WebP", "16384x8")
    assert not out.exists()
    wide = tmp_path / "scenes" / "wide.xml"
    wide.write_text(scene.read_text().replace('width="32"', 'width="16384"'))
    done = run("batch", str(scene), str(wide), "--out", str(out), "--format", "webp")
    assert done.returncode == 1, done.stdout + done.stderr
    assert "Traceback" not in done.stderr
    rows = {row.split()[0]: row for row in done.stdout.splitlines()[1:-1]}
    assert rows["a"].endswith("ok") and "error:" in rows["wide"] and "WebP" in rows["wide"]
    assert "wide.xml" in rows["wide"]
    assert sorted(p.name for p in out.iterdir()) == ["a.webp"]
