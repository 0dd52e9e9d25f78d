"""Other groups' own .3d formats (issue 30 §1): each layout the survey found, written here
from this project's own sphere and box (helpers/course_formats.py), reads as the same
model (same triangles, bounds, normals and texture coordinates where the file has them);
a few render the same picture; mixed winding is drawn from both sides; what fits no
format, or two, is refused in one line; ``generator info`` names the format read."""

from __future__ import annotations

import struct
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from conftest import ARTIFACTS
from helpers.course_formats import WRITERS, corners, write
from PIL import Image

import generator as g
from generator import ModelError, identify_model, read_model

pytestmark = pytest.mark.vulkan

SHAPES = {"sphere": g.sphere(1.0, 12, 8), "box": g.box(2.0, 2)}


def _error(path: Path) -> str:
    with pytest.raises(ModelError) as info:
        read_model(path)
    text = str(info.value)
    assert text.startswith(f"{path}:") and "\n" not in text  # "path:line: ..." too
    return text


@pytest.mark.parametrize("shape", sorted(SHAPES))
@pytest.mark.parametrize("fmt", sorted(WRITERS))
def test_each_format_reads_as_the_projects_own_model(tmp_path: Path, fmt: str,
                                                     shape: str) -> None:
    own = SHAPES[shape]
    has = WRITERS[fmt][1]
    mesh, read_as = identify_model(write(tmp_path / f"{shape}.3d", fmt, own))
    assert mesh.triangle_count == own.triangle_count, read_as
    np.testing.assert_allclose(mesh.positions.min(axis=0), own.positions.min(axis=0), atol=2e-6)
    np.testing.assert_allclose(mesh.positions.max(axis=0), own.positions.max(axis=0), atol=2e-6)
    got, want = corners(mesh), corners(own)
    np.testing.assert_allclose(got[:, :3], want[:, :3], atol=2e-6)  # same triangles, in order
    assert mesh.has_uvs == ("t" in has)
    if "t" in has:
        np.testing.assert_allclose(got[:, 6:8], want[:, 6:8], atol=2e-6)
    dots = np.einsum("ij,ij->i", got[:, 3:6], want[:, 3:6])
    if "n" in has:
        assert dots.min() > 0.9999, "the file's normals are used"
        assert "normals computed" not in read_as
    else:
        # Computed: smooth on the sphere, flat faces on the box, as the generator's own.
        assert dots.min() > 0.99 and "normals computed" in read_as
    assert "both sides" not in read_as


def test_generator_info_says_which_format_it_read(tmp_path: Path) -> None:
    for fmt, words in (("groups_semicolons", "one vertex a line (x y z nx ny nz u v)"),
                       ("indexed_header", "0-based indices"), ("xml_points", "XML"),
                       ("binary_f64_8", "float64 records"),
                       ("i_lines_8", "0-based indices on 'i' lines")):
        path = write(tmp_path / f"{fmt}.3d", fmt, SHAPES["sphere"])
        done = subprocess.run([sys.executable, "-m", "generator", "info", str(path)],
                              capture_output=True, text=True, timeout=60)
        assert done.returncode == 0, done.stderr
        line = next(ln for ln in done.stdout.splitlines() if "read as:" in ln)
        assert words in line, line
        assert f"triangles: {SHAPES['sphere'].triangle_count}" in done.stdout
    own = tmp_path / "own.3d"
    g.write_model(own, SHAPES["box"])
    done = subprocess.run([sys.executable, "-m", "generator", "info", str(own)],
                          capture_output=True, text=True, timeout=60)
    assert "read as:   PLY 1.0" in done.stdout


def test_short_texture_section_of_float_sections_is_dropped(tmp_path: Path) -> None:
    # One group's binary spheres hold texture coordinates for only some of the vertices:
    # the positions and normals read, the coordinates are dropped with a note.
    own = SHAPES["sphere"]
    data = WRITERS["binary_float_sections"][0](own)
    (tmp_path / "s.3d").write_bytes(data[:len(data) - 8 * 12])
    mesh, read_as = identify_model(tmp_path / "s.3d")
    assert mesh.triangle_count == own.triangle_count and not mesh.has_uvs
    assert "texture coordinates for" in read_as and "dropped" in read_as, read_as
    # Beyond the full sections, or short of the normals: not this layout, refused.
    for cut in (data + bytes(8), data[:4 + 4 * 3 * 3 * own.triangle_count * 2 - 4]):
        (tmp_path / "s.3d").write_bytes(cut)
        assert "binary" in _error(tmp_path / "s.3d")


