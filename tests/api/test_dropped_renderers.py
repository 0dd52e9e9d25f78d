"""Renderers dropped without ``close()`` are freed (issue 32 §16): their finalizer
(``weakref.finalize``, not ``__del__``) destroys the context, so a process that makes
thousands keeps its memory, open files and threads flat; and running out of file
descriptors says so (it said "reinstall vkengine").

Before, 100 dropped Renderers held 1.37 GB, 106 open files and 602 threads (about 2.6 MB,
one descriptor and six threads each, measured with benchmarks/bench_soak.py's loop).
The full soak, 2,000 Renderers, is benchmarks/bench_soak.py (minutes on lavapipe with the
validation layer); the test runs the same loop for 100.
"""

from __future__ import annotations

import gc
import json
import subprocess
import sys
import textwrap
import weakref
from pathlib import Path

import pytest
from conftest import ROOT
from helpers.scenes import colour, model, scene_file

import vkengine

pytestmark = pytest.mark.cpu

LIGHT = '<light type="directional" dirx="0" diry="0" dirz="1"/>'


def lit(tmp: Path) -> Path:
    return scene_file(tmp, model("sphere.3d", colour(diffuse="255 255 255")), LIGHT, size=32)


@pytest.mark.vulkan
def test_a_dropped_renderer_destroys_its_context_at_once(tmp_path: Path) -> None:
    scene = lit(tmp_path)
    r = vkengine.Renderer()
    first = r.render(scene)
    ctx = r.context
    gone = weakref.ref(r)
    del r             # no gc.collect(): the last reference going is enough
    assert gone() is None
    assert ctx.device is None and ctx.instance is None
    assert (vkengine.render(scene) == first).all()


@pytest.mark.vulkan
def test_an_open_iterator_keeps_its_renderer_until_it_goes(tmp_path: Path) -> None:
    scene = lit(tmp_path)
    r = vkengine.Renderer()
    it = r.frames(scene, [0.0, 0.5, 1.0])
    first = next(it)
    ctx = r.context
    del r
    assert ctx.device is not None          # the iterator still draws with it
    assert next(it).shape == first.shape
    del it
    assert ctx.device is None


@pytest.mark.vulkan
def test_a_renderer_in_a_reference_cycle_is_freed_by_the_collector(tmp_path: Path) -> None:
    scene = lit(tmp_path)
    r = vkengine.Renderer()
    r.render(scene)
    ctx = r.context
    r.me = r   # type: ignore[attr-defined]
    del r
    assert ctx.device is not None
    gc.collect()
    assert ctx.device is None


@pytest.mark.vulkan
def test_the_finalizer_frees_what_close_would_and_close_still_works(tmp_path: Path) -> None:
    """close() then dropping: the finalizer finds nothing left; a Renderer used again
    after close() gets its new context freed by the finalizer too."""
    scene = lit(tmp_path)
    r = vkengine.Renderer()
    r.render(scene)
    r.close()
    r.render(scene)
    ctx = r.context
    del r
    assert ctx.device is None


@pytest.mark.vulkan   # in a subprocess, which the marking rule does not see
def test_a_soak_of_dropped_renderers_keeps_memory_files_and_threads_flat() -> None:
    """benchmarks/bench_soak.py for 100 dropped Renderers (each with a context and one
    render), measured from the 30th on: the descriptors and threads are what they were,
    and the resident set grows by under 0.1 MiB a Renderer (a leak was 2.6 MiB each)."""
    done = subprocess.run([sys.executable, str(ROOT / "benchmarks" / "bench_soak.py"),
                           "--count", "100", "--warm-up", "30", "--json"],
                          capture_output=True, text=True, timeout=600, cwd=ROOT)
    assert done.returncode == 0, done.stderr[-3000:]
    assert "validation" not in done.stderr, done.stderr[-3000:]
    result = json.loads(done.stdout)
    assert result["fds"][0] == result["fds"][1], result["rows"]
    assert result["threads"][0] == result["threads"][1], result["rows"]
    assert result["rss_growth_mib"] < 0.1 * (100 - 30), result["rows"]


