"""Models in other formats (OBJ, STL, OFF, glTF, other tools' PLY) through read_model, the
computed normals, the error for a .3d file that is not PLY, and the same picture from the
same geometry as .obj and as .3d."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import trimesh
from conftest import ARTIFACTS
from PIL import Image

import generator as g
from generator import ModelError, infer_command, read_model, vertex_normals

pytestmark = pytest.mark.vulkan


def _error(path: Path) -> str:
    with pytest.raises(ModelError) as info:
        read_model(path)
    text = str(info.value)
    assert text.startswith(f"{path}: ") and "\n" not in text
    return text


# --- computed normals ----------------------------------------------------------------------


def test_vertex_normals_are_area_weighted() -> None:
    # Vertex 0 is shared by a big triangle in the z = 0 plane (normal +Z, area 50) and a
    # small one in the x = 0 plane (normal +X, area 0.5): area weighting leans to +Z by 100:1.
    pos = np.array([[0, 0, 0], [10, 0, 0], [0, 10, 0], [0, 1, 0], [0, 0, 1]], np.float32)
    idx = np.array([[0, 1, 2], [0, 3, 4]])
    n = vertex_normals(pos, idx)
    expected = np.array([1.0, 0.0, 100.0]) / np.hypot(1.0, 100.0)
    np.testing.assert_allclose(n[0], expected, rtol=1e-6)
    np.testing.assert_allclose(n[1], [0, 0, 1])
    np.testing.assert_allclose(n[3], [1, 0, 0])
    assert n.dtype == np.float32 and n.shape == (5, 3)


def test_vertex_normals_of_a_fine_sphere_point_outwards() -> None:
    s = g.sphere(1.0, 64, 32)
    n = vertex_normals(s.positions, s.indices)
    # Pole and seam vertices aside, the area-weighted normal of a fine sphere is radial.
    dots = np.sum(n * s.positions, axis=1)
    assert np.median(dots) > 0.999 and dots.min() > 0.9


def test_unused_vertex_gets_zero_normal_and_no_warning() -> None:
    pos = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [5, 5, 5]], np.float32)
    n = vertex_normals(pos, np.array([[0, 1, 2], [0, 0, 0]]))
    assert (n[3] == 0).all() and np.isfinite(n).all()


# --- foreign formats -------------------------------------------------------------------------


def _scene_mesh() -> g.Mesh:
    return g.sphere(1.0, 12, 7)


def test_obj_written_by_the_generator_reads_back_exactly(tmp_path: Path) -> None:
    mesh = _scene_mesh()
    g.write_model(tmp_path / "s.obj", mesh)
    back = read_model(tmp_path / "s.obj")
    np.testing.assert_array_equal(back.indices, mesh.indices)
    np.testing.assert_allclose(back.positions, mesh.positions, atol=1e-7)
    np.testing.assert_allclose(back.normals, mesh.normals, atol=1e-7)
    np.testing.assert_allclose(back.uvs, mesh.uvs, atol=1e-7)
    assert back.has_uvs


def test_obj_without_normals_or_uvs_and_with_quads(tmp_path: Path) -> None:
    path = tmp_path / "quad.obj"
    path.write_text("v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\n")
    mesh = read_model(path)
    assert mesh.triangle_count == 2 and mesh.vertex_count == 4
    np.testing.assert_allclose(mesh.normals, np.tile([0, 0, 1], (4, 1)))
    assert not mesh.has_uvs and (mesh.uvs == 0).all()


@pytest.mark.parametrize("ext", [".stl", ".off"])
def test_stl_and_off_get_smooth_normals(tmp_path: Path, ext: str) -> None:
    s = g.sphere(1.0, 24, 12)
    path = tmp_path / f"s{ext}"
    trimesh.Trimesh(s.positions, s.indices, process=False).export(path)
    mesh = read_model(path)
    assert mesh.triangle_count == s.triangle_count
    # STL stores every corner apart: merged again, so normals are smooth (radial), not flat.
    assert mesh.vertex_count < s.vertex_count
    dots = np.sum(mesh.normals * mesh.positions, axis=1)
    assert dots.min() > 0.95
    assert not mesh.has_uvs


def test_glb_with_several_meshes_applies_node_transforms(tmp_path: Path) -> None:
    cube = g.box(1.0, 1)
    tm = trimesh.Trimesh(cube.positions, cube.indices, vertex_normals=cube.normals,
                         process=False)
    scene = trimesh.Scene()
    scene.add_geometry(tm, node_name="moved", transform=trimesh.transformations.
                       translation_matrix([5.0, 0.0, 0.0]))
    mirror = np.diag([-1.0, 2.0, 1.0, 1.0])  # a mirror: the winding must flip with it
    scene.add_geometry(tm, node_name="mirrored", transform=mirror)
    path = tmp_path / "two.glb"
    scene.export(path)
    mesh = read_model(path)
    assert mesh.triangle_count == 2 * cube.triangle_count
    lo, hi = mesh.positions.min(axis=0), mesh.positions.max(axis=0)
    np.testing.assert_allclose(lo, [-0.5, -1.0, -0.5], atol=1e-6)
    np.testing.assert_allclose(hi, [5.5, 1.0, 0.5], atol=1e-6)
    # Both copies stay outward facing: each triangle's winding normal points away from
    # its copy's centre, and so does the vertex normal.
    p = mesh.positions.astype(np.float64)
    tri = p[mesh.indices]
    wind = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    centre = np.where(tri.mean(axis=1)[:, :1] > 2.5, [5.0, 0, 0], [0.0, 0, 0])
    assert (np.sum(wind * (tri.mean(axis=1) - centre), axis=1) > 0).all()
    vcentre = np.where(p[:, :1] > 2.5, [5.0, 0, 0], [0.0, 0, 0])
    assert (np.sum(mesh.normals * (p - vcentre), axis=1) > 0).all()


def test_glb_node_scaled_to_nothing_is_skipped(tmp_path: Path) -> None:
    cube = g.box(1.0, 1)
    tm = trimesh.Trimesh(cube.positions, cube.indices, process=False)
    scene = trimesh.Scene()
    scene.add_geometry(tm, node_name="shown")
    scene.add_geometry(tm, node_name="hidden", transform=np.diag([0.0, 0.0, 0.0, 1.0]))
    scene.export(tmp_path / "h.glb")
    assert read_model(tmp_path / "h.glb").triangle_count == cube.triangle_count


def test_gltf_with_external_buffer(tmp_path: Path) -> None:
    s = g.sphere(1.0, 8, 4)
    tm = trimesh.Trimesh(s.positions, s.indices, process=False)
    files = trimesh.Scene(tm).export(file_type="gltf")
    for name, data in files.items():
        (tmp_path / name).write_bytes(data)
    mesh = read_model(tmp_path / "model.gltf")
    assert mesh.triangle_count == s.triangle_count
    np.testing.assert_allclose(np.sort(mesh.positions[:, 1]).max(), 1.0, atol=1e-6)


def _foreign_ply(tmp_path: Path, binary: bool) -> Path:
    """Blender/MeshLab-like PLY: odd property order, extra properties, doubles, a quad
    and a pentagon, a face property and an extra element."""
    verts = [(0, 0.1, 0, 0, 0.0, 0.0), (0, 0.2, 1, 0, 1.0, 0.0), (0, 0.3, 1, 1, 1.0, 1.0),
             (0, 0.4, 0, 1, 0.0, 1.0), (0, 0.5, 2, 0, 0.5, 0.0), (0, 0.6, 2, 1, 0.5, 1.0)]
    faces = [(7, [0, 1, 2, 3]), (9, [1, 4, 5, 2])]
    head = ["ply", "format " + ("binary_little_endian" if binary else "ascii") + " 1.0",
            "comment made by another tool", "element vertex 6", "property double z",
            "property float quality", "property double x", "property double y",
            "property float s", "property float t", "element face 2", "property uchar flags",
            "property list uchar int vertex_indices", "element material 1",
            "property uchar red", "end_header"]
    path = tmp_path / ("b.ply" if binary else "a.ply")
    if binary:
        vt = np.dtype([("z", "<f8"), ("q", "<f4"), ("x", "<f8"), ("y", "<f8"), ("s", "<f4"),
                       ("t", "<f4")])
        body = np.array(verts, dtype=vt).tobytes()
        for flag, idx in faces:
            body += bytes([flag, len(idx)]) + np.array(idx, "<i4").tobytes()
        body += bytes([200])
    else:
        lines = [" ".join(str(v) for v in row) for row in verts]
        lines += [f"{flag} {len(idx)} " + " ".join(map(str, idx)) for flag, idx in faces]
        body = ("\n".join([*lines, "200"]) + "\n").encode()
    path.write_bytes(("\n".join(head) + "\n").encode() + body)
    return path


@pytest.mark.parametrize("binary", [False, True], ids=["ascii", "binary"])
def test_foreign_ply_polygons_are_triangulated(tmp_path: Path, binary: bool) -> None:
    mesh = read_model(_foreign_ply(tmp_path, binary))
    assert mesh.vertex_count == 6 and mesh.triangle_count == 4
    np.testing.assert_allclose(mesh.positions[4], [2, 0, 0])
    np.testing.assert_allclose(mesh.uvs[2], [1, 1])
    assert mesh.has_uvs
    # Every triangle is wound like the polygons (+Z); computed normals agree.
    tri = mesh.positions[mesh.indices].astype(np.float64)
    wind = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    assert (wind[:, 2] > 0).all()
    np.testing.assert_allclose(mesh.normals, np.tile([0, 0, 1], (6, 1)), atol=1e-6)
    # Both triangulated polygons cover their full area: 1 + 1.
    assert np.isclose(0.5 * np.linalg.norm(wind, axis=1).sum(), 2.0)


@pytest.mark.parametrize("binary", [False, True], ids=["ascii", "binary"])
def test_foreign_ply_mixed_polygons(tmp_path: Path, binary: bool) -> None:
    # A triangle and a pentagon in one face element (what Blender writes for n-gons):
    # trimesh's binary reader takes lists of one length only; ours walks the counts.
    head = ("ply\nformat " + ("binary_little_endian" if binary else "ascii") + " 1.0\n"
            "element vertex 6\nproperty float x\nproperty float y\nproperty float z\n"
            "element face 2\nproperty list uchar int vertex_indices\nproperty uchar flags\n"
            "end_header\n")
    pts = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [2, 0, 0], [2, 1, 0]], "<f4")
    faces = [[0, 1, 2], [1, 4, 5, 2, 3]]
    if binary:
        body = pts.tobytes() + b"".join(bytes([len(f)]) + np.array(f, "<i4").tobytes()
                                        + b"\x07" for f in faces)
    else:
        body = "".join(f"{x} {y} {z}\n" for x, y, z in pts.tolist()).encode()
        body += "".join(f"{len(f)} {' '.join(map(str, f))} 7\n" for f in faces).encode()
    path = tmp_path / "mixed.ply"
    path.write_bytes(head.encode() + body)
    mesh = read_model(path)
    assert mesh.triangle_count == 1 + 3
    tri = mesh.positions[mesh.indices].astype(np.float64)
    wind = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    assert (wind[:, 2] > 0).all()
    assert np.isclose(0.5 * np.linalg.norm(wind, axis=1).sum(), 0.5 + 1.5)
    if binary:
        np.testing.assert_array_equal(mesh.indices, [[0, 1, 2], [1, 4, 5], [1, 5, 2],
                                                     [1, 2, 3]])
        path.write_bytes(head.encode() + body[:-4])
        assert "truncated" in _error(path)


def test_own_layout_with_a_quad_is_still_an_error(tmp_path: Path) -> None:
    # The generator's own layout only ever holds triangles: another count is corruption.
    path = tmp_path / "p.3d"
    g.write_ply(path, g.plane(1.0, 1), ascii=True)
    head, body = path.read_text().split("end_header\n")
    lines = body.splitlines()
    path.write_text(head + "end_header\n" + "\n".join([*lines[:4], "4 0 1 2 3", *lines[5:]])
                    + "\n")
    assert "face 0 has 4 vertices" in _error(path)


@pytest.mark.parametrize("name, data, expected", [
    ("x.obj", b"v 0 0 0\nv 1 0 0\nf 1 2 7\n", "x.obj: "),
    ("e.obj", b"", "holds no triangles"),
    ("p.obj", b"v 0 0 0\nv 1 0 0\nv 0 1 0\n", "holds no triangles"),
    ("n.obj", b"v 0 0 nan\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", "non-finite position"),
    ("big.obj", b"v 0 0 1e300\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", "beyond float32"),
    ("r.stl", bytes(range(256)) * 3, "r.stl: cannot read as STL"),
    ("g.glb", b"glTF" + bytes(60), "g.glb: cannot read as glTF"),
    ("j.gltf", b"{not json", "j.gltf: cannot read as glTF"),
    ("o.off", b"OFF\n3 1 0\n0 0 0\n1 0 0\n", "o.off: "),
    # Any other extension is read by its content (PLY or another group's format).
    ("m.xyz3", b"whatever", "m.xyz3: not this project's model format (PLY 1.0; bad magic"),
])
def test_foreign_errors_are_one_line(tmp_path: Path, name: str, data: bytes,
                                     expected: str) -> None:
    path = tmp_path / name
    path.write_bytes(data)
    assert expected in _error(path)


def test_missing_foreign_file(tmp_path: Path) -> None:
    assert "no such file" in _error(tmp_path / "none.glb")
    (tmp_path / "d.obj").mkdir()
    assert "not a regular file" in _error(tmp_path / "d.obj")


def test_foreign_errors_print_nothing(tmp_path: Path) -> None:
    # trimesh logs, numpy warns: none of it may reach the user; warnings are errors here.
    (tmp_path / "r.stl").write_bytes(bytes(range(256)) * 3)
    (tmp_path / "big.obj").write_bytes(b"v 0 0 1e300\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    (tmp_path / "m.obj").write_bytes(b"mtllib none.mtl\nusemtl x\nv 0 0 0\nv 1 0 0\n"
                                     b"v 0 1 0\nvt 0 0\nf 1/1 2/1 3/1\n")
    code = ("import sys, generator\n"
            "for p in sys.argv[1:]:\n"
            "    try: generator.read_model(p)\n"
            "    except generator.ModelError as e: print(e)\n")
    done = subprocess.run([sys.executable, "-W", "error", "-c", code,
                           *(str(tmp_path / n) for n in ("r.stl", "big.obj", "m.obj"))],
                          capture_output=True, text=True, timeout=60)
    assert done.returncode == 0, done.stderr
    assert done.stderr == ""
    assert len(done.stdout.splitlines()) == 2  # m.obj (missing material) reads fine


def test_generator_info_reads_foreign_formats(tmp_path: Path) -> None:
    path = tmp_path / "q.obj"
    path.write_text("v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\n")
    done = subprocess.run([sys.executable, "-m", "generator", "info", str(path)],
                          capture_output=True, text=True, timeout=60)
    assert done.returncode == 0, done.stderr
    assert "vertices:  4" in done.stdout and "triangles: 2" in done.stdout
    assert "(none in the file: zero)" in done.stdout
    # Another group's format whose count does not match its lines (issue 30: one that
    # matches is read, tests/generator/test_course_formats.py): refused in one line naming
    # the command.
    (tmp_path / "sphere_1_10_10.3d").write_text("4\n0 0 0\n1 0 0\n0 1 0\n")
    done = subprocess.run([sys.executable, "-m", "generator", "info",
                           str(tmp_path / "sphere_1_10_10.3d")],
                          capture_output=True, text=True, timeout=60)
    assert done.returncode == 1 and len(done.stderr.splitlines()) == 1
    assert "generator sphere 1 10 10" in done.stderr


# --- a .3d file that is not PLY, and the command its name encodes ------------------------------


@pytest.mark.parametrize("name, command", [
    ("sphere_1_10_10.3d", "generator sphere 1 10 10 {d}/sphere_1_10_10.3d"),
    ("cone_1_2_4_3.3d", "generator cone 1 2 4 3 {d}/cone_1_2_4_3.3d"),
    ("box_2_3.3d", "generator box 2 3 {d}/box_2_3.3d"),
    ("plane_2_3.3d", "generator plane 2 3 {d}/plane_2_3.3d"),
    ("Sphere-0.5-8-4.3d", "generator sphere 0.5 8 4 {d}/Sphere-0.5-8-4.3d"),
    ("torus_3_1_12_7.3d", "generator torus 3 1 12 7 {d}/torus_3_1_12_7.3d"),
])
def test_other_groups_text_format_names_the_command(tmp_path: Path, name: str,
                                                    command: str) -> None:
    path = tmp_path / name
    # Another group's format (a count, then x y z lines) but two vertices short of its count:
    # since issue 30 a file that fits is read (tests/generator/test_course_formats.py), this
    # one is refused.
    path.write_text("5\n0 0 0\n1,0,0\n0 1 0\n")
    text = _error(path)
    assert "not this project's model format" in text
    assert "the count line says 5, the file has 3 vertices" in text
    assert text.endswith("make it with: " + command.format(d=tmp_path))


def test_bezier_name_with_and_without_a_patch_file(tmp_path: Path) -> None:
    path = tmp_path / "bezier_10.3d"
    path.write_text("1600\n0 0 0\n")
    text = _error(path)
    assert f"generator patch PATCHFILE 10 {path}" in text and "none is in" in text
    (tmp_path / "teapot.patch").write_text("1\n")
    assert _error(path).endswith(f"make it with: generator patch {tmp_path}/teapot.patch 10 "
                                 f"{path}")
    (tmp_path / "other.patch").write_text("1\n")
    text = _error(path)
    assert "PATCHFILE" in text and "one of other.patch, teapot.patch" in text
    # teapot_10 prefers teapot.patch among several.
    inferred = infer_command(tmp_path / "teapot_10.3d")
    assert inferred.argv == ["patch", f"{tmp_path}/teapot.patch", "10",
                             f"{tmp_path}/teapot_10.3d"]


@pytest.mark.parametrize("name", ["sphere_1_10.3d", "sphere_x_10_10.3d", "sphere_1_2_10.3d",
                                  "box_0_3.3d", "mymodel.3d", "cone_1_2_4_3.glb"])
def test_names_that_say_nothing(tmp_path: Path, name: str) -> None:
    assert infer_command(tmp_path / name).argv is None
    if name.endswith(".3d"):
        (tmp_path / name).write_text("garbage\n")
        assert "make it with the generator" in _error(tmp_path / name)


# --- the same geometry as .obj and as .3d renders the same picture ----------------------------


def _render(folder: Path, model: str, texture: bool) -> np.ndarray:
    import vkengine

    tex = '<texture file="tex.png"/>' if texture else ""
    scene = folder / f"{model}.xml"
    scene.write_text(
        '<world><window width="160" height="120"/><camera><position x="0" y="1.4" z="2.2"/>'
        '<lookAt x="0" y="0" z="0"/><up x="0" y="1" z="0"/><projection fov="60" '
        'near="0.5" far="50"/></camera><lights><light type="point" posx="2" posy="3" '
        'posz="2"/></lights><group><transform><rotate angle="30" x="1" y="0" z="0"/>'
        f'</transform><models><model file="{model}">{tex}</model></models></group></world>')
    return vkengine.render(scene)


def _checker(path: Path) -> None:
    tex = np.zeros((8, 8, 3), np.uint8)
    tex[::2, ::2] = (255, 160, 0)
    tex[1::2, 1::2] = (0, 120, 255)
    Image.fromarray(tex).save(path)


@pytest.mark.parametrize("ext", ["obj", "glb", "ply", "stl"])
def test_same_geometry_renders_the_same_picture_as_3d(tmp_path: Path, ext: str) -> None:
    mesh = g.torus(1.0, 0.4, 24, 12)
    textured = ext != "stl"
    if not textured:
        # STL keeps positions only: the reference is the same surface with its positions
        # shared and the normals the reader computes (smooth, area-weighted).
        pos, inverse = np.unique(mesh.positions, axis=0, return_inverse=True)
        idx = inverse.reshape(-1)[mesh.indices]
        mesh = g.Mesh(pos, vertex_normals(pos, idx), np.zeros((len(pos), 2)), idx)
    g.write_model(tmp_path / "t.3d", mesh)
    if ext == "obj":
        g.write_model(tmp_path / "t.obj", mesh)  # the generator's own OBJ
    else:
        visual = trimesh.visual.TextureVisuals(uv=mesh.uvs) if textured else None
        trimesh.Trimesh(mesh.positions, mesh.indices, vertex_normals=mesh.normals,
                        visual=visual, process=False).export(tmp_path / f"t.{ext}")
    _checker(tmp_path / "tex.png")
    a = _render(tmp_path, "t.3d", textured).astype(int)
    b = _render(tmp_path, f"t.{ext}", textured).astype(int)
    ARTIFACTS.mkdir(parents=True, exist_ok=True)
    Image.fromarray(np.concatenate([a, b], axis=1).astype(np.uint8)).save(
        ARTIFACTS / f"3d_vs_{ext}.png")
    assert (a[..., :3].max(axis=2) > 30).mean() > 0.2  # the torus fills much of the view
    # The same float32 values (OBJ's %.9g round-trips; glTF stores 1 - t), so the same
    # pixels, give or take one level where a texture coordinate's last bit differs.
    assert np.abs(a - b).max() <= 1, np.abs(a - b).max()


def test_texture_on_a_model_without_uvs_warns(tmp_path: Path) -> None:
    (tmp_path / "q.obj").write_text("v -1 -1 0\nv 1 -1 0\nv 1 1 0\nv -1 1 0\nf 1 2 3 4\n")
    _checker(tmp_path / "tex.png")
    _render(tmp_path, "q.obj", False)  # writes q.obj.xml; the CLI renders it with a texture
    xml = (tmp_path / "q.obj.xml").read_text().replace(
        '<model file="q.obj">', '<model file="q.obj"><texture file="tex.png"/>')
    (tmp_path / "q.obj.xml").write_text(xml + "\n")
    done = subprocess.run([sys.executable, "-m", "vkengine", str(tmp_path / "q.obj.xml"),
                           "--output", str(tmp_path / "o.png")],
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    warns = [ln for ln in done.stderr.splitlines() if "texture coordinates" in ln]
    assert warns == [f"vkengine: warning: {tmp_path / 'q.obj'}: the model has no texture "
                     "coordinates, so its texture tex.png shows as one colour (the texel at "
                     "s = t = 0)"]
