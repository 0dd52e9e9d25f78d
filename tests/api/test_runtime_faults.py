"""Runtime hardening: a Renderer closed under an open frames() iterator or used from two
threads, denormal frame rates, the image formats' size limits, a broken driver manifest,
``ulimit -f`` and an unusable HOME. Crash-prone cases run in a subprocess, so that an abort
fails the test instead of killing pytest."""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest
from conftest import ROOT
from helpers.scenes import colour, model, scene_file

import vkengine
from vkengine.errors import EngineError

pytestmark = pytest.mark.vulkan

LIGHT = '<light type="directional" dirx="0" diry="0" dirz="1"/>'
VKENGINE = [sys.executable, "-W", "error::RuntimeWarning", "-m", "vkengine"]


def lit(tmp: Path, size: int = 64) -> Path:
    return scene_file(tmp, model("sphere.3d", colour(diffuse="255 255 255")), LIGHT, size=size)


def run_py(code: str, *args: str, env: dict | None = None, timeout: float = 120,
           then: str = "") -> subprocess.CompletedProcess:
    code = textwrap.dedent(code) + then
    return subprocess.run([sys.executable, "-W", "error", "-c", code, *args],
                          capture_output=True, text=True, timeout=timeout, cwd=ROOT,
                          env={**os.environ, **(env or {})})


def run_cli(*args: str, env: dict | None = None, cwd: Path | None = None
            ) -> subprocess.CompletedProcess:
    return subprocess.run([*VKENGINE, *args], capture_output=True, text=True, timeout=120,
                          env={**os.environ, **(env or {})}, cwd=cwd)


def one_line(text: str) -> str:
    assert text.count("\n") == 1 and "Traceback" not in text and "validation" not in text, text
    return text.strip()


# -- 1. Renderer.close() under an open iterator; one Renderer, two threads ----------------

# Ends with exit 0 only if nothing aborted and the validation layer stayed silent.
VALIDATION_SILENT = """
from vkengine.gpu.instance import validation_log
assert not validation_log.messages, validation_log.messages
print("ok")
"""


def test_close_ends_an_open_frames_iterator_cleanly(tmp_path: Path) -> None:
    done = run_py("""
        import sys, vkengine
        r = vkengine.Renderer()
        it = r.frames(sys.argv[1], [0.0, 0.5, 1.0])
        first = next(it)
        r.close()
        try:
            next(it)
        except vkengine.EngineError as exc:
            assert "closed" in str(exc) and "\\n" not in str(exc), exc
        else:
            raise AssertionError("next() after close() gave a frame")
        unstarted = vkengine.Renderer()
        it2 = unstarted.frames(sys.argv[1], [0.0])
        unstarted.close()
        try:
            next(it2)
        except vkengine.EngineError:
            pass
        # The Renderer works again after close(): a new context.
        assert r.render(sys.argv[1]).shape == first.shape
        r.close()
        """, str(lit(tmp_path)), then=VALIDATION_SILENT)
    assert done.returncode == 0 and done.stdout.strip() == "ok", (done.returncode, done.stderr)
    assert done.stderr == ""


def test_one_renderer_from_two_threads_is_serialised(tmp_path: Path) -> None:
    done = run_py("""
        import sys, threading, vkengine
        r = vkengine.Renderer()
        r.render(sys.argv[1])
        errors, ref = [], r.render(sys.argv[1], time=0.25)
        def work():
            try:
                for k in range(15):
                    assert (r.render(sys.argv[1], time=0.25) == ref).all()
                    for _ in r.frames(sys.argv[1], [0.25, 0.5]):
                        pass
            except BaseException as exc:
                errors.append(exc)
        threads = [threading.Thread(target=work) for _ in range(3)]
        for t in threads: t.start()
        for t in threads: t.join()
        assert not errors, errors
        r.close()
        """, str(lit(tmp_path)), timeout=300, then=VALIDATION_SILENT)
    assert done.returncode == 0 and done.stdout.strip() == "ok", (done.returncode, done.stderr)
    assert done.stderr == ""


# -- 2. denormal frame rates -----------------------------------------------------------------

@pytest.mark.parametrize("fps", ["5e-324", "1e-300", "1e-5"])
def test_a_frame_rate_whose_frame_time_is_absurd_is_refused(tmp_path: Path, fps: str) -> None:
    scene = lit(tmp_path)
    for out in ("x.png", "x.gif"):
        done = run_cli(str(scene), "-o", str(tmp_path / out), "--frames", "2", "--fps", fps)
        assert done.returncode == 2, done.stderr
        line = one_line(done.stderr)
        assert "--fps" in line and "frame time" in line, line
    assert sorted(p.name for p in tmp_path.iterdir() if p.suffix in (".png", ".gif")) == []


def test_check_fps_checks_the_frame_time() -> None:
    from vkengine.frame_rate import check_fps

    assert check_fps(30) == 30.0
    for bad in (5e-324, 0.0, -1.0, float("inf"), float("nan"), 1e-9, "30", True):
        with pytest.raises(EngineError):
            check_fps(bad)


