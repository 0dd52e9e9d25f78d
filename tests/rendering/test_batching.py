"""Batching (vkengine/rendering/batching.py) on scene programs alone: no GPU."""

from __future__ import annotations

import itertools
from pathlib import Path

import numpy as np
import pytest

from vkengine.rendering.batching import BATCH, draw_order, plan_batches, unlit_materials
from vkengine.scene import Material, load_scene
from vkengine.scene.program import InstanceSpec, build_program

pytestmark = pytest.mark.cpu

GREY, BLACK = (0.5, 0.5, 0.5), (0.0, 0.0, 0.0)


def program_of(models: list[int], materials: list[int], mats: list[Material]):
    specs = [InstanceSpec(-1, np.eye(4), m, t) for m, t in zip(models, materials, strict=True)]
    return build_program([], specs, mats, [])[0]


def random_program(seed: int, n: int = 300):
    rng = np.random.default_rng(seed)
    mats = []
    for i in range(6):
        texture = None if i % 3 == 0 else Path(f"/tex/{i % 4}.png")
        unlit = i == 4
        mats.append(Material(diffuse=BLACK if unlit else GREY, ambient=GREY,
                             specular=BLACK, texture=texture))
    return program_of(rng.integers(0, 4, n).tolist(), rng.integers(0, 6, n).tolist(), mats)


def naive_batches(program, translucent: np.ndarray) -> list[tuple]:
    """Stable sort of (translucent, unlit, texture, model) keys, then runs of equal keys."""
    inst, mats = program.instances, program.materials
    keys = []
    for i in range(len(inst)):
        m = mats[inst["material"][i]]
        tex = int(m["texture"])
        unlit = not (m["diffuse"].any() or m["specular"].any())
        keys.append((bool(translucent[tex]), unlit, tex, int(inst["model"][i]), i))
    keys.sort()
    out = []
    for key, run in itertools.groupby(keys, key=lambda k: k[:4]):
        out.append((key, [k[4] for k in run]))
    return out


@pytest.mark.parametrize("seed", range(4))
def test_batches_equal_a_naive_grouping(seed: int) -> None:
    program = random_program(seed)
    translucent = np.array([False, True, False, True, False][: len(program.texture_files)])
    plan = plan_batches(program, translucent)
    expected = naive_batches(program, translucent)
    assert plan.batches.dtype == BATCH and len(plan.batches) == len(expected)
    for b, (key, members) in zip(plan.batches, expected, strict=True):
        assert (bool(b["translucent"]), bool(b["unlit"]), int(b["texture"]),
                int(b["model"])) == key
        first, count = int(b["first"]), int(b["count"])
        assert plan.order[first:first + count].tolist() == members
    assert sorted(plan.order.tolist()) == list(range(len(program.instances)))
    np.testing.assert_array_equal(plan.batch_of, np.repeat(np.arange(len(plan.batches)),
                                                           plan.batches["count"]))


def test_translucent_batches_come_last() -> None:
    program = random_program(7)
    translucent = np.zeros(len(program.texture_files), dtype=bool)
    translucent[1] = True
    batches = plan_batches(program, translucent).batches
    flags = batches["translucent"].tolist()
    assert True in flags and False in flags
    assert flags == sorted(flags)            # every opaque batch before every translucent one


def test_unlit_materials_are_those_light_cannot_change() -> None:
    mats = [Material(), Material(diffuse=BLACK, specular=BLACK),
            Material(diffuse=BLACK, specular=GREY), Material(diffuse=BLACK, emissive=GREY,
                                                             specular=BLACK)]
    program = program_of([0, 0, 0, 0], [0, 1, 2, 3], mats)
    assert unlit_materials(program).tolist() == [False, True, False, True]
    assert plan_batches(program, np.array([False])).batches["unlit"].tolist() == [False, True]


def test_draw_order_opaque_near_to_far_then_translucent_far_to_near() -> None:
    batches = np.zeros(5, dtype=BATCH)
    batches["translucent"] = [False, True, False, True, False]
    far = np.array([9.0, 1.0, 2.0, 5.0, 4.0])
    assert draw_order(batches, far) == [2, 4, 0, 3, 1]


def test_empty_and_single_model_scenes(tmp_path: Path) -> None:
    empty = program_of([], [], [])
    plan = plan_batches(empty, np.array([False]))
    assert plan.order.size == 0 and plan.batches.size == 0 and plan.batch_of.size == 0
    path = tmp_path / "one.xml"
    path.write_text("<world><group><models>" + "<model file='a.3d'/>" * 5
                    + "</models></group></world>")
    program = load_scene(path, check_files=False).program
    plan = plan_batches(program, np.array([False]))
    assert plan.batches[["first", "count", "model", "texture"]].tolist() == [(0, 5, 0, 0)]


def test_the_plan_carries_each_instance_bounding_sphere_and_the_batch_columns() -> None:
    program = random_program(7, n=50)
    centres = np.arange(12, dtype=np.float64).reshape(4, 3)
    radii = np.array([1.0, 2.0, 3.0, 4.0])
    plan = plan_batches(program, np.zeros(len(program.texture_files), bool), centres, radii)
    model = program.instances["model"]
    np.testing.assert_array_equal(plan.centre, centres[model])
    np.testing.assert_array_equal(plan.radius, radii[model])
    assert len(plan) == len(plan.batches)
    assert plan.firsts == plan.batches["first"].tolist()
    assert plan.counts == plan.batches["count"].tolist() and sum(plan.counts) == 50
    # Without spheres (a plan of the order alone): points at the origin.
    bare = plan_batches(program, np.zeros(len(program.texture_files), bool))
    assert not bare.radius.any() and bare.centre.shape == (50, 3)