# --- winding -----------------------------------------------------------------------------


def _mixed(path: Path, mesh: g.Mesh, every: int) -> Path:
    c = corners(mesh)[:, :3].reshape(-1, 3, 3)
    c[::every] = c[::every, ::-1]  # every n-th triangle the other way round
    rows = c.reshape(-1, 3)
    path.write_text(f"{len(rows)}\n" + "".join(" ".join(f"{v:.6f}" for v in r) + "\n"
                                                for r in rows))
    return path


def test_mixed_winding_is_drawn_from_both_sides(tmp_path: Path) -> None:
    own = SHAPES["sphere"]
    mesh, read_as = identify_model(_mixed(tmp_path / "m.3d", own, 4))
    assert "mixed winding" in read_as and "both sides" in read_as
    assert mesh.triangle_count == 2 * own.triangle_count
    # Each triangle and its reverse: the second half is the first with corners reversed.
    half = own.triangle_count
    np.testing.assert_array_equal(mesh.indices[half:], mesh.indices[:half, ::-1])
    # The computed normals still point outwards, the reversed triangles' too.
    assert (np.einsum("ij,ij->i", mesh.normals, mesh.positions) > 0.9).all()
    # All the other way round (a group that wrote clockwise): both sides too.
    mesh, read_as = identify_model(_mixed(tmp_path / "cw.3d", own, 1))
    assert "clockwise" in read_as and mesh.triangle_count == 2 * own.triangle_count


def test_normals_in_the_file_tell_the_winding(tmp_path: Path) -> None:
    own = SHAPES["box"]
    c = corners(own).reshape(-1, 3, 8)
    c[::3] = c[::3, ::-1]
    rows = c.reshape(-1, 8)
    (tmp_path / "b.3d").write_text(f"{len(rows)}\n" + "".join(
        ",".join(f"{v:.6f}" for v in r) + "\n" for r in rows))
    mesh, read_as = identify_model(tmp_path / "b.3d")
    assert "by their normals" in read_as and mesh.triangle_count == 2 * own.triangle_count


# --- pictures ----------------------------------------------------------------------------


def _render(folder: Path, model: str) -> np.ndarray:
    import vkengine

    scene = folder / f"{model}.xml"
    scene.write_text(
        '<world><window width="160" height="120"/><camera><position x="0" y="1.4" z="2.6"/>'
        '<lookAt x="0" y="0" z="0"/><up x="0" y="1" z="0"/><projection fov="60" '
        'near="0.5" far="50"/></camera><lights><light type="point" posx="2" posy="3" '
        'posz="2"/></lights><group><transform><rotate angle="30" x="1" y="0" z="0"/>'
        f'</transform><models><model file="{model}"/></models></group></world>')
    return vkengine.render(scene).astype(int)


@pytest.mark.parametrize("shape, fmt", [("sphere", "count_xyz"), ("box", "count_8_commas"),
                                        ("sphere", "binary_f32_3"), ("sphere", "mixed")])
def test_same_picture_as_the_projects_own_model(tmp_path: Path, shape: str, fmt: str) -> None:
    own = SHAPES[shape]
    g.write_model(tmp_path / "own.3d", own)
    if fmt == "mixed":
        _mixed(tmp_path / "theirs.3d", own, 3)
    else:
        write(tmp_path / "theirs.3d", fmt, own)
    a, b = _render(tmp_path, "own.3d"), _render(tmp_path, "theirs.3d")
    ARTIFACTS.mkdir(parents=True, exist_ok=True)
    Image.fromarray(np.concatenate([a, b], axis=1).astype(np.uint8)).save(
        ARTIFACTS / f"course_{shape}_{fmt}.png")
    lit = a[..., :3].max(axis=2) > 30
    assert lit.mean() > 0.1  # the model fills much of the view
    # Same silhouette (every pixel lit in one is lit in the other), same shading within a
    # few levels (computed normals are the generator's to within a degree or so).
    assert ((b[..., :3].max(axis=2) > 30) == lit).mean() > 0.998
    diff = np.abs(a - b)[..., :3].max(axis=2)
    assert np.percentile(diff, 99) <= 12 and diff.mean() < 1.5, (diff.mean(), diff.max())


