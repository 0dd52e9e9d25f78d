"""Bad input files: symbolic-link loops, positions that are not (N, 3), FIFOs and devices,
every Pillow image mode, the trimesh path's messages, UTF-16/UTF-32 scenes, and ascii
models kept as they are by ``vkengine models``.

The rule: one line naming the file (and the scene line) and what is wrong, exit 1 or 2, no
traceback, nothing written. Anything that could hang on a FIFO or read /dev/zero runs in a
subprocess with a timeout (and a memory limit), so a regression fails instead of hanging.
"""

from __future__ import annotations

import base64
import json
import os
import resource
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

import generator as g
from generator import ModelError, read_model
from vkengine.errors import EngineError, SceneError
from vkengine.scene import load_scene
from vkengine.scene.loader import check_scene

pytestmark = pytest.mark.vulkan

BIN = Path(sys.executable).parent
SCENE = """<world>
    <window width="32" height="32"/>
    <camera><position x="0" y="0" z="5"/><lookAt x="0" y="0" z="0"/><up x="0" y="1" z="0"/>
    </camera>
    <group>
        <models>
            <model file="{model}">{texture}</model>
        </models>
    </group>
</world>
"""


def _scene(folder: Path, model: str = "m.3d", texture: str | None = None,
           name: str = "scene.xml") -> Path:
    tex = f'<texture file="{texture}"/>' if texture else ""
    path = folder / name
    path.write_text(SCENE.format(model=model, texture=tex))
    return path


def _limit_memory() -> None:
    # /dev/zero read without bound must end in a MemoryError, not take the machine.
    resource.setrlimit(resource.RLIMIT_AS, (3 << 30, 3 << 30))


def _run(argv: list[str], timeout: float = 60) -> subprocess.CompletedProcess[str]:
    """Run a command; a hang (a FIFO opened for reading) fails the test after ``timeout``."""
    try:
        return subprocess.run(argv, capture_output=True, text=True, timeout=timeout,
                              preexec_fn=_limit_memory)
    except subprocess.TimeoutExpired:
        pytest.fail(f"{' '.join(argv)} did not finish within {timeout} s (it hangs)")


def _py(code: str, *args: str, timeout: float = 60) -> subprocess.CompletedProcess[str]:
    return _run([sys.executable, "-c", code, *args], timeout=timeout)


def _one_line(done: subprocess.CompletedProcess[str], *expected: str) -> str:
    """The command's stderr is one line holding every ``expected`` text; no traceback."""
    err = done.stderr.strip()
    assert done.returncode in (1, 2), (done.returncode, done.stdout, done.stderr)
    assert "Traceback" not in err and len(err.splitlines()) == 1, err
    for text in expected:
        assert text in err, err
    return err


# Runs read_model / load_scene / check_scene / read_image on argv[1] and prints the one-line
# error, or "ok".
_READ = """
import sys
from pathlib import Path
what, path = sys.argv[1], Path(sys.argv[2])
try:
    if what == "model":
        import generator
        generator.read_model(path)
    elif what == "scene":
        from vkengine.scene import load_scene
        load_scene(path)
    elif what == "check":
        from vkengine.scene.loader import check_scene
        print("\\n".join(check_scene(path).report_lines()))
    elif what == "image":
        from vkengine.rendering.resources import read_image
        read_image(path)
    elif what == "patch":
        import generator
        generator.read_patch_file(path)
    print("ok")
except Exception as exc:
    print(f"{type(exc).__name__}: {exc}")
"""


def _read(what: str, path: Path) -> str:
    done = _py(_READ, what, str(path))
    assert done.returncode == 0 and done.stderr == "", done.stderr
    return done.stdout.strip()


# --- 1. symbolic-link loops --------------------------------------------------------------


@pytest.fixture
def loops(tmp_path: Path) -> Path:
    g.write_model(tmp_path / "m.3d", g.sphere(1.0, 6, 4))
    (tmp_path / "loop.3d").symlink_to("loop.3d")
    (tmp_path / "a.png").symlink_to("b.png")
    (tmp_path / "b.png").symlink_to("a.png")
    return tmp_path


