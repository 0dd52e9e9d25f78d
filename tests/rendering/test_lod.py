"""Level of detail (vkengine/rendering/lod.py): the levels, the choice, and the picture budget.

The budget is the conformance tests' measure: blurred MAE (``vkengine.commands.compare``) under 0.5
(0..255) between the same scene drawn with levels and with the full meshes.
"""

from __future__ import annotations

import shutil
from collections import Counter
from pathlib import Path

import numpy as np
import pytest

from generator import box, sphere, torus, write_model
from vkengine.commands.compare import compare
from vkengine.gpu.context import create_context
from vkengine.rendering import lod
from vkengine.rendering.camera import perspective
from vkengine.rendering.offscreen import OffscreenRenderer
from vkengine.rendering.renderer import RenderOptions
from vkengine.scene import load_scene

pytestmark = pytest.mark.cpu

BUDGET = 0.5
ROOT = Path(__file__).resolve().parents[2]


def level(chain: lod.LodChain, k: int) -> np.ndarray:
    return chain.indices[chain.first[k]:chain.first[k] + chain.count[k]].reshape(-1, 3)


def edge_uses(positions: np.ndarray, tri: np.ndarray) -> Counter:
    """How many triangles use each undirected edge, edges named by their end *positions*
    (so that seam and crease duplicates count as one)."""
    keys = [tuple(p) for p in positions.round(6).tolist()]
    uses: Counter = Counter()
    for a, b, c in tri.tolist():
        for u, v in ((a, b), (b, c), (c, a)):
            uses[frozenset((keys[u], keys[v]))] += 1
    return uses


# -- levels (CPU) -----------------------------------------------------------------------------

def test_levels_share_the_vertices_and_shrink() -> None:
    m = sphere(1.0, 120, 80)
    chain = lod.build_levels(m.positions, m.normals, m.uvs, m.indices)
    assert chain.levels >= 4
    np.testing.assert_array_equal(level(chain, 0), m.indices)
    assert chain.indices.dtype == np.uint32 and chain.indices.max() < m.vertex_count
    tris = chain.count // 3
    assert (tris[1:] <= lod.MIN_REDUCTION * tris[:-1]).all()
    assert tris[-1] >= lod.MIN_LEVEL_TRIANGLES
    assert chain.error[0] == 0 and (np.diff(chain.error) > 0).all()
    for k in range(1, chain.levels):
        t = level(chain, k)
        assert ((t[:, 0] != t[:, 1]) & (t[:, 1] != t[:, 2]) & (t[:, 0] != t[:, 2])).all()
        # The recorded error bounds how far any vertex's stand-in is from it; a level's
        # vertices stay on the sphere (they are the model's own).
        used = np.unique(t)
        np.testing.assert_allclose(np.linalg.norm(m.positions[used], axis=1), 1.0, atol=1e-5)


@pytest.mark.parametrize("make", [lambda: sphere(1.0, 96, 64), lambda: box(2.0, 12),
                                  lambda: torus(1.0, 0.3, 96, 48)],
                         ids=["sphere", "box", "torus"])
def test_levels_have_no_cracks(make) -> None:
    """Closed models stay closed, also across texture seams and the box's creases, whose
    vertices are duplicated (each side of a crease clustered on its own would open a gap).

    Every edge (by position) of every level is shared by an even number of triangles (two,
    or four where clustering pinches the surface), except at T-junctions: an edge of one
    side lying along two edges of the other, their middle vertex on it (no gap; the
    zero-area triangle that would close it topologically is dropped). So each odd edge's
    midpoint must lie on another odd edge."""
    m = make()
    chain = lod.build_levels(m.positions, m.normals, m.uvs, m.indices)
    assert chain.levels >= 2
    for k in range(chain.levels):
        uses = edge_uses(m.positions, level(chain, k))
        odd = [np.array(sorted(e)) for e, c in uses.items() if c % 2]
        for i, e in enumerate(odd):
            mid = e.mean(axis=0)
            assert any(i != j and on_segment(mid, f) for j, f in enumerate(odd)), \
                f"level {k}: a gap at {e.tolist()}"


