"""tools/gpu_check.sh, the check for a machine with a real GPU: it parses, and says how it
is used, without running anything (its full run on lavapipe takes minutes: docs/platforms.md)."""

from __future__ import annotations

import shutil
import subprocess

import pytest
from conftest import ROOT

SCRIPT = ROOT / "tools" / "gpu_check.sh"
pytestmark = [pytest.mark.cpu, pytest.mark.skipif(shutil.which('bash') is None, reason='no bash')]


def test_the_script_parses() -> None:
    done = subprocess.run(["bash", "-n", str(SCRIPT)], capture_output=True, text=True,
                          timeout=30)
    assert done.returncode == 0, done.stderr


def test_help_names_the_steps_and_the_summary_line() -> None:
    done = subprocess.run(["bash", str(SCRIPT), "--help"], capture_output=True, text=True,
                          timeout=30)
    assert done.returncode == 0, done.stderr
    assert done.stdout.startswith("gpu_check.sh: check the engine on this machine's Vulkan")
    for words in ("--device NAME", "--list-devices", "reference scenes", "frame rate",
                  "pytest -m vulkan", "gpu_check: <device>: tests N passed/M failed, "
                  "reference K/T within bounds, demo X fps, OK|FAIL"):
        assert words in done.stdout, words
    assert "set -uo" not in done.stdout


@pytest.mark.parametrize("args", [["--frobnicate"], ["--budget", "soon"]])
def test_a_bad_argument_is_one_line_and_status_2(args: list[str]) -> None:
    done = subprocess.run(["bash", str(SCRIPT), *args], capture_output=True, text=True,
                          timeout=30)
    assert done.returncode == 2
    assert done.stdout == "" and len(done.stderr.splitlines()) == 1, done.stderr