def test_a_symlink_loop_as_model_or_texture_is_one_error(loops: Path) -> None:
    scene = _scene(loops, model="loop.3d")
    with pytest.raises(SceneError, match=r"scene\.xml:7: model file .*loop\.3d.*: a loop of "
                       "symbolic links"):
        load_scene(scene)
    with pytest.raises(SceneError, match=r"scene\.xml:7: model file .*a loop of symbolic"):
        load_scene(scene, check_files=False)
    textured = _scene(loops, texture="a.png", name="t.xml")
    with pytest.raises(SceneError, match=r"t\.xml:7: texture file .*a\.png.*: a loop of "
                       "symbolic links"):
        load_scene(textured)
    lines = check_scene(textured).report_lines()
    assert len(lines) == 1 and "a loop of symbolic links" in lines[0], lines
    with pytest.raises(ModelError, match=r"loop\.3d: cannot read: a loop of symbolic links"):
        read_model(loops / "loop.3d")


def test_a_symlink_loop_in_the_resource_caches(loops: Path) -> None:
    from vkengine.rendering.resources import MeshCache, TextureCache, read_image

    with pytest.raises(EngineError, match=r"a\.png: .*a loop of symbolic links"):
        read_image(loops / "a.png")
    with pytest.raises(EngineError, match="a loop of symbolic links"):
        MeshCache(ctx=None).get(loops / "loop.3d")  # type: ignore[arg-type]
    with pytest.raises(EngineError, match="a loop of symbolic links"):
        TextureCache(ctx=None).get(loops / "a.png")  # type: ignore[arg-type]


def test_symlink_loops_on_the_command_line(loops: Path) -> None:
    scene = _scene(loops, model="loop.3d")
    out = loops / "out.png"
    _one_line(_run([str(BIN / "vkengine"), str(scene), "-o", str(out)]),
              "scene.xml:7:", "a loop of symbolic links")
    assert not out.exists()
    done = _run([str(BIN / "vkengine"), "check", str(scene)])
    assert done.returncode == 1 and "Traceback" not in done.stderr, done.stderr
    assert "a loop of symbolic links" in done.stdout
    _one_line(_run([str(BIN / "vkengine"), "models", str(scene)]), "a loop of symbolic links")
    _one_line(_run([str(BIN / "generator"), "info", str(loops / "loop.3d")]),
              "loop.3d: cannot read: a loop of symbolic links")


# --- 2. positions that are not (N, 3) ------------------------------------------------------


def _gltf(path: Path, positions: np.ndarray, kind: str) -> None:
    pos = positions.astype(np.float32).tobytes()
    idx = np.array([0, 1, 2], np.uint16).tobytes() + b"\0\0"
    data = pos + idx
    uri = "data:application/octet-stream;base64," + base64.b64encode(data).decode()
    path.write_text(json.dumps({
        "asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0]}],
        "nodes": [{"mesh": 0}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1}]}],
        "buffers": [{"byteLength": len(data), "uri": uri}],
        "bufferViews": [{"buffer": 0, "byteOffset": 0, "byteLength": len(pos)},
                        {"buffer": 0, "byteOffset": len(pos), "byteLength": 6}],
        "accessors": [{"bufferView": 0, "componentType": 5126, "count": 3, "type": kind},
                      {"bufferView": 1, "componentType": 5123, "count": 3,
                       "type": "SCALAR"}],
    }))


def test_positions_with_two_coordinates_are_refused(tmp_path: Path) -> None:
    (tmp_path / "flat.obj").write_bytes(b"v 0 0\nv 1 0\nv 0 1\nf 1 2 3\n")
    with pytest.raises(ModelError, match=r"flat\.obj: .*2 coordinates.*not 3"):
        read_model(tmp_path / "flat.obj")
    _gltf(tmp_path / "flat.gltf", np.array([[0, 0], [1, 0], [0, 1]]), "VEC2")
    with pytest.raises(ModelError, match=r"flat\.gltf: .*2 coordinates.*not 3"):
        read_model(tmp_path / "flat.gltf")
    _gltf(tmp_path / "ok.gltf", np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]]), "VEC3")
    assert read_model(tmp_path / "ok.gltf").triangle_count == 1
    _one_line(_run([str(BIN / "generator"), "info", str(tmp_path / "flat.obj")]),
              "flat.obj:", "2 coordinates")
    scene = _scene(tmp_path, model="flat.gltf")
    lines = check_scene(scene).report_lines()
    assert len(lines) == 1 and "2 coordinates" in lines[0], lines