def on_segment(p: np.ndarray, seg: np.ndarray) -> bool:
    a, b = seg
    t = np.clip(np.dot(p - a, b - a) / np.dot(b - a, b - a), 0.0, 1.0)
    return bool(np.linalg.norm(a + t * (b - a) - p) < 1e-5)


def test_flat_faces_keep_their_plane_and_creases() -> None:
    m = box(2.0, 20)
    chain = lod.build_levels(m.positions, m.normals, m.uvs, m.indices)
    assert chain.levels >= 3
    coarse = level(chain, chain.levels - 1)
    # Each triangle's corners share one face's normal: no triangle folds over an edge.
    n = m.normals[coarse]
    assert np.abs(n[:, 0] - n[:, 1]).max() < 1e-6 and np.abs(n[:, 0] - n[:, 2]).max() < 1e-6
    # All eight corners survive at every level.
    corners = np.abs(m.positions[np.unique(coarse)]).min(axis=1) > 0.999
    assert len({tuple(p) for p in np.sign(m.positions[np.unique(coarse)][corners])
                .tolist()}) == 8


def test_small_models_get_no_levels() -> None:
    m = sphere(1.0, 12, 8)
    assert m.triangle_count < lod.MIN_TRIANGLES
    chain = lod.build_levels(m.positions, m.normals, m.uvs, m.indices)
    assert chain.levels == 1
    np.testing.assert_array_equal(chain.indices, m.indices.reshape(-1))


def test_position_groups_count_shared_positions() -> None:
    p = np.array([[0, 0, 0], [1, 0, 0], [0, 0, 0], [0, 0, 0], [1, 0, 0], [2, 0, 0]],
                 dtype=np.float32)
    group, size = lod.position_groups(p)
    assert size.tolist() == [3, 2, 3, 3, 2, 1]
    assert group[0] == group[2] == group[3] and group[1] == group[4] \
        and len({group[0], group[1], group[5]}) == 3


# -- choosing a level -------------------------------------------------------------------------

def test_pixels_per_unit_matches_the_projection() -> None:
    proj = perspective(60.0, 1.0, 0.1, 100.0)
    depth = np.array([2.0, 10.0])
    ppu = lod.pixels_per_unit(proj, 512, depth)
    # A point 1 unit off-axis at that depth lands ppu pixels from the centre.
    for d, expect in zip(depth, ppu, strict=True):
        clip = proj @ np.array([0.0, 1.0, -d, 1.0])
        assert abs(clip[1] / clip[3]) * 256 == pytest.approx(expect)   # Vulkan: y flipped
    assert np.isinf(lod.pixels_per_unit(proj, 512, np.array([0.0, -1.0]))).all()
    ortho = np.diag([0.5, 0.5, -0.01, 1.0])
    np.testing.assert_allclose(lod.pixels_per_unit(ortho, 100, np.array([1.0, 50.0])), 25.0)


def test_batch_max_skips_empty_batches() -> None:
    got = lod.batch_max(np.array([1.0, 3.0, 2.0, 5.0]), np.array([0, 3, 0, 1, 0]))
    assert got.tolist() == [0.0, 3.0, 0.0, 5.0, 0.0]


# -- pictures (Vulkan): LOD on against off ----------------------------------------------------

@pytest.fixture(scope="module")
def ctx():
    c, _ = create_context()
    yield c
    c.destroy()


SPHERE_SCENE = """<world><window width="512" height="512" /><camera>
<position x="{x}" y="{y}" z="{z}" /><lookAt x="0" y="0" z="0" /><up x="0" y="1" z="0" />
<projection fov="60" near="0.1" far="1000" /></camera>
<lights><light type="directional" dirx="1" diry="0.7" dirz="0.5"/></lights>
<group>{groups}</group></world>"""
MODEL = """<group><transform><translate x="{tx}" y="0" z="0" /></transform><models>
<model file="{file}">{tex}<color>
<diffuse R="200" G="180" B="120" /><ambient R="40" G="40" B="40" /><specular R="255" G="255"
B="255" /><emissive R="0" G="0" B="0" /><shininess value="40" /></color></model></models>
</group>"""


