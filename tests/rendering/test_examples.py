"""The example scenes (examples/), their gallery (docs/examples.md) and ``vkengine examples``.

Every example is copied into a temporary folder with ``vkengine.commands.examples.copy_examples``
(the checkout is never written to), its models are made there by ``vkengine models``
(``vkengine.commands.models.run``: from the scene's own comments), and it is rendered at
``GOLDEN_SIZE`` and compared with its golden image in tests/golden/NAME.png with the
conformance tests' measures (``vkengine.commands.compare.compare``: blurred MAE and IoU of the drawn
masks), near-exactly: these are our own renders on the same driver. A failing render is
saved as tests/_artifacts/examples/NAME.png, with NAME_diff.png (render | golden |
difference heat map) beside it. The gallery's pictures (docs/examples/NAME.png,
``GALLERY_SIZE``) are checked the same way, so the documentation shows what the scenes draw.

Regenerate the goldens after a deliberate change to an example or to the renderer, then
look at every picture before committing it:

    VKENGINE_UPDATE_GOLDEN=1 .venv/bin/python -m pytest tests/rendering/test_examples.py

and the gallery's pictures likewise with ``VKENGINE_UPDATE_GALLERY=1``. Nothing here needs
the course's files (../shared): no test is skipped without them.
"""

from __future__ import annotations

import os
import re
import shlex
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from vkengine.commands import examples as examples_cmd
from vkengine.commands.compare import compare, read_image, side_by_side

pytestmark = pytest.mark.cpu

ROOT = Path(__file__).resolve().parents[2]
EXAMPLES = ROOT / "examples"
GOLDEN = ROOT / "tests" / "golden"
GALLERY = ROOT / "docs" / "examples"
GALLERY_PAGE = ROOT / "docs" / "examples.md"
ARTIFACTS = ROOT / "tests" / "_artifacts" / "examples"

GOLDEN_SIZE = (256, 192)
GALLERY_SIZE = (400, 300)
MAX_MAE = 0.5            # 0..255, blurred: our own renders on the same driver
MIN_IOU = 0.995
GOLDEN_DEVICE = "llvmpipe"   # part of lavapipe's device name (vkengine --list-devices)
UPDATE_GOLDEN = os.environ.get("VKENGINE_UPDATE_GOLDEN", "") not in ("", "0")
UPDATE_GALLERY = os.environ.get("VKENGINE_UPDATE_GALLERY", "") not in ("", "0")

#: How each example is pictured (scene time in seconds, render options); others: t = 0.
#: docs/examples.md gives the same times and options in its commands.
VIEWS: dict[str, tuple[float, dict]] = {
    "03_timed_rotation": (1.0, {}),
    "04_catmull_rom": (3.0, {"paths": True}),
    "09_many_instances": (1.0, {}),
    "10_solar_system": (2.0, {}),
}
SCENES = sorted(p.stem for p in EXAMPLES.glob("*.xml"))
#: Where the examples' generator commands write (gitignored, never shipped).
MODEL_FILE = re.compile(r"\S+\.(?:3d|obj|ply)$")


# -- fixtures -------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def workdir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A fresh copy of examples/ with every scene's models made by ``vkengine models``."""
    from vkengine.commands import models

    folder = tmp_path_factory.mktemp("examples") / "examples"
    examples_cmd.copy_examples(folder, EXAMPLES)
    failed = [name for name in SCENES if models.run(folder / f"{name}.xml") != 0]
    assert not failed, f"vkengine models failed for {failed} (its messages are above)"
    return folder


@pytest.fixture(scope="module")
def renderer():
    """One Vulkan context for every picture, on lavapipe (the goldens' driver) even where a
    GPU is present: another driver rasterises and samples a little differently."""
    import vkengine

    r = vkengine.Renderer(device=GOLDEN_DEVICE)
    try:
        yield r
    finally:
        r.close()


def render(renderer, workdir: Path, name: str, size: tuple[int, int]) -> np.ndarray:
    time, options = VIEWS.get(name, (0.0, {}))
    return renderer.render(workdir / f"{name}.xml", time=time, size=size, samples=1,
                           **options)[..., :3]


def check_picture(picture: np.ndarray, expected_path: Path, artifact: str,
                  update: bool, what: str) -> None:
    """Compare ``picture`` with the image at ``expected_path`` (or write it when updating)."""
    from vkengine import write_image

    if update:
        expected_path.parent.mkdir(parents=True, exist_ok=True)
        write_image(expected_path, picture)
        return
    assert expected_path.is_file(), (
        f"no {what} {expected_path.relative_to(ROOT)}: make it with "
        f"VKENGINE_UPDATE_{what.split()[0].upper()}=1 (see this module's docstring)")
    expected = read_image(expected_path)
    assert expected.shape == picture.shape, (
        f"{expected_path.name} is {expected.shape[1]}x{expected.shape[0]}, the render "
        f"{picture.shape[1]}x{picture.shape[0]}")
    mae, iou = compare(picture, expected)
    if mae <= MAX_MAE and iou >= MIN_IOU:
        return
    ARTIFACTS.mkdir(parents=True, exist_ok=True)
    write_image(ARTIFACTS / f"{artifact}.png", picture)
    side_by_side(ARTIFACTS / f"{artifact}_diff.png", picture, expected,
                 ("render", what, "difference"))
    pytest.fail(f"{artifact}: MAE {mae:.3f} (max {MAX_MAE}), IoU {iou:.4f} (min {MIN_IOU}) "
                f"against {expected_path.relative_to(ROOT)}; the render is "
                f"{(ARTIFACTS / artifact).relative_to(ROOT)}.png, the comparison "
                f"{artifact}_diff.png", pytrace=False)