def test_checked_mesh_checks_every_shape() -> None:
    from generator.formats import checked_mesh

    tri = np.array([[0, 1, 2]])
    pos = np.zeros((3, 3))
    with pytest.raises(ModelError, match="m: vertex positions have 2 coordinates"):
        checked_mesh("m", np.zeros((3, 2)), None, None, tri)
    with pytest.raises(ModelError, match="m: vertex normals have 2 components"):
        checked_mesh("m", pos, np.zeros((3, 2)), None, tri)
    with pytest.raises(ModelError, match="m: 2 normals for 3 vertices"):
        checked_mesh("m", pos, np.zeros((2, 3)), None, tri)
    with pytest.raises(ModelError, match="m: texture coordinates have 3 components"):
        checked_mesh("m", pos, None, np.zeros((3, 3)), tri)
    with pytest.raises(ModelError, match="m: faces have 4 corners"):
        checked_mesh("m", pos, None, None, np.array([[0, 1, 2, 0]]))


# --- 3. FIFOs and devices -----------------------------------------------------------------


@pytest.fixture
def fifos(tmp_path: Path) -> Path:
    os.mkfifo(tmp_path / "fifo.xml")
    os.mkfifo(tmp_path / "fifo.3d")
    os.mkfifo(tmp_path / "fifo.png")
    os.mkfifo(tmp_path / "fifo.patch")
    os.mkfifo(tmp_path / "m.mtl")
    os.mkfifo(tmp_path / "buf.bin")
    (tmp_path / "zero.xml").symlink_to("/dev/zero")
    (tmp_path / "zero.png").symlink_to("/dev/zero")
    (tmp_path / "zero.3d").symlink_to("/dev/zero")
    g.write_model(tmp_path / "m.3d", g.sphere(1.0, 6, 4))
    (tmp_path / "mtl.obj").write_bytes(b"mtllib m.mtl\nusemtl x\nv 0 0 0\nv 1 0 0\nv 0 1 0\n"
                                       b"vt 0 0\nf 1/1 2/1 3/1\n")
    (tmp_path / "buf.gltf").write_text(json.dumps({
        "asset": {"version": "2.0"}, "buffers": [{"byteLength": 42, "uri": "buf.bin"}]}))
    return tmp_path


def test_fifos_and_devices_as_scenes(fifos: Path) -> None:
    assert _read("scene", fifos / "fifo.xml").endswith(
        "fifo.xml: cannot read scene file: not a regular file (a FIFO)")
    assert _read("scene", fifos / "zero.xml").endswith(
        "zero.xml: cannot read scene file: not a regular file (a character device)")
    done = _run([str(BIN / "vkengine"), "check", str(fifos / "fifo.xml")])
    assert done.returncode == 1 and "not a regular file (a FIFO)" in done.stdout
    _one_line(_run([str(BIN / "vkengine"), str(fifos / "zero.xml"), "-o",
                    str(fifos / "o.png")]), "not a regular file (a character device)")


def test_fifos_and_devices_as_models(fifos: Path) -> None:
    for name in ("fifo.3d", "zero.3d"):
        kind = "FIFO" if name.startswith("fifo") else "character device"
        assert _read("model", fifos / name) == (
            f"ModelError: {fifos / name}: cannot read: not a regular file (a {kind})")
        _one_line(_run([str(BIN / "generator"), "info", str(fifos / name)]),
                  f"not a regular file (a {kind})")
    assert _read("model", fifos / "mtl.obj") == (
        f"ModelError: {fifos / 'mtl.obj'}: cannot read its material file m.mtl: not a "
        "regular file (a FIFO)")
    assert _read("model", fifos / "buf.gltf") == (
        f"ModelError: {fifos / 'buf.gltf'}: cannot read its buffer file buf.bin: not a "
        "regular file (a FIFO)")
    _one_line(_run([str(BIN / "generator"), "patch", str(fifos / "fifo.patch"), "2",
                    str(fifos / "p.3d")]), "fifo.patch", "not a regular file (a FIFO)")
    assert not (fifos / "p.3d").exists()