# --- refusals ----------------------------------------------------------------------------


@pytest.mark.parametrize("data, expected", [
    (b"8\n0 0 0\n0 0 1\n", "the count line says 8, the file has 2 vertices"),
    (b"0 0 0\n1 0 0\n0 1 0\n1 1 0\n", "4 vertices, not a multiple of 3"),
    (b"4\n0 0 0\n1 0 0\n0 1 0\n1 1 0\n3\n1 2 3\n", "0- or 1-based alike (ambiguous)"),
    (b"3\n0 0 0\n1 0 x\n0 1 0\n", ": line 3: 'x' is not a number"),
    # 'i' index lines that read as 0- or 1-based alike; a stray line among them.
    (b"0 0 0\n1 0 0\n0 1 0\n1 1 0\ni1\ni2\ni3\n", "0- or 1-based alike (ambiguous)"),
    (b"0 0 0\n1 0 0\n0 1 0\ni0\ni1\n0 0 1\ni2\n", "line 6: not an 'i' line of indices"),
    # A count and one line of numbers that is not 3, 5, 6 or 8 a vertex of that count.
    (b"4\n0 0 0 1 0 0 0 1 0\n", "9 numbers on the line for a count of 4"),
    # A line each for position, normal, texture coordinates, one normal line missing.
    (b"0 0 0\n0 0 1\n0 0\n1 0 0\n1 0\n0 1 0\n0 0 1\n0 1\n",
     "lines that do not repeat 3, 3 and 2"),
    # Sections: an empty one (count 0) is absent, but the others must still agree.
    (b"3\n0 0 0\n1 0 0\n0 1 0\n2\n0 0 1\n0 0 1\n0\n", "sections of different lengths"),
    (b"v 0 0 0\nv 1 0 0\nv 0 1 0\nn 0 0 1\n", "1 normal lines for 3 positions"),
    (b'<model size="6"><point x="0" y="0" z="0"/><point x="1" y="0" z="0"/>'
     b'<point x="0" y="1" z="0"/></model>', '<model size="6"> but 3 <point> elements'),
    (b'<!DOCTYPE m [<!ENTITY a "1">]><model><point x="&a;" y="0" z="0"/></model>',
     "document type or entities"),
    (b"<model><point x='1'", "malformed XML"),
    (b"not a model\n", "not this project's model format"),
    (b"", "not this project's model format"),
    (struct.pack("<i", 5) + bytes(7),
     "bad magic, expected 'ply'), nor one of the other groups' formats read here: binary, 11 "),
    # Read as 6 float32 (a unit normal) or 3 float64 (0, 0, 2**-7): both sensible.
    (struct.pack("<i", 1) + np.array([0, 0, 0, 0, 0, 1], "<f4").tobytes(), "binary: ambiguous"),
])
def test_what_fits_no_format_is_refused_in_one_line(tmp_path: Path, data: bytes,
                                                     expected: str) -> None:
    path = tmp_path / "sphere_1_10_10.3d"
    path.write_bytes(data)
    text = _error(path)
    assert expected in text, text
    assert text.endswith(f"make it with: generator sphere 1 10 10 {path}")


def test_refusal_names_each_layout_tried(tmp_path: Path) -> None:
    path = tmp_path / "m.3d"
    path.write_text("3\n0 0 0\n1 0 0 5\n0 1\n")
    text = _error(path)
    for tried in ("one vertex (or triangle) a line", "sections", "vertices, then triangles"):
        assert tried in text, text