# -- 3. the formats' size limits -------------------------------------------------------------

@pytest.mark.parametrize(("name", "width", "height", "text"), [
    ("x.webp", 20000, 100, "x.webp: WebP images are at most 16383 pixels a side; 20000x100"),
    ("x.webp", 16384, 10, "16384x10"),
    ("x.gif", 10, 70000, "x.gif: GIF images are at most 65535 pixels a side; 10x70000"),
    ("x.jpg", 65501, 2, "x.jpg: JPEG images are at most 65500 pixels a side; 65501x2"),
])
def test_check_image_size_names_the_format_limit(name: str, width: int, height: int,
                                                  text: str) -> None:
    from vkengine.io import check_image_size

    with pytest.raises(EngineError, match="asked") as err:
        check_image_size(name, width, height)
    assert text in str(err.value) and "\n" not in str(err.value)


def test_check_image_size_accepts_what_fits() -> None:
    from vkengine.io import check_image_size

    for name in ("a.webp", "a.png", "a.gif", "a.jpg", "a.bmp", "a.tif", "a.mp4"):
        check_image_size(name, 16383, 16383)
    check_image_size("a.png", 70000, 70000)


@pytest.mark.parametrize(("name", "shape"), [("w.webp", (2, 16384, 3)),
                                             ("g.gif", (65536, 1, 3)),
                                             ("j.jpg", (1, 65501, 3))])
def test_write_image_refuses_a_size_its_format_cannot_hold(tmp_path: Path, name: str,
                                                           shape: tuple) -> None:
    out = tmp_path / name
    out.write_bytes(b"old")
    with pytest.raises(EngineError, match="pixels a side") as err:
        vkengine.write_image(out, np.zeros(shape, np.uint8))
    assert "\n" not in str(err.value)
    assert out.read_bytes() == b"old" and sorted(tmp_path.iterdir()) == [out]


def test_cli_refuses_a_webp_wider_than_webp_allows_before_rendering(tmp_path: Path) -> None:
    scene = lit(tmp_path)
    out = tmp_path / "wide.webp"
    out.write_bytes(b"old")
    done = run_cli(str(scene), "-o", str(out), "--size", "16384x8")
    assert done.returncode == 1
    assert one_line(done.stderr) == (f"vkengine: {out}: WebP images are at most 16383 pixels "
                                     "a side; 16384x8 asked")
    assert out.read_bytes() == b"old"


# -- 4. a broken driver manifest -------------------------------------------------------------

@pytest.fixture(params=["garbage", "no-library", "missing"])
def bad_icd(request: pytest.FixtureRequest, tmp_path: Path) -> Path:
    path = tmp_path / "bad.json"
    if request.param == "garbage":
        path.write_text("this is not json")
    elif request.param == "no-library":
        path.write_text('{"file_format_version": "1.0.0", "ICD": {"library_path": '
                        '"/nonexistent/libvulkan_x.so", "api_version": "1.3.0"}}')
    return path


def test_a_broken_driver_manifest_is_one_line_everywhere(tmp_path: Path, bad_icd: Path) -> None:
    scene = lit(tmp_path)
    env = {"VK_DRIVER_FILES": str(bad_icd)}
    render = run_cli(str(scene), "-o", str(tmp_path / "x.png"), env=env)
    reference = vkengine.write_image(tmp_path / "ref.png", np.zeros((64, 64, 3), np.uint8))
    compare = run_cli("compare", str(scene), str(reference), env=env)
    api = run_py("""
        import sys, vkengine
        try:
            vkengine.render(sys.argv[1])
        except vkengine.EngineError as exc:
            print(exc)
        """, str(scene), env=env)
    for done in (render, compare):
        assert done.returncode in (1, 2), done.stderr
        line = one_line(done.stderr)
        assert f"from VK_DRIVER_FILES={bad_icd} (" in line, line
        assert "VkError" not in line and "scene size" not in line, line
    assert api.returncode == 0 and api.stderr == "", api.stderr
    assert f"VK_DRIVER_FILES={bad_icd}" in api.stdout
    assert not (tmp_path / "x.png").exists()


def test_driver_setting_names_the_variable_and_its_files(tmp_path: Path) -> None:
    from vkengine.gpu.driver import driver_setting

    missing = tmp_path / "none.json"
    text = driver_setting({"VK_DRIVER_FILES": str(missing)})
    assert text == f"VK_DRIVER_FILES={missing} (no such file)"


# -- 5. ulimit -f ----------------------------------------------------------------------------

