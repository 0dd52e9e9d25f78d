"""``vkengine`` with absurd flags, impossible sizes and failing Vulkan calls.

Every case runs the installed command (``.venv/bin/vkengine``) as a user would and checks
the exit status, that stderr is one line, and that no traceback reaches it. The last
section makes each Vulkan object creation fail in turn and checks that the error path
destroys everything (the validation layer reports leaks at ``vkDestroyDevice``).
"""

from __future__ import annotations

import dataclasses
import subprocess
import sys
import traceback
from pathlib import Path

import pytest
from conftest import ROOT
from helpers.engine import ENV, VKENGINE
from helpers.scenes import colour, model, scene_file
from PIL import Image

from vkengine.errors import DeviceError, EngineError
from vkengine.gpu.device import DeviceInfo, choose_device
from vkengine.gpu.vk import ffi, vk

pytestmark = pytest.mark.vulkan

LIGHT = '<light type="directional" dirx="0" diry="0" dirz="1"/>'


def vkengine(*args: str, cwd: Path | None = None) -> subprocess.CompletedProcess:
    return subprocess.run([*VKENGINE, *args], capture_output=True, text=True, timeout=120,
                          cwd=cwd, env=ENV)


def one_line(proc: subprocess.CompletedProcess, code: int) -> str:
    """stderr's only line, after checking the exit status and that it is no traceback."""
    assert "Traceback" not in proc.stderr, proc.stderr
    assert proc.returncode == code, (proc.returncode, proc.stderr)
    lines = proc.stderr.splitlines()
    assert len(lines) == 1, proc.stderr
    assert len(lines[0]) < 400, lines[0][:500]
    return lines[0]