def test_nan_written_by_windows_printf(tmp_path: Path) -> None:
    c = corners(SHAPES["sphere"])
    rows = [" ".join([*(f"{v:.6f}" for v in r[:3]), "-nan(ind)", "-1.#IND00", "0",
                      *(f"{v:.6f}" for v in r[6:])]) for r in c]
    (tmp_path / "n.3d").write_text(f"{len(rows)}\n" + "\n".join(rows) + "\n")
    mesh, read_as = identify_model(tmp_path / "n.3d")
    assert "not numbers: all computed" in read_as and np.isfinite(mesh.normals).all()
    rows[4] = "nan(ind) 0 0 0 0 1 0 0"
    (tmp_path / "n.3d").write_text(f"{len(rows)}\n" + "\n".join(rows) + "\n")
    assert "vertex 4 has a non-finite position" in _error(tmp_path / "n.3d")


def test_text_models_are_bounded(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    from generator import inputs

    monkeypatch.setitem(inputs.LIMITS, "text model", 100)
    write(tmp_path / "big.3d", "count_xyz", SHAPES["box"])
    assert "over the limit of 100 bytes for a text model file" in _error(tmp_path / "big.3d")


def test_texture_on_a_course_model_without_coordinates_warns(tmp_path: Path) -> None:
    write(tmp_path / "s.3d", "count_xyz", SHAPES["sphere"])
    Image.fromarray(np.full((4, 4, 3), 200, np.uint8)).save(tmp_path / "tex.png")
    (tmp_path / "w.xml").write_text(
        '<world><window width="64" height="48"/><camera><position x="0" y="0" z="4"/>'
        '<lookAt x="0" y="0" z="0"/><up x="0" y="1" z="0"/></camera><lights><light '
        'type="point" posx="2" posy="3" posz="2"/></lights><group><models><model '
        'file="s.3d"><texture file="tex.png"/></model></models></group></world>\n')
    done = subprocess.run([sys.executable, "-m", "vkengine", str(tmp_path / "w.xml"),
                           "--output", str(tmp_path / "o.png")],
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert f"{tmp_path / 's.3d'}: the model has no texture coordinates" in done.stderr


def test_damaged_files_of_each_format_only_raise_model_error(tmp_path: Path) -> None:
    # Bytes changed, lines dropped or doubled, files cut short: a Mesh that is valid or
    # one line of ModelError, never another exception or a warning (warnings are errors).
    import random
    import warnings

    rng = random.Random(3030)
    seeds = [WRITERS[fmt][0](g.sphere(1.0, 6, 4)) for fmt in sorted(WRITERS)]
    path = tmp_path / "fuzz.3d"
    outcomes = {"ok": 0, "error": 0}
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        for _ in range(300):
            data = bytearray(rng.choice(seeds))
            how = rng.randrange(4)
            if how == 0:
                for _ in range(rng.randint(1, 4)):
                    data[rng.randrange(len(data))] = rng.choice(b"0123456789-.,; \nxe#<")
            elif how == 1:
                data = data[:rng.randrange(len(data))]
            else:
                lines = bytes(data).split(b"\n")
                k = rng.randrange(len(lines))
                lines[k:k + 1] = [] if how == 2 else [lines[k], lines[k]]
                data = bytearray(b"\n".join(lines))
            path.write_bytes(bytes(data))
            try:
                mesh = read_model(path)
            except ModelError as exc:
                assert "\n" not in str(exc) and str(exc).startswith(f"{path}: "), str(exc)
                outcomes["error"] += 1
            else:
                assert np.isfinite(mesh.interleaved()).all()
                assert int(mesh.indices.max()) < mesh.vertex_count
                outcomes["ok"] += 1
    assert outcomes["error"] > 30 and outcomes["ok"] > 30, outcomes


def test_corners_of_slivers_get_the_normal_of_their_position(tmp_path: Path) -> None:
    # Groups' spheres repeat the pole in a triangle of no area: its corners still get a
    # unit normal (that of the faces around them), not a zero one.
    c = corners(SHAPES["sphere"])[:, :3]
    pole = c[np.argmax(c[:, 1])]
    rows = np.concatenate([c, [pole, pole, c[1]]])
    (tmp_path / "s.3d").write_text(f"{len(rows)}\n" + "".join(
        " ".join(f"{v:.6f}" for v in r) + "\n" for r in rows))
    mesh = read_model(tmp_path / "s.3d")
    length = np.linalg.norm(mesh.normals, axis=1)
    assert np.allclose(length, 1.0, atol=1e-5), length.min()
