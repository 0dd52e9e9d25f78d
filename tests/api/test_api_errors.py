"""Every documented function of the Python API (docs/python-api.md) raises the engine's
own errors, in one short line, for what a caller may pass, and takes paths as ``open()``
does: str, bytes, ``os.PathLike`` (issue 32 §15). Before, a time of 10**400 was an
OverflowError, a NUL byte in a path a ValueError, a bytes path to write_image a TypeError.
"""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
from collections.abc import Callable
from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest
from conftest import ROOT
from helpers.scenes import colour, model, scene_file
from PIL import Image

import vkengine
from vkengine.api import check_image_size
from vkengine.errors import EngineError

pytestmark = pytest.mark.cpu

LIGHT = '<light type="directional" dirx="0" diry="0" dirz="1"/>'
PIXELS = np.full((4, 6, 3), 200, np.uint8)
HUGE = 10**400


class Bytes(os.PathLike):
    """An ``os.PathLike`` whose ``__fspath__`` gives bytes (``open()`` takes it)."""

    def __init__(self, path: bytes) -> None:
        self.path = path

    def __fspath__(self) -> bytes:   # type: ignore[override]
        return self.path


@pytest.fixture
def scene(tmp_path: Path) -> Path:
    return scene_file(tmp_path, model("sphere.3d", colour(diffuse="255 255 255")), LIGHT,
                      size=16)


def assert_one_line(err: pytest.ExceptionInfo[EngineError], *parts: str) -> None:
    text = str(err.value)
    assert "\n" not in text and "\r" not in text and "\0" not in text, text
    assert len(text) < 200, text
    for part in parts:
        assert part in text, text


# The calls refused before any Vulkan: (what, call taking the scene path, words of it).
CASES: list[tuple[str, Callable[[Path], object], tuple[str, ...]]] = [
    ("time 10**400", lambda s: vkengine.render(s, time=HUGE),
     ("time must be a finite number", "401 digits")),
    ("time -10**400", lambda s: vkengine.render(s, time=-HUGE), ("401 digits",)),
    ("time Fraction", lambda s: vkengine.render(s, time=Fraction(HUGE, 3)), ("time",)),
    ("time in frames()", lambda s: vkengine.Renderer().frames(s, [0.0, HUGE]), ("time",)),
    ("times not iterable", lambda s: vkengine.Renderer().frames(s, 5),
     ("times must be an iterable", "int")),
    ("times None", lambda s: vkengine.Renderer().frames(s, None), ("NoneType",)),
    ("unknown option", lambda s: vkengine.Renderer().frames(s, [0.0], colour=1),
     ("unknown option 'colour'", "axes")),
    ("size 10**400", lambda s: vkengine.render(s, size=(HUGE, 2)),
     ("size (an integer of 401 digits, 2)", "larger than any device renders")),
    ("size -10**400", lambda s: vkengine.Renderer().render(s, size=(2, -HUGE)),
     ("size (2, an integer of 401 digits)", "at least 1")),
    ("samples 10**400", lambda s: vkengine.render(s, samples=HUGE), ("samples",)),
    ("samples 65", lambda s: vkengine.render(s, samples=65), ("at most 64",)),
    ("device 10**400", lambda s: vkengine.Renderer(device=HUGE), ("device", "401 digits")),
    ("device object", lambda s: vkengine.Renderer(device=object()), ("device must be",)),
    ("scene with NUL", lambda s: vkengine.render(str(s) + "\0x"), ("NUL byte",)),
    ("bytes scene with NUL", lambda s: vkengine.render(b"a\0b.xml"), ("NUL byte",)),
    ("PathLike scene with NUL", lambda s: vkengine.Renderer().render(Path("a\0b")),
     ("NUL byte",)),
    ("scene an int", lambda s: vkengine.render(3), ("scene must be a path",)),
    ("write_image NUL", lambda s: vkengine.write_image(s.parent / "a\0.png", PIXELS),
     ("NUL byte",)),
    ("write_image bytes NUL", lambda s: vkengine.write_image(b"a\0.png", PIXELS),
     ("NUL byte",)),
    ("write_image an int", lambda s: vkengine.write_image(3, PIXELS),
     ("must be a path (str, bytes or os.PathLike)", "int")),
    ("write_image None", lambda s: vkengine.write_image(None, PIXELS), ("NoneType",)),
    ("write_png NUL", lambda s: vkengine.write_png("x\0.png", PIXELS), ("NUL byte",)),
    ("check_image_size 10**400", lambda s: check_image_size("x.webp", HUGE, 2),
     ("x.webp", "401 digits")),
    ("check_image_size bytes", lambda s: check_image_size(b"x.webp", 20000, 2),
     ("x.webp: WebP images are at most 16383", "20000x2")),
]