def test_models_does_not_write_into_a_fifo(fifos: Path) -> None:
    # A name that says how to make it: the generator would write into the FIFO and wait.
    os.mkfifo(fifos / "sphere_1_8_6.3d")
    scene = _scene(fifos, model="sphere_1_8_6.3d")
    done = _run([str(BIN / "vkengine"), "models", str(scene)], timeout=30)
    assert done.returncode == 1 and "Traceback" not in done.stderr, done.stderr
    assert "sphere_1_8_6.3d: not a regular file (a FIFO); not made" in done.stderr, done.stderr
    assert "running" not in done.stdout


def test_fifos_and_devices_as_textures(fifos: Path) -> None:
    for name, kind in (("fifo.png", "FIFO"), ("zero.png", "character device")):
        scene = _scene(fifos, texture=name, name=f"{name}.xml")
        out = _read("scene", scene)
        assert out.startswith(f"SceneError: {scene}:7: texture file ") and out.endswith(
            f": not a regular file (a {kind})"), out
        assert "not found" not in out
        out = _read("image", fifos / name)
        assert out == f"EngineError: {fifos / name}: cannot read texture image: not a " \
                      f"regular file (a {kind})", out


def test_files_over_the_size_bound_are_refused_unread(tmp_path: Path,
                                                      monkeypatch: pytest.MonkeyPatch) -> None:
    from generator import inputs

    scene = _scene(tmp_path)
    g.write_model(tmp_path / "m.3d", g.sphere(1.0, 6, 4))
    monkeypatch.setitem(inputs.LIMITS, "scene", 100)
    with pytest.raises(SceneError, match=r"scene\.xml: cannot read scene file: [\d,]+ bytes, "
                       "over the limit of 100 bytes for a scene file"):
        load_scene(scene)
    monkeypatch.setitem(inputs.LIMITS, "model", 100)
    g.write_obj(tmp_path / "m.obj", g.sphere(1.0, 6, 4))
    with pytest.raises(ModelError, match=r"m\.obj: cannot read: [\d,]+ bytes, over the limit "
                       "of 100 bytes for a model file"):
        read_model(tmp_path / "m.obj")
    assert read_model(tmp_path / "m.3d").triangle_count > 0  # PLY: bounded by its header
    monkeypatch.setitem(inputs.LIMITS, "image", 10)
    Image.new("L", (4, 4)).save(tmp_path / "t.png")
    from vkengine.rendering.resources import read_image
    with pytest.raises(EngineError, match=r"t\.png: cannot read texture image: [\d,]+ bytes, "
                       "over the limit of 10 bytes for an image file"):
        read_image(tmp_path / "t.png")


# --- 4. every Pillow mode ------------------------------------------------------------------


def _grey(dtype: type, top: float) -> np.ndarray:
    ramp = np.linspace(0.0, 1.0, 16 * 16).reshape(16, 16) ** 2
    return (ramp * top).astype(dtype)


