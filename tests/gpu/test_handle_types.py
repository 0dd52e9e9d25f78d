"""The Vulkan handles have types of their own (``gpu/vk.py``: ``VkBuffer``, ``VkImage``...),
so that mypy tells a raw handle from the wrapper that owns it (``memory.Buffer``,
``image.Image``) and one kind of handle from another. mypy is run on a small file that
makes each mistake once, and on the same calls made right, which must pass. The modes
(``vkengine/modes.py``: shading, polygon mode, memory use, present mode) are ``Literal``
types, so a misspelt one is a mistake of the same file."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

pytestmark = pytest.mark.cpu

ROOT = Path(__file__).resolve().parents[2]

HEADER = """\
from vkengine.gpu.context import Context
from vkengine.gpu.image import Image, barrier, copy_to_buffer
from vkengine.gpu.memory import Buffer, create_buffer, host_read_barrier
from vkengine.gpu.vk import CData, VkBuffer
from vkengine.rendering.renderer import RenderOptions


def uses(buffer: Buffer) -> None: ...


def level(buffer: Buffer) -> tuple[VkBuffer, int]:
"""

RIGHT = HEADER + """\
    return buffer.handle, 3


def calls(cmd: CData, buffer: Buffer, image: Image) -> None:
    uses(buffer)
    host_read_barrier(buffer)
    copy_to_buffer(cmd, image.handle, buffer.handle, 1, 1)
    barrier(cmd, image.handle, 0, 0, 0, 0, 0, 0)


def modes(ctx: Context) -> RenderOptions:
    create_buffer(ctx, 16, 0, use="readback").destroy()
    return RenderOptions(shading="gouraud", polygon="line")
"""

# Each function that mypy must refuse, with the words of each message it gives.
MISTAKES = {
    # What rendering/lod.py had: a level's raw index buffer returned as a Buffer.
    "def bad_level(buffer: Buffer) -> Buffer:\n    return buffer.handle\n":
        ('Incompatible return value type (got "VkBuffer", expected "Buffer")',),
    "def bad_use(buffer: Buffer) -> None:\n    uses(buffer.handle)\n":
        ('Argument 1 to "uses" has incompatible type "VkBuffer"; expected "Buffer"',),
    "def bad_copy(cmd: CData, buffer: Buffer, image: Image) -> None:\n"
    "    copy_to_buffer(cmd, image.view, buffer.handle, 1, 1)\n":
        ('Argument 2 to "copy_to_buffer" has incompatible type "VkImageView"; expected '
         '"VkImage"',),
    "def bad_order(cmd: CData, buffer: Buffer, image: Image) -> None:\n"
    "    copy_to_buffer(cmd, buffer.handle, image.handle, 1, 1)\n":
        ('Argument 2 to "copy_to_buffer" has incompatible type "VkBuffer"; expected "VkImage"',
         'Argument 3 to "copy_to_buffer" has incompatible type "VkImage"; expected "VkBuffer"'),
    # Misspelt modes, which a plain string would have let through to a silent fallback.
    "def bad_shading() -> RenderOptions:\n    return RenderOptions(shading=\"gourad\")\n":
        ('Argument "shading" to "RenderOptions" has incompatible type "Literal[\'gourad\']"',),
    "def bad_memory(ctx: Context) -> Buffer:\n"
    "    return create_buffer(ctx, 4, 0, use=\"staging\")\n":
        ('Argument "use" to "create_buffer" has incompatible type "Literal[\'staging\']"',),
}


def mypy(path: Path, tmp: Path) -> subprocess.CompletedProcess:
    # The checkout's vkengine (cwd first on the path), mypy's cache kept out of it.
    return subprocess.run(
        [sys.executable, "-m", "mypy", "--no-error-summary", "--follow-imports=silent",
         "--ignore-missing-imports", "--cache-dir", str(tmp / "cache"), str(path)],
        capture_output=True, text=True, cwd=ROOT, timeout=600)


def test_mypy_tells_a_raw_handle_from_its_wrapper(tmp_path: Path) -> None:
    right = tmp_path / "right.py"
    right.write_text(RIGHT)
    done = mypy(right, tmp_path)
    assert done.returncode == 0, done.stdout + done.stderr
    wrong = tmp_path / "wrong.py"
    wrong.write_text(RIGHT + "\n\n" + "\n\n".join(MISTAKES))
    done = mypy(wrong, tmp_path)
    assert done.returncode == 1, done.stdout + done.stderr
    errors = [line for line in done.stdout.splitlines() if ": error: " in line]
    expected = [words for messages in MISTAKES.values() for words in messages]
    for words in expected:
        assert sum(words in line for line in errors) == 1, (words, done.stdout)
    assert len(errors) == len(expected), done.stdout