@pytest.mark.parametrize(("what", "call", "parts"), CASES, ids=[c[0] for c in CASES])
def test_the_api_refuses_in_one_short_line(scene: Path, what: str,
                                           call: Callable[[Path], object],
                                           parts: tuple[str, ...]) -> None:
    with pytest.raises(EngineError) as err:
        call(scene)
    assert_one_line(err, *parts)


@pytest.mark.vulkan
def test_render_takes_every_path_open_takes(scene: Path) -> None:
    with vkengine.Renderer() as r:
        want = r.render(scene)
        for path in (str(scene), os.fsencode(scene), Bytes(os.fsencode(scene))):
            assert (r.render(path) == want).all(), type(path)
            assert all((f == want).all() for f in r.frames(path, [0.0]))
    assert (vkengine.render(os.fsencode(scene)) == want).all()


@pytest.mark.parametrize("kind", ["str", "bytes", "Path", "bytes PathLike"])
def test_write_image_takes_every_path_open_takes(tmp_path: Path, kind: str) -> None:
    target = tmp_path / "sub" / "out.png"
    path: object = {"str": str(target), "bytes": os.fsencode(target), "Path": target,
                    "bytes PathLike": Bytes(os.fsencode(target))}[kind]
    for write in (vkengine.write_image, vkengine.write_png):
        target.unlink(missing_ok=True)
        assert write(path, PIXELS) == target   # type: ignore[arg-type]
        assert np.array_equal(np.asarray(Image.open(target)), PIXELS)
    assert check_image_size(path, 10, 10) is None   # type: ignore[arg-type]


# -- python -X dev: no ResourceWarning ------------------------------------------------------

DEV_MODE = """
    import gc, shutil, sys
    from pathlib import Path
    import numpy as np, vkengine
    from vkengine.api import write_gif
    scene, tmp = Path(sys.argv[1]), Path(sys.argv[2])
    (tmp / "nomodel.xml").write_text("<world><group><models><model file='no.3d'/>"
                                     "</models></group></world>")
    (tmp / "broken.3d").write_text("3\\n1 2\\n")
    (tmp / "broken.xml").write_text("<world><group><models><model file='broken.3d'/>"
                                    "</models></group></world>")
    (tmp / "bad.png").write_bytes(b"\\x89PNG\\r\\n\\x1a\\nxxxx")
    (tmp / "badtex.xml").write_text(
        "<world><lights><light type='point' posx='0' posy='1' posz='2'/></lights><group>"
        "<models><model file='sphere.3d'><texture file='bad.png'/></model></models>"
        "</group></world>")
    shutil.copy(scene.parent / "sphere.3d", tmp / "sphere.3d")
    def refused(call):
        try:
            call()
        except vkengine.EngineError:
            return
        raise AssertionError("not refused")
    with vkengine.Renderer() as r:
        r.render(scene)
        list(r.frames(scene, [0.0, 1.0]))
        it = r.frames(scene, [0.0, 1.0, 2.0])
        next(it)
        del it                                  # dropped unfinished
        for bad in ("nomodel.xml", "broken.xml", "badtex.xml", "none.xml"):
            refused(lambda: r.render(tmp / bad))
        r.cache_info(), r.device_name
    vkengine.render(scene, size=(8, 8))
    for _ in range(3):
        vkengine.Renderer().render(scene, size=(8, 8))   # dropped without close()
    px = np.zeros((8, 8, 4), np.uint8)
    for ext in ("png", "jpg", "bmp", "tif", "webp", "gif"):
        vkengine.write_image(tmp / f"o.{ext}", px)
    write_gif(tmp / "a.gif", [px, px], 10)
    refused(lambda: vkengine.write_image(tmp / "o.xyz", px))
    refused(lambda: vkengine.write_image(tmp / "o.png" / "x.png", px))
    refused(lambda: vkengine.render(tmp / "broken.xml"))
    gc.collect()
    print("done")
"""


@pytest.mark.vulkan   # in a subprocess, which the marking rule does not see
def test_python_dev_mode_sees_no_resource_warning(scene: Path, tmp_path: Path) -> None:
    """The API's calls, its refusals and dropped objects under ``python -X dev`` with
    ResourceWarning an error: no unclosed file, socket or subprocess anywhere."""
    work = tmp_path / "work"
    work.mkdir()
    done = subprocess.run([sys.executable, "-X", "dev", "-W", "error::ResourceWarning", "-c",
                           textwrap.dedent(DEV_MODE), str(scene), str(work)],
                          capture_output=True, text=True, timeout=300, cwd=ROOT)
    assert done.returncode == 0 and done.stdout.strip() == "done", done.stderr[-3000:]
    assert "ResourceWarning" not in done.stderr and "Exception ignored" not in done.stderr, \
        done.stderr[-3000:]
