"""What separates a render from this engine's own reference when only the driver differs:
the measurement behind ``vkengine.commands.grading.OWN`` and ``OWN_OBJECT``.

    .venv/bin/python benchmarks/grading_thresholds.py render DIR
    VKENGINE_SYSTEM_MESA=1 .venv/bin/python benchmarks/grading_thresholds.py render DIR2
    .venv/bin/python benchmarks/grading_thresholds.py compare DIR DIR2     # Mesa 25 vs 22.3
    .venv/bin/python benchmarks/grading_thresholds.py msaa DIR             # MSAA 4 vs 1

``render`` draws the examples (their models made by ``vkengine models``), the course's
scenes (../shared/reference, prepared as the conformance tests do) and the demo's solar
system, each at t = 0, 1.7 and 5 s, with MSAA 1 and 4, and saves each render with its
objects' regions (``compare_regions.object_regions``) as DIR/NAME_tT_mN.npz. ``compare``
measures each pair of the two folders, ``msaa`` MSAA 4 against 1 within one, and both print
the largest whole-image MAE, the smallest IoU, and the same per top-level group's region
(``grading.judge``'s figures). Validation is off.
"""

from __future__ import annotations

import sys
import tempfile
from pathlib import Path

import numpy as np
from reference_bench import REFERENCE, ROOT, prepare_scene

TIMES = (0.0, 1.7, 5.0)


def scenes(work: Path) -> list[Path]:
    from helpers.reference import SCENES  # on the path once reference_bench is imported

    from vkengine.commands import examples, models

    folder = work / "examples"
    examples.copy_examples(folder, ROOT / "examples")
    found = sorted(folder.glob("*.xml"))
    for xml in found:
        models.run(xml)
    if REFERENCE.is_dir():   # the conformance tests' scenes
        for name in SCENES:
            xml = REFERENCE / f"{name}.xml"
            found.append(prepare_scene(xml, work / "course" / xml.parent.name))
    from vkengine.commands.demo import demo_scene, prepare

    found.append(prepare(demo_scene())[0])
    return found


def render(out: Path) -> None:
    import vkengine
    from vkengine.commands.compare import object_regions

    out.mkdir(exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="thresholds-") as tmp, vkengine.Renderer() as r:
        for xml in scenes(Path(tmp)):
            scene = r.load(xml)
            size = (min(scene.width, 800), min(scene.height, 600))
            for t in TIMES:
                regions = np.stack([g.mask for g in object_regions(xml, *size, t, r)]
                                   or [np.zeros(size[::-1], bool)])
                for msaa in (1, 4):
                    px = r.render(scene, t, size, samples=msaa)[..., :3]
                    np.savez_compressed(out / f"{xml.stem}_t{t:g}_m{msaa}.npz", pixels=px,
                                        regions=regions)
            print(xml.name, flush=True)


def figures(a: np.ndarray, b: np.ndarray, regions: np.ndarray
            ) -> tuple[float, float, float, float, float]:
    """Whole MAE and IoU, the largest object MAE, the smallest object IoU, and the share of
    the image drawn in ``b`` only and in no region (what ``grading`` calls missing)."""
    from vkengine.commands.compare import measure

    m = measure(a, b)
    per = [(m.mae(g), m.iou(g)) for g in regions if g.any()]
    lost = m.mask_b & ~m.mask_a & ~regions.any(axis=0)[:m.height]
    return (m.mae(), m.iou(), max((p[0] for p in per), default=0.0),
            min((p[1] for p in per), default=1.0), float(lost.mean()))


def report(pairs: list[tuple[str, Path, Path]]) -> None:
    worst = [0.0, 1.0, 0.0, 1.0, 0.0]
    for name, pa, pb in pairs:
        a, b = np.load(pa), np.load(pb)
        f = figures(a["pixels"], b["pixels"], a["regions"])
        worst = [max(worst[0], f[0]), min(worst[1], f[1]), max(worst[2], f[2]),
                 min(worst[3], f[3]), max(worst[4], f[4])]
        print(f"{name:40s} MAE {f[0]:6.3f} IoU {f[1]:.4f}   objects: MAE <= {f[2]:6.3f}, "
              f"IoU >= {f[3]:.4f}   missing {100 * f[4]:.3f} %")
    print(f"{len(pairs)} pairs; largest whole MAE {worst[0]:.3f}, smallest IoU {worst[1]:.4f}; "
          f"per object: largest MAE {worst[2]:.3f}, smallest IoU {worst[3]:.4f}; "
          f"missing at most {100 * worst[4]:.3f} % of the image")


def main(argv: list[str]) -> int:
    if len(argv) == 2 and argv[0] == "render":
        render(Path(argv[1]))
    elif len(argv) == 3 and argv[0] == "compare":
        a, b = Path(argv[1]), Path(argv[2])
        report([(p.stem, p, b / p.name) for p in sorted(a.glob("*.npz"))
                if (b / p.name).exists()])
    elif len(argv) == 2 and argv[0] == "msaa":
        d = Path(argv[1])
        report([(p.stem[:-3], p, p.with_name(p.name.replace("_m1.", "_m4.")))
                for p in sorted(d.glob("*_m1.npz"))])
    else:
        print(__doc__)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