def _image(mode: str) -> tuple[Image.Image, np.ndarray]:
    """An image of ``mode`` and the mean RGBA (0..1) its pixels stand for."""
    rgb = np.stack([_grey(np.uint8, 255), _grey(np.uint8, 255)[::-1],
                    np.full((16, 16), 77, np.uint8)], axis=2)
    # Alpha from 128 up: premultiplied modes (La) lose little.
    alpha = np.tile(np.linspace(128, 255, 16).astype(np.uint8), (16, 1))
    if mode in ("I;16", "I;16B"):
        a = _grey(np.uint16, 65535)
        im = Image.frombytes(mode, (16, 16), a.astype("<u2" if mode == "I;16" else ">u2")
                             .tobytes())
        return im, np.array([a.mean() / 65535] * 3 + [1.0])
    if mode == "I":
        a = _grey(np.int32, 65535)
        return Image.fromarray(a, "I"), np.array([a.mean() / 65535] * 3 + [1.0])
    if mode == "F":
        a = _grey(np.float32, 1.0)
        return Image.fromarray(a, "F"), np.array([a.mean()] * 3 + [1.0])
    if mode == "1":
        a = _grey(np.uint8, 255) > 100
        return Image.fromarray(a), np.array([a.mean()] * 3 + [1.0])
    if mode in ("L", "LA", "La"):
        a = _grey(np.uint8, 255)
        la = Image.fromarray(np.stack([a, alpha], axis=2), "LA")
        im = Image.fromarray(a, "L") if mode == "L" else la.convert(mode)
        mean_alpha = alpha.mean() / 255 if mode != "L" else 1.0
        return im, np.array([a.mean() / 255] * 3 + [mean_alpha])
    if mode == "P":
        im = Image.fromarray(rgb).quantize(64)
        im.info["transparency"] = 0
        pixels = np.asarray(im.convert("RGB"), np.float64) / 255
        alpha_p = np.where(np.asarray(im) == 0, 0.0, 1.0)
        return im, np.array([*pixels.reshape(-1, 3).mean(axis=0), alpha_p.mean()])
    if mode == "CMYK":
        cmyk = np.stack([rgb[..., 0], rgb[..., 1], rgb[..., 2], _grey(np.uint8, 90)], axis=2)
        c = cmyk.astype(np.float64) / 255
        want = (1 - c[..., :3]) * (1 - c[..., 3:])
        return Image.fromarray(cmyk, "CMYK"), np.array([*want.reshape(-1, 3).mean(axis=0), 1])
    if mode in ("RGB", "RGBA", "RGBX"):
        rgba = np.concatenate([rgb, alpha[..., None]], axis=2)
        im = Image.fromarray(rgba, "RGBA").convert(mode)
        mean = rgba.reshape(-1, 4).mean(axis=0) / 255
        if mode != "RGBA":
            mean[3] = 1.0
        return im, mean
    if mode == "YCbCr":
        im = Image.fromarray(rgb).convert("YCbCr")
        y, cb, cr = np.moveaxis(np.asarray(im, np.float64), 2, 0)
        # JFIF's YCbCr -> RGB.
        want = np.stack([y + 1.402 * (cr - 128), y - 0.344136 * (cb - 128)
                         - 0.714136 * (cr - 128), y + 1.772 * (cb - 128)], axis=-1)
        want = np.clip(want, 0, 255) / 255
        return im, np.array([*want.reshape(-1, 3).mean(axis=0), 1.0])
    raise AssertionError(mode)


#: Modes and the format that keeps them in a file.
_MODES = [("1", "png"), ("L", "png"), ("LA", "png"), ("P", "png"), ("RGB", "png"),
          ("RGBA", "png"), ("I;16", "png"), ("I;16B", "tif"), ("I", "tif"), ("I", "pgm"),
          ("F", "tif"), ("CMYK", "tif"), ("YCbCr", "tif")]


_READ_AS = {("I;16", "png"): {"I"}, ("I", "pgm"): {"I;16"}, ("YCbCr", "tif"): {"RGB"}}


@pytest.mark.parametrize(("mode", "ext"), _MODES, ids=[f"{m}-{e}" for m, e in _MODES])
def test_every_image_mode_keeps_its_mean(tmp_path: Path, mode: str, ext: str) -> None:
    from vkengine.rendering.resources import read_image

    im, want = _image(mode)
    path = tmp_path / f"t.{ext}"
    if ext == "pgm":
        im = Image.fromarray(np.asarray(im).astype(np.uint16))   # 16-bit PGM opens as I
    try:
        im.save(path)
    except OSError as exc:   # Pillow 10.0 (the lowest supported) writes no 16-bit PGM
        pytest.skip(f"this Pillow cannot write the {mode} {ext} file: {exc}")
    with Image.open(path) as back:
        try:
            back.load()
        except OSError as exc:   # Pillow 10.0 cannot read back its own YCbCr TIFF
            pytest.skip(f"this Pillow cannot read back the {mode} {ext} file it wrote: {exc}")
        # Pillow 10.0 reads a 16-bit PNG as I and a YCbCr TIFF as RGB: the engine then
        # converts what Pillow gives, and the mean must hold all the same.
        assert back.mode in {mode, *_READ_AS.get((mode, ext), ())}, back.mode
    got = read_image(path).reshape(-1, 4).mean(axis=0) / 255
    np.testing.assert_allclose(got, want, atol=1.5 / 255)


