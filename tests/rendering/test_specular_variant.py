"""The lit pipelines specialised to the specular term (SPECULAR, issue 34): a batch none of
whose materials has a specular colour is drawn without it, and draws what it drew before."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from vkengine.rendering.batching import plan_batches
from vkengine.rendering.pipelines import PipelineKind, batch_specular
from vkengine.scene import Material
from vkengine.scene.program import InstanceSpec, build_program

pytestmark = pytest.mark.cpu

GREY, BLACK, WHITE = (0.5, 0.5, 0.5), (0.0, 0.0, 0.0), (1.0, 1.0, 1.0)


@pytest.mark.parametrize("seed", range(3))
def test_batch_specular_is_any_material_of_the_batch(seed: int) -> None:
    rng = np.random.default_rng(seed)
    mats = [Material(diffuse=GREY, ambient=GREY, specular=WHITE if i % 2 else BLACK)
            for i in range(4)]
    models, materials = rng.integers(0, 3, 200).tolist(), rng.integers(0, 4, 200).tolist()
    # Model 2 only with diffuse materials: its batch has no specular term.
    materials = [m - m % 2 if model == 2 else m for model, m in zip(models, materials,
                                                                       strict=True)]
    specs = [InstanceSpec(-1, np.eye(4), m, t) for m, t in zip(models, materials, strict=True)]
    program = build_program([], specs, mats, [])[0]
    plan = plan_batches(program, np.zeros(len(program.texture_files), dtype=bool))
    got = batch_specular(program, plan)
    for b, shiny in zip(plan.batches, got, strict=True):
        members = plan.order[b["first"]:b["first"] + b["count"]]
        assert shiny == any(materials[i] % 2 == 1 for i in members)
    assert 0 < sum(got) < len(got)   # both kinds of batch occur


def test_unlit_batches_never_compile_the_specular_term() -> None:
    kind = PipelineKind.for_batch(lit_scene=True, unlit=True, translucent=False,
                                  textured=False, polygon="fill", specular=True)
    assert not kind.specular
    lit = PipelineKind.for_batch(lit_scene=True, unlit=False, translucent=False,
                                 textured=False, polygon="fill", specular=True)
    assert lit.specular


def _scene(folder: Path, both: bool) -> Path:
    sphere = ('<group><transform><translate x="{x}" y="0" z="0"/></transform><models>'
              '<model file="sphere.3d"><color><diffuse R="100" G="60" B="40"/>'
              '<specular R="{s}" G="{s}" B="{s}"/><shininess value="20"/></color></model>'
              '</models></group>')
    groups = sphere.format(x=-1.2, s=0) + (sphere.format(x=1.2, s=255) if both else "")
    xml = folder / f"scene_{int(both)}.xml"
    xml.write_text(
        '<world><window width="160" height="96"/><camera><position x="0" y="0" z="5"/>'
        '<lookAt x="0" y="0" z="0"/><up x="0" y="1" z="0"/><projection fov="60" near="1" '
        'far="100"/></camera><lights><light type="directional" dirx="0.3" diry="0.5" '
        'dirz="1"/><light type="point" posx="0" posy="2" posz="3"/></lights>'
        f'<group>{groups}</group></world>')
    return xml


@pytest.mark.vulkan
@pytest.mark.parametrize("shading", ["phong", "gouraud"])
def test_a_diffuse_batch_draws_the_same_with_or_without_the_specular_term(
        tmp_path: Path, shading: str) -> None:
    """The left sphere is diffuse. Beside a shiny copy of it (same mesh: one batch, drawn
    with the specular term compiled in and skipped per material) and alone (its batch
    drawn without the term) it must look the same; the shiny one has its highlight."""
    import vkengine

    subprocess.run([sys.executable, "-m", "generator", "sphere", "1", "24", "16",
                    str(tmp_path / "sphere.3d")], check=True, capture_output=True)
    pair = vkengine.render(_scene(tmp_path, True), shading=shading, samples=1)
    alone = vkengine.render(_scene(tmp_path, False), shading=shading, samples=1)
    left = (slice(None), slice(0, 80))
    diff = np.abs(pair[left].astype(int) - alone[left].astype(int))
    assert (pair[left][..., :3].sum(axis=2) > 0).mean() > 0.08   # the sphere is there
    assert diff.max() <= 1 and (diff > 0).mean() < 0.001
    right = pair[:, 80:, :3].astype(int)
    assert right.min(axis=2).max() > 240   # a white highlight on the shiny one
    assert pair[left][..., :3].min(axis=2).max() < 200   # none on the diffuse one