def test_ulimit_f_renders_or_is_one_line(tmp_path: Path) -> None:
    scene = lit(tmp_path, size=200)
    cmd = [*VKENGINE, str(scene), "-o", "x.png"]
    line = " ".join(f"'{c}'" for c in cmd)
    ok = subprocess.run(["bash", "-c", f"ulimit -f 100; {line}"], capture_output=True,
                        text=True, timeout=120, cwd=tmp_path)
    assert ok.returncode == 0, (ok.returncode, ok.stderr)
    assert ok.stderr == "" and (tmp_path / "x.png").stat().st_size > 1024
    old = (tmp_path / "x.png").read_bytes()
    small = subprocess.run(["bash", "-c", f"ulimit -f 1; {line}"], capture_output=True,
                           text=True, timeout=120, cwd=tmp_path)
    assert small.returncode == 1, (small.returncode, small.stderr)
    assert one_line(small.stderr) == "vkengine: x.png: the file size limit (ulimit -f) was reached"
    assert (tmp_path / "x.png").read_bytes() == old
    assert sorted(p.name for p in tmp_path.iterdir() if p.name.startswith((".x", "x"))) == [
        "x.png"]


def test_ulimit_f_with_only_a_memory_file_lavapipe_is_one_line(tmp_path: Path) -> None:
    """Where the only lavapipe is Mesa 24 or later (its device memory in a memfd), as on a
    machine without Debian 12's own: a file size limit below the memory a render needs is
    one line and exit 1 (it was SIGBUS, exit 135, nothing printed), and one above it
    renders with blocks sized to fit. The system's lavapipe is hidden from the driver
    choice to make that machine here."""
    scene = lit(tmp_path, size=200)
    code = ("import sys; import vkengine.gpu.driver as d; "
            "d.system_lavapipe = lambda *a, **k: False; "
            "from vkengine.commands.cli import main; sys.exit(main(sys.argv[1:]))")
    for limit, status in (("100", 1), ("60000", 0)):   # KiB: under and over one 1 MiB block
        line = " ".join(f"'{c}'" for c in [sys.executable, "-c", code, str(scene), "-o",
                                           f"x{limit}.png"])
        done = subprocess.run(["bash", "-c", f"ulimit -f {limit}; {line}"], text=True,
                              capture_output=True, timeout=120, cwd=tmp_path)
        assert done.returncode == status, (limit, done.returncode, done.stderr)
        if status:
            assert "the file size limit (ulimit -f) of 100 KiB is below" in one_line(
                done.stderr), done.stderr
            assert "lavapipe (Mesa" in done.stderr and "ulimit -f unlimited" in done.stderr
            assert not (tmp_path / f"x{limit}.png").exists()
        else:
            assert done.stderr == "" and (tmp_path / f"x{limit}.png").stat().st_size > 1024


def test_only_a_memory_file_lavapipe_under_a_limit_gets_a_file_limit() -> None:
    import resource

    from vkengine.gpu.driver import LLVMPIPE_DRIVER_ID, file_limit_for

    inf = resource.RLIM_INFINITY
    limit = file_limit_for(LLVMPIPE_DRIVER_ID, "Mesa 25.0.7-2~bpo12+1 (LLVM 15.0.6)", 4096)
    assert limit is not None and limit.size == 4096 and limit.driver == "lavapipe (Mesa 25.0)"
    assert file_limit_for(LLVMPIPE_DRIVER_ID, "Mesa 22.3.6 (LLVM 15.0.6)", 4096) is None
    assert file_limit_for(LLVMPIPE_DRIVER_ID, "Mesa 25.0.7", inf) is None
    assert file_limit_for(4, "Mesa 25.0.7", 4096) is None   # another driver (NVIDIA's id)
    with pytest.raises(EngineError, match=r"^the file size limit \(ulimit -f\) of 4 KiB is "
                       r"below the 5 KiB of GPU memory"):
        limit.check(4097)
    limit.check(4096)


# -- 6. HOME set to a file -------------------------------------------------------------------

def test_home_that_is_a_file_gives_no_driver_cache_lines(tmp_path: Path) -> None:
    scene = lit(tmp_path)
    home = tmp_path / "home"
    home.write_text("a file, not a folder")
    env = {"HOME": str(home)}
    for var in ("XDG_CACHE_HOME", "MESA_SHADER_CACHE_DIR", "MESA_SHADER_CACHE_DISABLE"):
        env[var] = ""
    env = {k: v for k, v in {**os.environ, **env}.items() if v != ""}
    done = subprocess.run([*VKENGINE, str(scene), "-o", str(tmp_path / "x.png")],
                          capture_output=True, text=True, timeout=120, env=env)
    assert done.returncode == 0, done.stderr
    assert done.stderr == ""


def test_driver_cache_setting(tmp_path: Path) -> None:
    from vkengine.gpu.driver import tune_cache

    home = tmp_path / "home"
    home.write_text("")
    env = {"HOME": str(home)}
    tune_cache(env, file_size_limited=False)
    assert env["MESA_SHADER_CACHE_DISABLE"] == "true"
    env = {"HOME": str(tmp_path)}
    tune_cache(env, file_size_limited=False)
    assert "MESA_SHADER_CACHE_DISABLE" not in env
    tune_cache(env, file_size_limited=True)
    assert env["MESA_SHADER_CACHE_DISABLE"] == "true"
    env = {"HOME": str(home), "MESA_SHADER_CACHE_DIR": str(tmp_path)}
    tune_cache(env, file_size_limited=False)   # the user's own choice is kept
    assert "MESA_SHADER_CACHE_DISABLE" not in env
