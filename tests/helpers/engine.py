"""The ``vkengine`` command as a user runs it, and the environment to run it in."""

from __future__ import annotations

import os
import sys
from pathlib import Path

from conftest import ROOT

# The installed command as a user runs it; when the tests run under another tree's
# interpreter (a fresh clone tested with this venv), this tree's module. Python warnings
# are errors: none may reach a user.
VKENGINE = ([str(ROOT / ".venv" / "bin" / "vkengine")]
            if Path(sys.prefix).resolve() == (ROOT / ".venv").resolve()
            else [sys.executable, "-m", "vkengine"])
ENV = {**os.environ, "PYTHONPATH": str(ROOT), "PYTHONWARNINGS": "error"}
