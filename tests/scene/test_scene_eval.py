"""The vectorised evaluation equals a naive recursive one on random scenes (CPU only)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from helpers.naive import naive, pts, random_op, random_scene

from vkengine.scene import NodeKind, load_scene
from vkengine.scene.scene import LEVEL_LOOP_MAX

pytestmark = pytest.mark.cpu

TIMES = [0.0, 0.37, 1.0, 2.5, 7.77, 123.4]


@pytest.mark.parametrize("seed", range(12))
@pytest.mark.parametrize("animated", [0.0, 0.3, 0.8])
def test_vectorised_equals_naive(tmp_path: Path, seed: int, animated: float) -> None:
    path = random_scene(tmp_path, seed, animated)
    scene = load_scene(path, check_files=False)
    for t in TIMES:
        expected = naive(path, t)
        frame = scene.evaluate(t)
        assert frame.time == t
        assert frame.world.shape == expected.shape
        np.testing.assert_allclose(frame.world, expected, rtol=1e-5, atol=2e-5)
        m = expected[:, :3, :3]
        np.testing.assert_allclose(
            frame.normal, np.linalg.inv(m).transpose(0, 2, 1), rtol=1e-4, atol=1e-4
        )


def test_deep_random_chain_uses_pointer_jumping_correctly(tmp_path: Path) -> None:
    # 80 animated levels: beyond the level loop's limit, so the jumping composer runs
    rng = np.random.default_rng(99)
    body = ""
    for _ in range(80):
        ops = "".join(random_op(rng, 0.7) for _ in range(2))
        body += f"<group><transform>{ops}</transform><models><model file='m.3d'/></models>"
    path = tmp_path / "chain.xml"
    path.write_text("<world>" + body + "</group>" * 80 + "</world>")
    scene = load_scene(path, check_files=False)
    assert scene.program.depth > LEVEL_LOOP_MAX   # the jumping composer's depth
    for t in (0.0, 1.3, 4.2):
        expected = naive(path, t)
        scale = np.abs(expected).max(axis=(1, 2), keepdims=True)
        np.testing.assert_allclose(scene.evaluate(t).world / scale, expected / scale,
                                   atol=2e-5)


def test_frames_are_independent_arrays(tmp_path: Path) -> None:
    path = random_scene(tmp_path, 5, 0.5)
    scene = load_scene(path, check_files=False)
    a = scene.evaluate(1.0)
    before = a.world.copy()
    scene.evaluate(2.0)
    a.world[:] = 0
    np.testing.assert_array_equal(scene.evaluate(1.0).world, before)
    assert scene.evaluate(float("1")).world is not scene.evaluate(1.0).world
    with pytest.raises(ValueError):
        scene.evaluate(float("nan"))


def test_static_scene_is_not_animated(tmp_path: Path) -> None:
    scene = load_scene(random_scene(tmp_path, 3, 0.0), check_files=False)
    assert not scene.animated and not scene.paths
    np.testing.assert_array_equal(scene.evaluate(0).world, scene.evaluate(5).world)


def test_every_node_kind_and_fusion_boundary(tmp_path: Path) -> None:
    spin = '<rotate time="3" x="0.3" y="1" z="0.2"/>'
    kinds = {
        "rot": spin,
        "curve": f'<translate time="4">{pts(1)}</translate>',
        "curve+spin": f'<translate time="4">{pts(2)}</translate>{spin}',
        "aligned": f'<translate time="5" align="true">{pts(3)}</translate>',
        "aligned+spin": f'<translate time="5" align="true">{pts(4)}</translate>{spin}',
        # a static op between: no fusion; a timed rotate in a child: no fusion either
        "curve,static,rot": f'<translate time="4">{pts(5)}</translate><scale x="2"/>{spin}',
    }
    body = ""
    for ops in kinds.values():
        child = f"<group><transform>{spin}</transform><models><model file='c.3d'/></models>"
        body += (
            f"<group><transform>{ops}</transform><models><model file='m.3d'/></models>"
            f"{child}</group></group>"
        )
    path = tmp_path / "kinds.xml"
    path.write_text(f"<world><group><transform><translate x='1'/></transform>{body}"
                    "</group></world>")
    scene = load_scene(path, check_files=False)
    program = scene.program
    assert set(program.nodes["kind"].tolist()) == set(NodeKind)  # all five kinds are present
    assert program.node_count == 1 + 1 + 1 + 1 + 1 + 2 + 6  # two fused groups, six child rotates
    for t in (0.0, 0.4, 2.9, 11.0):
        np.testing.assert_allclose(scene.evaluate(t).world, naive(path, t), atol=2e-5)


def test_program_tables_keep_their_documented_order(tmp_path: Path) -> None:
    from vkengine.scene import CURVE_KINDS, ROTATION_KINDS

    program = load_scene(random_scene(tmp_path, 3, 0.7, depth=4), check_files=False).program
    nodes = program.nodes
    assert program.node_count > 20 and program.depth >= 4
    assert not nodes.flags.writeable and not program.instances.flags.writeable
    order = np.lexsort((nodes["kind"], nodes["level"]))
    np.testing.assert_array_equal(order, np.arange(program.node_count))   # level, then kind
    has_parent = nodes["parent"] >= 0
    assert (nodes["parent"][has_parent] < np.flatnonzero(has_parent)).all()
    np.testing.assert_array_equal(nodes["level"][has_parent],
                                  nodes["level"][nodes["parent"][has_parent]] + 1)
    for table, kinds in ((program.rotations, ROTATION_KINDS), (program.curves, CURVE_KINDS)):
        kind = nodes["kind"][table["node"]]
        rank = np.array([kinds.index(k) for k in kind.tolist()])
        assert (np.diff(rank) >= 0).all() and (np.diff(table["node"])[np.diff(rank) == 0]
                                               > 0).all()
    # every rotation and curve row is referenced by exactly its node
    rows = np.concatenate([nodes["rotation"], nodes["spin"]])
    assert sorted(rows[rows >= 0].tolist()) == list(range(len(program.rotations)))
    np.testing.assert_array_equal(nodes["curve"][program.curves["node"]],
                                  np.arange(len(program.curves)))
    counts = program.curves["seg_count"]
    np.testing.assert_array_equal(program.curves["seg_offset"], np.cumsum(counts) - counts)
    assert program.segments.shape == (counts.sum(), 12)