@pytest.fixture(scope="module")
def scene(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return scene_file(tmp_path_factory.mktemp("cli"), model("sphere.3d", colour()), LIGHT,
                      size=32)


# -- usage errors: exit 2, before any Vulkan object exists ---------------------------------

BAD_FLAGS = [
    ("--time", "nan"), ("--time", "inf"), ("--time", "-inf"), ("--time", "-1"),
    ("--time", "1e400"), ("--time", "-0.001"), ("--time", "x"), ("--time", ""),
    ("--fps", "0"), ("--fps", "-30"), ("--fps", "nan"), ("--fps", "inf"), ("--fps", "1e999"),
    ("--fps", "fast"),
    ("--size", "0x10"), ("--size", "10x0"), ("--size", "-5x5"), ("--size", "10"),
    ("--size", "10x10x10"), ("--size", "axb"), ("--size", "1.5x2"), ("--size", ""),
    ("--frames", "0"), ("--frames", "-1"), ("--frames", "2.5"), ("--frames", "1" + "0" * 30),
    ("--frames", "many"),
    ("--msaa", "0"), ("--msaa", "-4"), ("--msaa", "4x"), ("--msaa", "nan"),
    ("--polygon", "solid"), ("--shading", "flat"), ("--present", "vsync"),
    ("--time", "9" * 100_000),   # a huge value is quoted cut short, not echoed whole
]


@pytest.mark.parametrize("flag,value", BAD_FLAGS,
                         ids=[f"{f}={v[:12]}" for f, v in BAD_FLAGS])
def test_absurd_flag_values_are_one_line_usage_errors(scene: Path, flag: str, value: str,
                                                      tmp_path: Path) -> None:
    out = tmp_path / "out.png"
    line = one_line(vkengine(str(scene), "-o", str(out), flag, value), 2)
    assert line.startswith("vkengine: error: ") and flag in line, line
    assert not out.exists()


@pytest.mark.parametrize("argv", [["--nope"], ["-o", "x.png"], ["SCENE", "--device"],
                                  ["SCENE", "extra-argument"]],
                         ids=["unknown-flag", "no-scene", "missing-value", "extra"])
def test_malformed_command_lines_are_one_line_usage_errors(scene: Path,
                                                           argv: list[str]) -> None:
    argv = [str(scene) if a == "SCENE" else a for a in argv]
    assert one_line(vkengine(*argv), 2).startswith("vkengine: error: ")


# -- devices --------------------------------------------------------------------------------

def _devices(*names: str) -> list[DeviceInfo]:
    return [DeviceInfo(None, n, vk.VK_PHYSICAL_DEVICE_TYPE_CPU, i)
            for i, n in enumerate(names)]


def test_device_index_is_an_index_never_a_substring() -> None:
    one = _devices("llvmpipe (LLVM 15.0.6, 256 bits)")
    assert choose_device(one, "0") is one[0]
    assert choose_device(one, "llvm") is one[0]
    # "5" appears in "15.0.6": as an index it names no device, it matches nothing.
    for wanted in ("5", "1", "15", "99999999999999999999999"):
        with pytest.raises(DeviceError) as err:
            choose_device(one, wanted)
        assert "0: llvmpipe (LLVM 15.0.6, 256 bits)" in str(err.value)
        assert "index" in str(err.value)
    two = _devices("GPU A", "GPU 5")
    assert choose_device(two, "1") is two[1]
    assert choose_device(two, " 1 ") is two[1]


@pytest.mark.parametrize("wanted", ["5", "99999999999999999999", "no-such-gpu", "x" * 5000])
def test_unknown_device_is_one_line_listing_the_devices(scene: Path, wanted: str,
                                                        tmp_path: Path) -> None:
    line = one_line(vkengine(str(scene), "-o", str(tmp_path / "o.png"), "--device", wanted), 1)
    assert "available: 0: " in line, line


# -- sizes: --size and <window> share the device's limits ----------------------------------

def test_size_over_the_device_limit_names_size_and_limit(scene: Path, gpu,
                                                         tmp_path: Path) -> None:
    max_w, max_h = gpu.max_target_size
    for size in (f"{max_w + 1}x16", f"16x{max_h + 1}", "99999999999999999999x1"):
        out = tmp_path / "o.png"
        line = one_line(vkengine(str(scene), "-o", str(out), "--size", size), 1)
        assert f"image size {size}" in line and f"at most {max_w}x{max_h}" in line, line
        assert not out.exists()


def test_window_size_over_the_device_limit_is_refused_before_a_window_opens(
        scene: Path, gpu, monkeypatch: pytest.MonkeyPatch) -> None:
    # No X server answers on this display: the size is refused before one is needed.
    monkeypatch.setitem(ENV, "DISPLAY", ":31999")
    max_w, max_h = gpu.max_target_size
    line = one_line(vkengine(str(scene), "--size", f"{max_w + 1}x{max_h}", "--frames", "1"), 1)
    assert line == (f"vkengine: window size {max_w + 1}x{max_h} is larger than "
                    f"{gpu.device_name} renders into (at most {max_w}x{max_h})")


def test_a_display_that_does_not_answer_is_one_line_with_glfw_s_reason(
        scene: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(ENV, "DISPLAY", ":31999")
    monkeypatch.delitem(ENV, "WAYLAND_DISPLAY", raising=False)
    line = one_line(vkengine(str(scene), "--frames", "1"), 1)
    assert line.startswith("vkengine: cannot open a window: GLFW could not connect"), line
    assert "Failed to open display :31999" in line and "--output OUT.png" in line, line
    # GLFW repeats the DISPLAY it was given: its control characters are shown escaped.
    monkeypatch.setitem(ENV, "DISPLAY", ":31999\x1b[31m\nforged")
    line = one_line(vkengine(str(scene), "--frames", "1"), 1)
    assert "display :31999\\x1b[31m\\nforged;" in line and "\x1b" not in line, line


def test_window_over_the_device_limit_names_the_scene(gpu, tmp_path: Path) -> None:
    max_w, _ = gpu.max_target_size
    scene = scene_file(tmp_path, model("sphere.3d"), LIGHT, size=32)
    scene.write_text(scene.read_text().replace('width="32"', f'width="{max_w + 1}"'))
    line = one_line(vkengine(str(scene), "-o", str(tmp_path / "o.png")), 1)
    window_line = next(i for i, text in enumerate(scene.read_text().splitlines(), 1)
                       if "<window" in text)
    assert line.startswith(f"vkengine: {scene}:{window_line}: <window>"), line
    assert f"{max_w + 1}x32" in line and f"at most {max_w}x" in line, line
    # --size overrides the window: then the scene renders.
    assert vkengine(str(scene), "-o", str(tmp_path / "o.png"), "--size", "8x8").returncode == 0


# -- MSAA: the nearest count the device has, said in one line ------------------------------

def test_nearest_sample_count(gpu) -> None:
    lavapipe = dataclasses.replace(
        gpu, limits=dataclasses.replace(gpu.limits, sample_counts=(1, 4)))
    assert [lavapipe.nearest_samples(n) for n in (1, 2, 3, 4, 5, 8, 10**30)] == \
        [1, 1, 4, 4, 4, 4, 4]
    gpu8 = dataclasses.replace(
        gpu, limits=dataclasses.replace(gpu.limits, sample_counts=(1, 2, 4, 8)))
    assert [gpu8.nearest_samples(n) for n in (3, 6, 7, 16)] == [2, 4, 8, 8]


@pytest.mark.parametrize("wanted", [2, 3, 1000])
def test_msaa_uses_a_supported_count_and_says_so(scene: Path, gpu, wanted: int,
                                                 tmp_path: Path) -> None:
    used = gpu.nearest_samples(wanted)
    assert used in gpu.limits.sample_counts
    proc = vkengine(str(scene), "-o", str(tmp_path / "o.png"), "--msaa", str(wanted),
                    "--stats")
    if used == wanted:
        assert proc.returncode == 0 and proc.stderr == "", proc.stderr
    else:
        line = one_line(proc, 0)
        counts = ", ".join(map(str, gpu.limits.sample_counts))
        assert line == (f"vkengine: MSAA {wanted}: {gpu.device_name} supports {counts}; "
                        f"using {used}")
    assert f"  samples: {used}" in proc.stdout.splitlines(), proc.stdout


def test_supported_msaa_count_needs_no_notice(scene: Path, gpu, tmp_path: Path) -> None:
    top = gpu.limits.sample_counts[-1] if gpu.limits.sample_counts[-1] <= 8 else 8
    proc = vkengine(str(scene), "-o", str(tmp_path / "o.png"), "--msaa", str(top), "--stats")
    assert proc.returncode == 0 and proc.stderr == "", proc.stderr
    assert f"  samples: {top}" in proc.stdout.splitlines()


# -- error paths leave no Vulkan object behind ---------------------------------------------

# Every call that creates (or backs) a Vulkan object after the device exists.
CREATORS = ("vkCreateBuffer", "vkAllocateMemory", "vkBindBufferMemory", "vkMapMemory",
            "vkCreateImage", "vkBindImageMemory", "vkCreateImageView", "vkCreateSampler",
            "vkCreateFramebuffer", "vkCreateRenderPass", "vkCreatePipelineLayout",
            "vkCreateDescriptorSetLayout", "vkCreateDescriptorPool",
            "vkAllocateDescriptorSets", "vkCreateShaderModule", "vkCreateGraphicsPipelines",
            "vkCreateComputePipelines", "vkCreateFence", "vkCreateSemaphore",
            "vkAllocateCommandBuffers")
# Creation -> destruction, for the objects counted as alive between renders.
DESTROYERS = {"vkCreateBuffer": "vkDestroyBuffer", "vkAllocateMemory": "vkFreeMemory",
              "vkCreateImage": "vkDestroyImage", "vkCreateImageView": "vkDestroyImageView",
              "vkCreateSampler": "vkDestroySampler",
              "vkCreateFramebuffer": "vkDestroyFramebuffer",
              "vkCreateRenderPass": "vkDestroyRenderPass",
              "vkCreatePipelineLayout": "vkDestroyPipelineLayout",
              "vkCreateDescriptorSetLayout": "vkDestroyDescriptorSetLayout",
              "vkCreateDescriptorPool": "vkDestroyDescriptorPool",
              "vkCreateShaderModule": "vkDestroyShaderModule",
              "vkCreateGraphicsPipelines": "vkDestroyPipeline",
              "vkCreateComputePipelines": "vkDestroyPipeline",
              "vkCreateFence": "vkDestroyFence", "vkCreateSemaphore": "vkDestroySemaphore"}


def _key(handle: object) -> int:
    return int(ffi.cast("uintptr_t", handle))


class FailAt:
    """Makes the ``k``-th call (0-based) of any ``CREATORS`` function raise
    ``VkErrorOutOfDeviceMemory`` (``failed`` names it); ``sites`` lists, per call, the
    engine's two innermost frames that made it; ``alive`` maps each object created and
    not yet destroyed to the function that made it."""

    def __init__(self, k: int) -> None:
        self.k, self.calls, self.failed = k, 0, None
        self.sites: list[tuple] = []
        self.alive: dict[int, str] = {}
        names = set(CREATORS) | set(DESTROYERS.values())
        self.saved = {name: getattr(vk, name) for name in names}

    def _create(self, name: str, real: object) -> object:
        def call(*args: object, **kwargs: object) -> object:
            self.calls += 1
            stack = [f for f in traceback.extract_stack() if "/vkengine/" in f.filename]
            self.sites.append(tuple((f.filename, f.lineno) for f in stack[-2:]))
            if self.calls - 1 == self.k:
                self.failed = name
                raise vk.VkErrorOutOfDeviceMemory()
            out = real(*args, **kwargs)
            if name in DESTROYERS:
                # vkCreate*Pipelines return a VkPipeline[n] array.
                many = isinstance(out, list) or ffi.typeof(out).kind == "array"
                for h in out if many else [out]:
                    self.alive[_key(h)] = name
            return out
        return call

    def _destroy(self, real: object) -> object:
        def call(device: object, handle: object, allocator: object) -> object:
            self.alive.pop(_key(handle), None)
            return real(device, handle, allocator)
        return call

    def __enter__(self) -> FailAt:
        for name, real in self.saved.items():
            setattr(vk, name, self._create(name, real) if name in CREATORS
                    else self._destroy(real))
        return self

    def __exit__(self, *exc: object) -> None:
        for name, real in self.saved.items():
            setattr(vk, name, real)


def render_failing_at(ctx: object, scene: object, k: int, options: object) -> FailAt:
    """Render with creation call ``k`` failing (``failed`` is None when the render got
    through); checks the error is one line and that every object made was destroyed."""
    from vkengine.rendering.offscreen import OffscreenRenderer

    with FailAt(k) as fault:
        try:
            with OffscreenRenderer(ctx, scene, 24, 24, options) as off:
                off.draw(0.5, read=True)
        except EngineError as exc:
            assert fault.failed is not None and "\n" not in str(exc)
        except Exception as exc:   # the binding's VkError classes
            assert type(exc).__module__.startswith("vulkan"), exc
            assert fault.failed is not None
    where = fault.sites[k] if 0 <= k < len(fault.sites) else ()
    assert not fault.alive, (f"call {k} ({fault.failed} at {where}) failing left "
                             f"{sorted(fault.alive.values())}")
    return fault


@pytest.mark.parametrize("gpu_culling", [False, True], ids=["cpu-path", "gpu-culling"])
def test_every_failing_creation_leaves_nothing_behind(tmp_path: Path, gpu,
                                                      gpu_culling: bool) -> None:
    """Each call site's first call fails in turn; the objects are counted after each
    render, and the layer checks at vkDestroyDevice (the ``gpu`` fixture's tear-down)."""
    from vkengine.rendering.renderer import RenderOptions
    from vkengine.scene import load_scene

    Image.new("RGB", (8, 4), (200, 90, 30)).save(tmp_path / "t.png")
    body = (model("sphere.3d", colour(), "t.png") + model("box.3d", colour())
            + '<group><transform><rotate time="4" x="0" y="1" z="0"/></transform>'
            + model("plane.3d") + "</group>")
    scene = load_scene(scene_file(tmp_path, body, LIGHT, size=24))
    options = RenderOptions(axes=True, paths=True, normals=True, samples=4,
                            gpu_culling=gpu_culling)
    dry = render_failing_at(gpu, scene, -1, options)
    assert dry.failed is None and dry.calls > 50
    first: dict[tuple, int] = {}
    for k, site in enumerate(dry.sites):
        first.setdefault(site, k)
    failed = [render_failing_at(gpu, scene, k, options).failed
              for k in sorted(first.values())]
    assert None not in failed
    # Every kind of object the render makes was made to fail at least once.
    assert {"vkCreateBuffer", "vkAllocateMemory", "vkCreateImage", "vkCreateImageView",
            "vkCreateSampler", "vkCreateFramebuffer", "vkCreateRenderPass",
            "vkCreateGraphicsPipelines", "vkCreateFence"} <= set(failed), sorted(set(failed))
    if gpu_culling:
        assert "vkCreateComputePipelines" in failed


def test_render_target_that_cannot_be_allocated_names_size_and_origin(gpu,
                                                                      tmp_path: Path) -> None:
    from vkengine.rendering.offscreen import OffscreenRenderer
    from vkengine.scene import load_scene

    scene = load_scene(scene_file(tmp_path, model("sphere.3d"), LIGHT, size=40))
    real = vk.vkCreateImage
    created = []

    def create_image(device: object, info: object, alloc: object) -> object:
        # The first image made with the target's size (after any texture) fails.
        if info.extent.width == 40 and not created:
            created.append(info)
            raise vk.VkErrorOutOfDeviceMemory()
        return real(device, info, alloc)

    vk.vkCreateImage = create_image
    try:
        with pytest.raises(EngineError) as err:
            OffscreenRenderer(gpu, scene, 40, 40)
    finally:
        vk.vkCreateImage = real
    text = str(err.value)
    assert text.startswith(f"{scene.path}:") and "<window> 40x40" in text, text
    assert "VkErrorOutOfDeviceMemory" in text and gpu.device_name in text


def test_msaa_on_a_wireframe_scene_says_it_is_not_used(tmp_path: Path) -> None:
    unlit = scene_file(tmp_path, model("sphere.3d"), size=32)   # no lights: wireframe
    proc = vkengine(str(unlit), "-o", str(tmp_path / "o.png"), "--msaa", "4", "--stats")
    line = one_line(proc, 0)
    assert line == ("vkengine: MSAA 4: line drawing is not multisampled (the course's "
                    "aliased lines); using 1")
    assert "  samples: 1" in proc.stdout.splitlines()


def test_a_reader_that_goes_away_is_no_error(tmp_path: Path) -> None:
    # `vkengine scene.xml -o x.png | head -c 0`: stdout's reader is gone before the
    # engine says what it wrote; the render is done and nothing else is wrong.
    scene = tmp_path / "s.xml"
    scene.write_text('<world><window width="32" height="32"/><camera><position x="0" '
                     'y="0" z="5"/><lookAt x="0" y="0" z="0"/></camera><group></group>'
                     '</world>')
    out = tmp_path / "x.png"
    proc = subprocess.Popen([sys.executable, "-m", "vkengine", str(scene), "-o", str(out)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, cwd=ROOT)
    proc.stdout.close()
    err = proc.stderr.read().decode()
    assert proc.wait(timeout=120) == 0, err
    assert "Traceback" not in err and "Exception ignored" not in err, err
    assert out.is_file()