@pytest.mark.parametrize("mode", ["La", "I;16B", "RGBX", "F"])
def test_modes_in_memory_convert_too(mode: str) -> None:
    from vkengine.rendering.resources import to_rgba

    im, want = _image(mode)
    got = np.asarray(to_rgba(im), np.float64).reshape(-1, 4).mean(axis=0) / 255
    np.testing.assert_allclose(got, want, atol=1.5 / 255)


def test_float_and_int_images_outside_their_range_are_stretched_with_a_warning(
        tmp_path: Path) -> None:
    from vkengine.rendering.resources import read_image

    a = np.linspace(-3.0, 5.0, 64, dtype=np.float32).reshape(8, 8)
    Image.fromarray(a, "F").save(tmp_path / "f.tif")
    told: list[str] = []
    px = read_image(tmp_path / "f.tif", warn=told.append)
    assert px[0, 0, 0] == 0 and px[-1, -1, 0] == 255 and px[..., 3].min() == 255
    assert len(told) == 1 and "f.tif" in told[0] and "-3" in told[0], told
    Image.fromarray(np.array([[-70000, 0], [1, 70000]], np.int32), "I").save(tmp_path / "i.tif")
    told.clear()
    px = read_image(tmp_path / "i.tif", warn=told.append)
    assert px[0, 0, 0] == 0 and px[1, 1, 0] == 255 and len(told) == 1, told


# --- 5. the trimesh path's messages --------------------------------------------------------


@pytest.mark.parametrize(("name", "data", "expected"), [
    ("bad.stl", b"solid x\nfacet garbage\n\xff\xfe",
     "bad.stl: cannot read as STL: neither binary STL"),
    ("bin.stl", bytes(80) + (5).to_bytes(4, "little") + bytes(50),
     "bin.stl: cannot read as STL: neither binary STL"),
    ("empty.gltf", b"", "empty.gltf: cannot read as glTF: the file is empty"),
    ("nj.gltf", b"not json", "nj.gltf: cannot read as glTF: not JSON text"),
    ("nj2.gltf", b"{not json", "nj2.gltf: cannot read as glTF: not JSON text"),
])
def test_trimesh_messages_say_what_is_wrong(tmp_path: Path, name: str, data: bytes,
                                            expected: str) -> None:
    (tmp_path / name).write_bytes(data)
    with pytest.raises(ModelError) as err:
        read_model(tmp_path / name)
    text = str(err.value)
    assert expected in text, text
    said = text.split(name, 1)[1]
    for word in ("charset_normalizer", "model.gltf", "FileNotFoundError", "trimesh"):
        assert word not in said, text


def test_latin1_text_models_are_read(tmp_path: Path) -> None:
    (tmp_path / "latin.obj").write_bytes(b"# mod\xe8le de caf\xe9\nv 0 0 0\nv 1 0 0\n"
                                         b"v 0 1 0\nf 1 2 3\n")
    assert read_model(tmp_path / "latin.obj").triangle_count == 1
    (tmp_path / "latin.stl").write_bytes(
        b"solid caf\xe9\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\n"
        b"vertex 0 1 0\nendloop\nendfacet\nendsolid caf\xe9\n")
    assert read_model(tmp_path / "latin.stl").triangle_count == 1