# -- the pictures ---------------------------------------------------------------------------

@pytest.mark.vulkan
@pytest.mark.parametrize("name", SCENES)
def test_example_matches_its_golden_image(name: str, workdir: Path, renderer) -> None:
    picture = render(renderer, workdir, name, GOLDEN_SIZE)
    # Whatever the golden says, an example is never a black (or nearly empty) picture.
    luma = picture @ np.array([0.299, 0.587, 0.114])
    assert (luma > 20).mean() > 0.01, f"{name}: the picture is (nearly) black"
    check_picture(picture, GOLDEN / f"{name}.png", name, UPDATE_GOLDEN, "golden image")


@pytest.mark.vulkan
@pytest.mark.parametrize("name", SCENES)
def test_gallery_picture_is_current(name: str, workdir: Path, renderer) -> None:
    picture = render(renderer, workdir, name, GALLERY_SIZE)
    check_picture(picture, GALLERY / f"{name}.png", f"{name}_gallery", UPDATE_GALLERY,
                  "gallery picture")


def test_every_golden_and_gallery_picture_belongs_to_an_example() -> None:
    assert len(SCENES) >= 10
    for folder in (GOLDEN, GALLERY):
        stray = sorted(p.name for p in folder.glob("*.png") if p.stem not in SCENES)
        assert not stray, f"{folder.relative_to(ROOT)} has pictures of no example: {stray}"
    assert not set(VIEWS) - set(SCENES), "VIEWS names a scene that is not in examples/"


@pytest.mark.vulkan
def test_an_example_with_a_wrong_colour_fails(workdir: Path, renderer, tmp_path: Path
                                             ) -> None:
    """The comparison sees a change as small as one model's colour."""
    scene = workdir / "01_primitives.xml"
    text = scene.read_text(encoding="utf-8")
    wrong = text.replace('<diffuse R="220" G="60" B="50"/>', '<diffuse R="60" G="60" B="220"/>')
    assert wrong != text
    changed = workdir / "01_wrong_colour.xml"
    changed.write_text(wrong, encoding="utf-8")
    picture = renderer.render(changed, size=GOLDEN_SIZE, samples=1)[..., :3]
    mae, iou = compare(picture, read_image(GOLDEN / "01_primitives.png"))
    assert mae > MAX_MAE or iou < MIN_IOU, f"MAE {mae:.3f}, IoU {iou:.4f}: the change passed"


# -- the examples folder --------------------------------------------------------------------

def model_commands(scene: Path) -> dict[Path, str]:
    from vkengine.commands.models import scene_comments

    return {path: text for path, (_, text) in scene_comments(scene).items()}


def test_every_model_is_made_from_the_scenes_own_comments() -> None:
    """Each model a scene names has a generator command in its comments, writing into
    examples/models/; a file two scenes share is made by the same command in both."""
    from vkengine.scene import load_scene

    seen: dict[Path, tuple[str, str]] = {}
    for name in SCENES:
        scene_path = EXAMPLES / f"{name}.xml"
        scene = load_scene(scene_path, check_files=False)
        commands = model_commands(scene_path)
        for model in scene.model_files:
            model = Path(model).resolve()
            assert model.parent == (EXAMPLES / "models").resolve(), (name, model)
            assert model in commands, f"{name}: no generator comment for {model.name}"
            args = shlex.split(commands[model])
            assert MODEL_FILE.match(args[-1]) and args[-1] == f"models/{model.name}", \
                (name, args)
            earlier = seen.setdefault(model, (name, " ".join(args)))
            assert earlier[1] == " ".join(args), (
                f"{model.name}: {earlier[0]} makes it with 'generator {earlier[1]}', "
                f"{name} with 'generator {' '.join(args)}'")


@pytest.mark.parametrize("name", SCENES)
def test_example_has_no_warnings(name: str, workdir: Path) -> None:
    from vkengine.scene.loader import check_scene

    diag = check_scene(workdir / f"{name}.xml")
    assert (diag.errors, diag.warnings) == (0, 0), [str(p) for p in diag.problems]


