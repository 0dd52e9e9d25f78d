"""Where the files the engine reads at run time are: shaders, the demo's scenes, the examples.

They live in the repository's top-level folders (``shaders/``, ``scenes/``, ``examples/``).
Building a wheel copies them into the package as ``vkengine/_data/<folder>/`` (``setup.py``
names which files), so an installed engine reads them through ``importlib.resources``.
In a checkout, or an editable install of one, there is no ``_data`` and the top-level
folders are read where they are.
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path

from .errors import EngineError

FOLDERS = ("shaders", "scenes", "examples")
_CHECKOUT = Path(__file__).resolve().parents[1]


def data_dir(folder: str) -> Path:
    """The folder ``folder`` (one of ``FOLDERS``) of the engine's data, as a real path."""
    if folder not in FOLDERS:
        raise ValueError(f"unknown data folder {folder!r} (one of {', '.join(FOLDERS)})")
    packaged = resources.files("vkengine") / "_data" / folder
    if packaged.is_dir():
        return Path(str(packaged))
    checkout = _CHECKOUT / folder
    if checkout.is_dir() and (_CHECKOUT / "pyproject.toml").is_file():
        return checkout
    raise EngineError(f"vkengine's {folder} folder is missing from its installation "
                      f"(looked in {packaged}); reinstall vkengine")


def is_packaged(path: Path) -> bool:
    """Whether ``path`` lies in the installed package's data (which the engine never writes
    to) rather than in a checkout or a user's folder."""
    packaged = Path(str(resources.files("vkengine") / "_data"))
    return packaged.is_dir() and Path(path).resolve().is_relative_to(packaged.resolve())