def test_a_uri_outside_the_models_folder_is_named(tmp_path: Path) -> None:
    (tmp_path / "sub").mkdir()
    (tmp_path / "outside.bin").write_bytes(bytes(42))
    (tmp_path / "sub" / "m.gltf").write_text(json.dumps({
        "asset": {"version": "2.0"}, "buffers": [{"byteLength": 42,
                                                  "uri": "../outside.bin"}]}))
    with pytest.raises(ModelError) as err:
        read_model(tmp_path / "sub" / "m.gltf")
    text = str(err.value)
    assert "m.gltf: cannot read its buffer file ../outside.bin: it is outside the model's " \
           "folder" in text, text
    assert "allow_anywhere" not in text and "resolver" not in text
    (tmp_path / "sub" / "missing.gltf").write_text(json.dumps({
        "asset": {"version": "2.0"}, "buffers": [{"byteLength": 42, "uri": "none.bin"}]}))
    with pytest.raises(ModelError, match=r"missing\.gltf: cannot read its buffer file "
                       "none.bin: no such file"):
        read_model(tmp_path / "sub" / "missing.gltf")


# --- 6. UTF-16 and UTF-32 scenes -----------------------------------------------------------


@pytest.mark.parametrize(("codec", "bom", "shown"), [
    ("utf-32-le", True, "UTF-32"), ("utf-32-be", True, "UTF-32"),
    ("utf-32-le", False, "UTF-32"), ("utf-32-be", False, "UTF-32"),
])
def test_utf32_scenes_are_named(tmp_path: Path, codec: str, bom: bool, shown: str) -> None:
    text = SCENE.format(model="m.3d", texture="")
    data = ("\ufeff" if bom else "") + text
    path = tmp_path / "wide.xml"
    path.write_bytes(data.encode(codec))
    with pytest.raises(SceneError) as err:
        load_scene(path, check_files=False)
    msg = str(err.value)
    assert f"wide.xml:1: the scene is {shown} text; save it as UTF-8" in msg, msg
    assert "Latin-1" not in msg


@pytest.mark.parametrize("codec", ["utf-16", "utf-16-le", "utf-16-be"])
def test_utf16_with_or_without_a_bom_is_read(tmp_path: Path, codec: str) -> None:
    path = tmp_path / "u16.xml"
    path.write_bytes(SCENE.format(model="m.3d", texture="").encode(codec))
    assert len(load_scene(path, check_files=False).model_files) == 1


def test_a_broken_utf16_scene_is_not_called_wide(tmp_path: Path) -> None:
    path = tmp_path / "u16.xml"
    path.write_bytes("<world><group></world>".encode("utf-16-le"))
    with pytest.raises(SceneError, match="mismatched tag"):
        load_scene(path, check_files=False)


# --- 7. vkengine models keeps ascii models ascii ------------------------------------------


def test_models_keeps_an_ascii_model_ascii(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                           capsys: pytest.CaptureFixture[str]) -> None:
    from generator.cli import main as generator_main
    from vkengine.commands.models import main as models_main

    monkeypatch.chdir(tmp_path)
    model = tmp_path / "sphere_1_8_6.3d"
    assert generator_main(["sphere", "1", "8", "6", "sphere_1_8_6.3d", "--ascii"]) == 0
    before = model.read_bytes()
    assert b"format ascii" in before
    plain = SCENE.format(model="sphere_1_8_6.3d", texture="")
    scene = tmp_path / "scene.xml"
    # The command from the file name, and from a comment (XML comments cannot hold "--").
    for comment in ("", "generator sphere 1 8 6 sphere_1_8_6.3d"):
        text = plain if not comment else plain.replace(
            '<model file="sphere_1_8_6.3d"></model>',
            f'<model file="sphere_1_8_6.3d"/> <!-- {comment} -->')
        scene.write_text(text)
        capsys.readouterr()
        assert models_main([str(scene)]) == 0
        out = capsys.readouterr().out
        assert "stale" not in out and "running" not in out, (comment, out)
        assert model.read_bytes() == before
    # A stale ascii model (other parameters) is remade, and stays ascii.
    assert generator_main(["sphere", "1", "5", "5", "other.3d", "--ascii"]) == 0
    os.replace("other.3d", model)
    scene.write_text(plain)
    capsys.readouterr()
    assert models_main([str(scene)]) == 0
    out = capsys.readouterr().out
    assert "stale" in out and "--ascii" in out, out
    assert model.read_bytes() == before