AT_EXIT = """
    import sys, vkengine
    r = vkengine.Renderer()
    r.render(sys.argv[1])
    # Context.destroy flushes this queue: the last push runs first, before the device goes.
    r.context.deletions.push(lambda: print("context destroyed", flush=True))
    print("exiting", flush=True)
"""


@pytest.mark.vulkan
def test_a_renderer_alive_at_exit_is_destroyed_at_exit(tmp_path: Path) -> None:
    done = subprocess.run([sys.executable, "-c", textwrap.dedent(AT_EXIT),
                           str(lit(tmp_path))], capture_output=True, text=True,
                          timeout=120, cwd=ROOT)
    assert done.returncode == 0, done.stderr[-3000:]
    assert done.stdout.splitlines() == ["exiting", "context destroyed"], done.stdout
    assert done.stderr == "", done.stderr[-3000:]


RUN_OUT = """
    import resource, sys, vkengine
    limit = int(sys.argv[2])
    resource.setrlimit(resource.RLIMIT_NOFILE, (limit, limit))
    dropped = [vkengine.Renderer().render(sys.argv[1]).shape for _ in range(2 * limit)]
    print("dropped", len(dropped), flush=True)
    kept = []
    try:
        for i in range(2 * limit):
            kept.append(vkengine.Renderer())
            kept[-1].render(sys.argv[1])
    except vkengine.EngineError as exc:
        print(exc)
"""


@pytest.mark.vulkan
def test_running_out_of_descriptors_says_so(tmp_path: Path) -> None:
    """Under ``ulimit -n 12``: 24 Renderers dropped one after another are fine (each
    frees its files); kept, they run out, and the error says that the process has too many
    open files, not to reinstall vkengine."""
    done = subprocess.run([sys.executable, "-c", textwrap.dedent(RUN_OUT), str(lit(tmp_path)),
                           "12"], capture_output=True, text=True, timeout=300, cwd=ROOT)
    assert done.returncode == 0, done.stderr[-3000:]
    lines = done.stdout.splitlines()
    assert lines[0] == "dropped 24", lines
    assert len(lines) == 2, lines
    # Where the limit is hit depends on what the process has open: a shader (the engine's
    # line, below) or a model file (the reader's "Too many open files").
    assert "too many open files" in lines[1].lower(), lines
    assert "reinstall" not in lines[1], lines
    assert "validation" not in done.stderr, done.stderr[-3000:]


@pytest.mark.vulkan
def test_finalizers_not_del(tmp_path: Path) -> None:
    """A finalizer, not ``__del__`` (which runs in any state, at any time, even while the
    interpreter shuts down): the Renderer and its frames() iterators have none."""
    r = vkengine.Renderer()
    it = r.frames(lit(tmp_path), [])   # no target is made before the first next()
    assert "__del__" not in vars(type(r)) and "__del__" not in vars(type(it))
    assert list(it) == []
    r.close()


def test_a_shader_that_cannot_be_opened_for_want_of_descriptors_says_so(
        monkeypatch: pytest.MonkeyPatch) -> None:
    """It said "reinstall vkengine": the shader is there, the process has too many files."""
    import errno
    import resource

    from vkengine.errors import EngineError
    from vkengine.gpu.pipeline import load_shader

    def emfile(self: Path) -> bytes:
        raise OSError(errno.EMFILE, "Too many open files", str(self))

    monkeypatch.setattr(Path, "read_bytes", emfile)
    with pytest.raises(EngineError) as err:
        load_shader(None, "flat.vert.spv")   # type: ignore[arg-type]  (fails before the GPU)
    soft = resource.getrlimit(resource.RLIMIT_NOFILE)[0]
    text = str(err.value)
    assert text.startswith("cannot open flat.vert.spv: this process has too many open files")
    assert "ulimit -n" in text and "Renderer.close()" in text and "reinstall" not in text
    if soft != resource.RLIM_INFINITY:
        assert f"is {soft:,}" in text, text
