"""Ctrl-C in ``Renderer.frames()`` (issue 32 §10): an interrupt anywhere leaves the device
idle and everything freed, in order, with the validation layer silent.

It used to give "fence destroyed in use" and "command buffer freed in use" and then a
segmentation fault (lavapipe running a freed command buffer): every time for a
``KeyboardInterrupt`` raised at the fence wait, about one run in six for a real SIGINT.

* forced: ``KeyboardInterrupt`` raised by hand at the frame loop's fence waits, and at
  evenly spaced lines of a whole ``frames()`` run (set-up, drawing, waiting, tear-down),
  everywhere a real signal could land (not inside ``interrupts.uninterrupted()``, where
  the engine holds a signal back);
* real: SIGINT sent to a process at random moments of a frames() loop, many times, and
  by a parent to a script that does not catch it. Crash-prone, so in subprocesses.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import threading
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from types import FrameType

import pytest
from conftest import ROOT
from helpers.scenes import colour, model, scene_file

import vkengine
from vkengine import interrupts

pytestmark = pytest.mark.cpu

LIGHT = '<light type="directional" dirx="0" diry="0" dirz="1"/>'
TIMES = [0.0, 0.25, 0.5]


def lit(tmp: Path, size: int = 96) -> Path:
    return scene_file(tmp, model("sphere.3d", colour(diffuse="255 255 255")), LIGHT, size=size)


def live(r: vkengine.Renderer) -> tuple[int, int, int]:
    """(buffers, bytes, images) alive on the Renderer's device."""
    t = r.context.tally
    return t.buffers, t.buffer_bytes, t.images


def assert_layer_silent(where: str) -> None:
    from vkengine.gpu.instance import validation_log

    messages = list(validation_log.messages)
    validation_log.clear()
    assert not messages, f"{where}: {messages}"


# -- the pieces -----------------------------------------------------------------------------

@pytest.fixture(autouse=True)
def sigint() -> Iterator[None]:
    """Python's own SIGINT handler for each test (pytest run where SIGINT is ignored, under
    nohup say, inherits SIG_IGN, and the engine then holds nothing back), the one before
    put back after."""
    before = signal.signal(signal.SIGINT, signal.default_int_handler)
    yield
    signal.signal(signal.SIGINT, before)


def test_uninterrupted_holds_sigint_back_until_the_block_ends() -> None:
    seen: list[str] = []
    with pytest.raises(KeyboardInterrupt), interrupts.uninterrupted():
        with interrupts.uninterrupted():   # nested: the outer one hands it on
            os.kill(os.getpid(), signal.SIGINT)
            time.sleep(0.05)
            seen.append("inner done")
        seen.append("outer done")
    assert seen == ["inner done", "outer done"]
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler
    assert not interrupts.active()


def test_uninterrupted_is_plain_outside_the_main_thread() -> None:
    got: list[bool] = []

    def work() -> None:
        with interrupts.uninterrupted():
            got.append(interrupts.active())

    t = threading.Thread(target=work)
    t.start()
    t.join()
    assert got == [False]
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler


# -- forced: KeyboardInterrupt raised by hand ------------------------------------------------

@pytest.mark.vulkan
@pytest.mark.parametrize("nth", [1, 2, 3])
def test_an_interrupt_at_the_fence_wait_frees_everything_in_order(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch, nth: int) -> None:
    """The wait for the ``nth`` frame raises before it waits: the frame is still on the
    GPU, and the target must wait for it before it frees its fence and command buffer."""
    from vkengine.gpu import sync

    scene = lit(tmp_path)
    with vkengine.Renderer() as r:
        first = r.render(scene)
        before = live(r)
        wait, calls = sync.Fence.wait, []

        def interrupted_wait(self: sync.Fence, what: str, *args: int) -> None:
            if what.startswith("vkWaitForFences (frame"):
                calls.append(what)
                if len(calls) == nth:
                    raise KeyboardInterrupt
            wait(self, what, *args)

        monkeypatch.setattr(sync.Fence, "wait", interrupted_wait)
        got = []
        with pytest.raises(KeyboardInterrupt):
            for frame in r.frames(scene, TIMES):
                got.append(frame)
        assert len(got) == nth - 1
        monkeypatch.undo()
        assert_layer_silent(f"interrupted at frame wait {nth}")
        assert live(r) == before      # the target's buffers and images are gone
        assert (r.render(scene) == first).all()   # and the Renderer works on
    assert_layer_silent("close")


def traced(frame: FrameType) -> bool:
    """The engine's lines and those of the context managers its with-blocks run; not
    those of finalizers (weakref callbacks), whose exceptions Python only prints."""
    name = frame.f_code.co_filename
    if not (f"{os.sep}vkengine{os.sep}" in name or name.endswith("contextlib.py")):
        return False
    caller: FrameType | None = frame.f_back
    while caller is not None:
        if caller.f_code.co_filename.endswith("weakref.py"):
            return False
        caller = caller.f_back
    return True