def test_examples_are_small_and_documented() -> None:
    shipped = examples_cmd.shipped_files(EXAMPLES)
    sizes = {rel: (EXAMPLES / rel).stat().st_size for rel in shipped}
    assert sum(sizes.values()) < 1_000_000, sum(sizes.values())
    for rel, size in sizes.items():
        if rel.suffix == ".png":
            assert size < 100_000, (rel, size)
    assert sum(p.stat().st_size for p in GOLDEN.glob("*.png")) < 500_000
    assert Path("models/teapot.patch") in shipped
    assert not [rel for rel in shipped if rel.suffix in (".3d", ".obj")]
    page = GALLERY_PAGE.read_text(encoding="utf-8")
    for name in SCENES:
        first = (EXAMPLES / f"{name}.xml").read_text(encoding="utf-8")[:2000]
        assert re.search(r"Example \d+: ", first), f"{name}: no 'Example N: ...' title"
        assert f"examples/{name}.png" in page, f"docs/examples.md does not show {name}"
        assert f"vkengine models {name}.xml" in page, name
        time, options = VIEWS.get(name, (0.0, {}))
        if time:
            assert f"{name}.xml -o {name}.png --time {time:g}" in page, name
        if options.get("paths"):
            assert f"--time {time:g} --paths" in page, name


# -- vkengine examples ----------------------------------------------------------------------

def test_examples_command_copies_the_scenes_but_not_the_models(tmp_path: Path, capsys
                                                              ) -> None:
    dest = tmp_path / "mine"
    assert examples_cmd.main([str(dest)]) == 0
    out, err = capsys.readouterr()
    assert err == ""
    assert sorted(p.stem for p in dest.glob("*.xml")) == SCENES
    assert (dest / "models" / "teapot.patch").is_file()
    assert (dest / "textures" / "uv_grid.png").is_file()
    assert not list(dest.glob("models/*.3d")) and not list(dest.glob("models/*.obj"))
    assert not list(dest.rglob("__pycache__"))
    assert f"cd {dest}" in out and "vkengine models 01_primitives.xml" in out
    assert re.search(r"01_primitives.xml +the generator's primitives\n", out), out


def test_examples_command_default_folder_and_an_empty_one(tmp_path: Path, monkeypatch,
                                                          capsys) -> None:
    monkeypatch.chdir(tmp_path)
    assert examples_cmd.main([]) == 0
    assert (tmp_path / examples_cmd.DEFAULT_DIR / "01_primitives.xml").is_file()
    (tmp_path / "empty").mkdir()
    assert examples_cmd.main(["empty"]) == 0
    assert (tmp_path / "empty" / "07_teapot.xml").is_file()
    capsys.readouterr()


def test_examples_command_refuses_a_folder_that_is_not_empty(tmp_path: Path, capsys) -> None:
    dest = tmp_path / "busy"
    dest.mkdir()
    (dest / "notes.txt").write_text("mine\n")
    assert examples_cmd.main([str(dest)]) == 1
    out, err = capsys.readouterr()
    assert out == "" and len(err.splitlines()) == 1
    assert err.startswith("vkengine examples: ") and "not empty" in err
    assert sorted(p.name for p in dest.iterdir()) == ["notes.txt"]

    file = tmp_path / "a_file"
    file.write_text("x")
    assert examples_cmd.main([str(file)]) == 1
    err = capsys.readouterr().err
    assert len(err.splitlines()) == 1 and "not a folder" in err


def test_examples_command_makes_no_missing_parent(tmp_path: Path, capsys) -> None:
    """The output-folder rule of every command: DIR is made, its parents are not."""
    dest = tmp_path / "missing" / "ex"
    assert examples_cmd.main([str(dest)]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "parent folder" in err[0] and "does not exist" in err[0], err
    assert not (tmp_path / "missing").exists()


def test_examples_command_usage_error_is_one_line(capsys) -> None:
    with pytest.raises(SystemExit) as exc:
        examples_cmd.main(["a", "b"])
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert len(err.splitlines()) == 1 and err.startswith("vkengine examples: error: ")


def test_examples_command_makes_the_models(tmp_path: Path, capsys) -> None:
    dest = tmp_path / "ready"
    assert examples_cmd.main([str(dest), "--make-models"]) == 0
    out, err = capsys.readouterr()
    assert err == "" and "the models are made already" in out
    for name in SCENES:
        scene = dest / f"{name}.xml"
        for model in model_commands(scene):
            assert model.is_file(), model


def test_examples_module_runs_as_a_program(tmp_path: Path) -> None:
    dest = tmp_path / "from_python_m"
    proc = subprocess.run([sys.executable, "-m", "vkengine.commands.examples", str(dest)],
                          capture_output=True, text=True, timeout=120, cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert proc.stderr == "" and "next:" in proc.stdout
    assert (dest / "10_solar_system.xml").is_file()
    proc = subprocess.run([sys.executable, "-m", "vkengine.commands.examples", str(dest)],
                          capture_output=True, text=True, timeout=120, cwd=tmp_path)
    assert proc.returncode == 1 and len(proc.stderr.splitlines()) == 1