def render_pair(ctx, path: Path, size: tuple[int, int] | None = None,
                **options: object) -> tuple[np.ndarray, np.ndarray, int, int]:
    """(with levels, without, triangles drawn with, without), once the levels asked for are
    built (models over lod.SYNC_TRIANGLES get theirs on a thread, when a frame asks: a level
    found to remove too little makes the next frame ask for a coarser one)."""
    scene = load_scene(path)
    w, h = size or (scene.width, scene.height)
    out = []
    for on in (True, False):
        with OffscreenRenderer(ctx, scene, w, h, RenderOptions(lod=on, **options)) as off:
            for _ in range(3):
                off.draw(0.0, read=True)
                for b in off.renderer.batches:
                    if b.mesh.lod is not None:
                        assert b.mesh.lod.wait(120)
            img = off.draw(0.0, read=True)
            out.append((img, off.renderer.stats().triangles))
    (a, ta), (b, tb) = out
    return a, b, ta, tb


def save_pair(report_dir: Path, name: str, a: np.ndarray, b: np.ndarray) -> None:
    from vkengine import write_image

    report_dir.mkdir(parents=True, exist_ok=True)
    write_image(report_dir / f"{name}.png", np.concatenate([b, a], axis=1))


ARTIFACTS = ROOT / "tests" / "_artifacts" / "lod"


@pytest.mark.vulkan
@pytest.mark.parametrize("shading", ["phong", "gouraud"])
@pytest.mark.parametrize("textured", [False, True], ids=["plain", "textured"])
@pytest.mark.parametrize("distance", [2.2, 4.0, 9.0, 30.0])
def test_big_sphere_within_budget(ctx, tmp_path: Path, reference: Path, shading: str,
                                  textured: bool, distance: float) -> None:
    """A 320k-triangle sphere from near (filling the view) to far (a few pixels): fewer
    triangles drawn, and the picture within the budget."""
    write_model(tmp_path / "s.3d", sphere(1.0, 400, 400))
    shutil.copy(reference / "phase4" / "earth.jpg", tmp_path / "earth.jpg")
    tex = '<texture file="earth.jpg" />' if textured else ""
    d = distance / np.sqrt(0.6 ** 2 + 0.48 ** 2 + 0.64 ** 2)
    xml = SPHERE_SCENE.format(x=0.6 * d, y=0.48 * d, z=0.64 * d,
                              groups=MODEL.format(tx=0, file="s.3d", tex=tex))
    (tmp_path / "scene.xml").write_text(xml)
    a, b, ta, tb = render_pair(ctx, tmp_path / "scene.xml", shading=shading)
    mae, _ = compare(a, b)
    save_pair(ARTIFACTS, f"sphere_{shading}_{textured}_{distance}", a, b)
    assert tb == 320_000 - 800 and ta <= tb   # the poles' fans: 2 x 400 fewer
    if distance >= 4.0:   # nearer, level 1 (the vertices move up to 0.02) is over budget
        assert ta <= tb // 2
    assert mae < BUDGET, f"MAE {mae:.3f} at distance {distance}"