def run_interrupted_at(r: vkengine.Renderer, scene: Path, nth: int | None) -> int:
    """Run frames() with a KeyboardInterrupt raised at its ``nth`` line (counted where a
    real signal could land; None: none raised); the lines counted."""
    count, fired = 0, False

    def local(frame: FrameType, event: str, arg: object) -> Callable | None:
        nonlocal count, fired
        if event == "line" and not fired and not interrupts.active():
            count += 1
            if count == nth:
                fired = True
                raise KeyboardInterrupt
        return local

    sys.settrace(lambda frame, event, arg: local if traced(frame) else None)
    try:
        for _ in r.frames(scene, TIMES):
            pass
    except KeyboardInterrupt:
        assert fired   # raised by this test, not by someone's Ctrl-C
    else:
        assert nth is None, f"line {nth} of a frames() run was never reached"
    finally:
        sys.settrace(None)
    return count


@pytest.mark.vulkan
def test_an_interrupt_at_any_line_of_a_frames_run_frees_everything(tmp_path: Path) -> None:
    """150 points spread over every line a frames() run executes outside the engine's
    held-back sections (``interrupts.uninterrupted``: making the target, recording and
    submitting a frame, tear-down), in the engine and the context managers it enters:
    the iterator, the waits for frames, reading pixels back."""
    scene = lit(tmp_path, size=48)
    with vkengine.Renderer() as r:
        first = r.render(scene)
        before = live(r)
        total = run_interrupted_at(r, scene, None)
        assert total > 100, total
        for nth in range(1, total + 1, max(1, total // 150)):
            run_interrupted_at(r, scene, nth)
            assert_layer_silent(f"interrupted at line {nth} of {total}")
            assert live(r) == before, (nth, live(r), before)
        assert (r.render(scene) == first).all()
    assert_layer_silent("close")


# -- real signals ------------------------------------------------------------------------

def run_py(code: str, *args: str, timeout: float = 300) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-c", textwrap.dedent(code), *args],
                          capture_output=True, text=True, timeout=timeout, cwd=ROOT)


# A child started where SIGINT is ignored (nohup, a background job of a script) inherits
# that: its scripts put Python's own handler back first.
SELF_SIGNAL = """
    import os, random, signal, sys, threading, time
    signal.signal(signal.SIGINT, signal.default_int_handler)
    import vkengine
    from vkengine.gpu.instance import validation_log
    scene, runs = sys.argv[1], int(sys.argv[2])
    random.seed(int(sys.argv[3]))
    r = vkengine.Renderer()
    first = r.render(scene)
    before = r.context.tally.buffers, r.context.tally.images
    t0 = time.perf_counter(); r.render(scene); frame_s = time.perf_counter() - t0
    caught = 0
    for i in range(runs):
        # Up to the set-up and a few frames: the signal lands anywhere in the loop.
        timer = threading.Timer(random.uniform(0, 6 * frame_s), os.kill,
                                (os.getpid(), signal.SIGINT))
        try:
            try:
                timer.start()
                if i % 4 == 3:   # a whole context made and destroyed, too
                    while True:
                        vkengine.render(scene, size=(40, 40))
                for _ in r.frames(scene, [j / 100 for j in range(10**6)]):
                    pass
            finally:
                timer.join()
        except KeyboardInterrupt:
            caught += 1
        assert not validation_log.messages, (i, validation_log.messages)
        assert (r.context.tally.buffers, r.context.tally.images) == before, i
    assert (r.render(scene) == first).all()
    r.close()
    assert not validation_log.messages, validation_log.messages
    print("ok", caught)
"""


@pytest.mark.vulkan   # in a subprocess, which the marking rule does not see
def test_real_sigint_at_random_moments_of_frames(tmp_path: Path) -> None:
    """40 SIGINTs at random moments of a frames() loop (and of a one-shot render, every
    fourth): each is one KeyboardInterrupt, the layer silent, the target freed."""
    runs = 40
    done = run_py(SELF_SIGNAL, str(lit(tmp_path)), str(runs), "32")
    assert done.returncode == 0, (done.returncode, done.stderr[-3000:])
    assert done.stdout.split() == ["ok", str(runs)], done.stdout
    assert "validation" not in done.stderr, done.stderr


UNCAUGHT = """
    import signal, sys, vkengine
    signal.signal(signal.SIGINT, signal.default_int_handler)
    r = vkengine.Renderer()
    r.render(sys.argv[1])
    print("ready", flush=True)
    while True:
        for _ in r.frames(sys.argv[1], [j / 100 for j in range(10**6)]):
            pass
"""


@pytest.mark.vulkan
@pytest.mark.parametrize("delay", [0.0, 0.013, 0.037, 0.21])
def test_ctrl_c_ends_a_script_looping_over_frames_cleanly(tmp_path: Path,
                                                         delay: float) -> None:
    """Ctrl-C as a terminal sends it, to a script that never catches it and never calls
    close(): the Renderer's finalizer frees it at exit. The process ends by SIGINT (as
    Python does for an uncaught KeyboardInterrupt), not by SIGSEGV, and the layer (its
    messages go to stderr) says nothing."""
    proc = subprocess.Popen([sys.executable, "-c", textwrap.dedent(UNCAUGHT),
                             str(lit(tmp_path))], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, cwd=ROOT)
    assert proc.stdout is not None
    assert proc.stdout.readline().strip() == "ready"
    time.sleep(delay)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == -signal.SIGINT, (proc.returncode, err[-3000:])
    assert "KeyboardInterrupt" in err
    assert "validation" not in err and "Segmentation" not in err, err
