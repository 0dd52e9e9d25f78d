"""The build's one addition to pyproject.toml: the data files the engine reads at run time.

They stay in the repository's top-level folders (``shaders/``, ``scenes/``, ``examples/``);
a wheel carries copies of them as ``vkengine/_data/<folder>/``, where ``vkengine/data.py``
finds them through ``importlib.resources``. ``DATA`` names what each folder contributes
(``tests/project/test_wheel.py`` builds a wheel and renders from it outside the checkout, so a file
left out here fails it). An editable install copies nothing: it reads the folders in place.
"""

import shutil
from pathlib import Path

from setuptools import setup
from setuptools.command.build_py import build_py

HERE = Path(__file__).resolve().parent

DATA = {
    # The SPIR-V the pipelines load, and the GLSL it is compiled from (shaders/compile.py).
    "shaders": ["*.spv", "*.vert", "*.frag", "*.comp", "*.glsl"],
    # The solar-system demo: its scene, its textures and the teapot patch of its comet.
    "scenes": ["solar_system.xml", "models/teapot.patch", "textures/*.png"],
    # The example scenes (`vkengine examples` copies them out), their textures and inputs.
    # The scripts are the ones the scenes' comments name (textures, the many-instances scene).
    "examples": ["**/*.xml", "**/*.png", "**/*.patch", "**/*.md", "**/*.py", "*.ipynb"],
}


def data_files(root: Path = HERE) -> list[tuple[Path, str]]:
    """(source file, path inside ``vkengine/_data/``) for every file ``DATA`` names."""
    out = {}
    for folder, patterns in DATA.items():
        base = root / folder
        for pattern in patterns:
            for src in base.glob(pattern):
                rel = src.relative_to(base)
                if "__pycache__" in rel.parts:
                    continue
                # What ``vkengine models`` generates into a models/ folder is never shipped;
                # the Bezier patches there are inputs.
                generated = "models" in rel.parts[:-1] and src.suffix != ".patch"
                if src.is_file() and not generated:
                    out[src] = f"{folder}/{rel.as_posix()}"
    return sorted(out.items())


class BuildPyWithData(build_py):
    """``build_py``, then the data files copied under ``vkengine/_data/``."""

    def run(self) -> None:
        super().run()
        if getattr(self, "editable_mode", False):
            return
        target = Path(self.build_lib) / "vkengine" / "_data"
        # A file dropped from DATA must not survive in build/ from an earlier build.
        shutil.rmtree(target, ignore_errors=True)
        for src, rel in data_files():
            dest = target / rel
            self.mkpath(str(dest.parent))
            self.copy_file(str(src), str(dest))


setup(cmdclass={"build_py": BuildPyWithData})
