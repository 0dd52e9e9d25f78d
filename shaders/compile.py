"""Compiles the GLSL sources in shaders/ to the SPIR-V files the engine loads.

    python shaders/compile.py           # (re)write every .spv
    python shaders/compile.py --check   # exit 1 if a committed .spv is stale

The .spv files are committed so the engine never needs glslang at run time. A variant
is a source compiled with extra ``-D`` macros into its own file.
"""

from __future__ import annotations

import argparse
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parent

# output name -> (source, macros)
TARGETS: dict[str, tuple[str, tuple[str, ...]]] = {
    "lit_phong.vert.spv": ("lit.vert", ()),
    "lit_phong.frag.spv": ("lit.frag", ()),
    "lit_gouraud.vert.spv": ("lit.vert", ("GOURAUD",)),
    "lit_gouraud.frag.spv": ("lit.frag", ("GOURAUD",)),
    "flat.vert.spv": ("flat.vert", ()),
    "flat.frag.spv": ("flat.frag", ()),
    "line.vert.spv": ("line.vert", ()),
    "line.frag.spv": ("line.frag", ()),
    "cull.comp.spv": ("cull.comp", ()),
    "overlay.vert.spv": ("overlay.vert", ()),
    "overlay.frag.spv": ("overlay.frag", ()),
}


def compile_one(source: str, macros: tuple[str, ...], out: Path) -> None:
    exe = shutil.which("glslangValidator")
    if exe is None:
        sys.exit("compile.py: glslangValidator not found: install the Debian package "
                 "'glslang-tools'")
    cmd = [exe, "-V", "--target-env", "vulkan1.2", *[f"-D{m}" for m in macros],
           "-o", str(out), str(HERE / source)]
    done = subprocess.run(cmd, capture_output=True, text=True)
    if done.returncode != 0:
        sys.exit(f"compile.py: {source}: {done.stdout.strip()} {done.stderr.strip()}")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true",
                        help="compare with the committed .spv files instead of writing")
    args = parser.parse_args(argv)
    stale = []
    with tempfile.TemporaryDirectory() as tmp:
        for name, (source, macros) in TARGETS.items():
            fresh = Path(tmp) / name
            compile_one(source, macros, fresh)
            target = HERE / name
            if args.check:
                if not target.exists() or target.read_bytes() != fresh.read_bytes():
                    stale.append(name)
            else:
                shutil.copyfile(fresh, target)
    if stale:
        print("stale SPIR-V (run 'python shaders/compile.py'): " + ", ".join(stale))
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