@pytest.mark.vulkan
def test_many_models_within_budget(ctx, tmp_path: Path) -> None:
    """Spheres, boxes and tori side by side, near and far, textured and not, each model's
    batch at its own level (the nearest instance decides)."""
    write_model(tmp_path / "s.3d", sphere(1.0, 160, 120))
    write_model(tmp_path / "b.3d", box(1.5, 30))
    write_model(tmp_path / "t.3d", torus(0.8, 0.3, 200, 100))
    groups = "".join(MODEL.format(tx=x, file=f, tex="") for x, f in
                     ((-3, "s.3d"), (0, "b.3d"), (3, "t.3d"), (12, "s.3d"), (20, "t.3d")))
    xml = SPHERE_SCENE.format(x=-4, y=3, z=7, groups=groups)
    (tmp_path / "scene.xml").write_text(xml)
    for shading in ("phong", "gouraud"):
        a, b, ta, tb = render_pair(ctx, tmp_path / "scene.xml", (800, 450), shading=shading)
        mae, _ = compare(a, b)
        save_pair(ARTIFACTS, f"models_{shading}", a, b)
        assert ta < tb // 2
        assert mae < BUDGET, f"{shading}: MAE {mae:.3f}"


@pytest.mark.vulkan
@pytest.mark.parametrize("phase", ["phase1", "phase2", "phase3", "phase4"])
def test_course_scenes_unchanged_within_budget(ctx, tmp_path: Path, reference: Path,
                                               phase: str) -> None:
    from helpers.reference import prepare_scene

    for xml in sorted((reference / phase).glob("test_*.xml")):
        if xml.stem == "test_1_6":   # names cylinder.3d, which the course leaves to students
            continue
        path = prepare_scene(xml, tmp_path / xml.stem)
        a, b, _, _ = render_pair(ctx, path)
        mae, _ = compare(a, b)
        assert mae < BUDGET, f"{xml.name}: MAE {mae:.3f}"


@pytest.mark.vulkan
def test_solar_system_within_budget(ctx) -> None:
    """The demo on the CPU path (the one that picks levels), at its window size."""
    scene = ROOT / "scenes" / "solar_system.xml"
    a, b, ta, tb = render_pair(ctx, scene, gpu_culling=False)
    mae, _ = compare(a, b)
    save_pair(ARTIFACTS, "solar_system", a, b)
    assert ta <= tb
    assert mae < BUDGET, f"MAE {mae:.3f}"


@pytest.mark.vulkan
def test_gpu_culling_path_picks_the_same_levels(ctx, tmp_path: Path) -> None:
    """Scenes of 64 instances or more: the culling pass's per-batch sizes equal the CPU
    path's, and the picture is within the budget with fewer triangles."""
    write_model(tmp_path / "s.3d", sphere(1.0, 160, 120))
    write_model(tmp_path / "t.3d", torus(0.8, 0.3, 200, 100))
    groups = "".join(MODEL.format(tx=3 * (k % 10), tex="", file="s.3d" if k % 3 else "t.3d")
                     .replace('z="0"', f'z="{-3 * (k // 10)}"', 1) for k in range(70))
    (tmp_path / "scene.xml").write_text(SPHERE_SCENE.format(x=-6, y=8, z=12, groups=groups))
    scene = load_scene(tmp_path / "scene.xml")
    sizes, pics, tris = {}, {}, {}
    for gpu in (True, False):
        with OffscreenRenderer(ctx, scene, 640, 360, RenderOptions(gpu_culling=gpu)) as off:
            assert (off.renderer.culling is not None) == gpu
            for _ in range(4):
                off.draw(0.0, read=True)
                for b in off.renderer.batches:
                    assert b.mesh.lod is None or b.mesh.lod.wait(120)
            pics[gpu] = off.draw(0.0, read=True)
            sizes[gpu] = off.renderer.slots[off.renderer.drawn.slot].lod_sizes
            tris[gpu] = off.renderer.stats().triangles
    np.testing.assert_allclose(sizes[True], sizes[False], rtol=1e-4)
    assert tris[True] == tris[False]
    a, b, ta, tb = render_pair(ctx, tmp_path / "scene.xml", (640, 360))
    mae, _ = compare(a, b)
    save_pair(ARTIFACTS, "gpu_path", a, b)
    assert ta == tris[True] and ta < tb // 2
    assert mae < BUDGET, f"MAE {mae:.3f}"
    assert compare(pics[True], a)[0] < 0.01   # the GPU path draws what the CPU path does
