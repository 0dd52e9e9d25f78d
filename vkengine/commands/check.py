"""``vkengine check SCENE.xml ...``: every error and warning of a scene file, at once.

Each problem is one line ``file:LINE:COL: error|warning: what is wrong`` (in file order),
then a one-line summary per file. The model and texture files the scene names are opened
and validated too. Exit status 0 when no file has errors (warnings are fine), 1 otherwise,
2 for a usage error.
"""

from __future__ import annotations

import argparse
import sys

from vkengine.errors import printable
from vkengine.scene.loader import check_scene


def build_parser() -> argparse.ArgumentParser:
    from vkengine.commands.common import Parser

    parser = Parser(
        prog="vkengine check",
        description="Check scene files: list every error and warning (file:line:col), "
        "models and textures included, without rendering. Exit 0 when no file has errors "
        "(warnings are fine), 1 otherwise, 2 for a usage error.",
    )
    parser.add_argument("scenes", nargs="+", metavar="SCENE.xml", help="scene files to check")
    parser.add_argument("--no-files", action="store_true",
                        help="do not open the model and texture files (only check they exist)")
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(sys.argv[1:] if argv is None else argv)
    failed = False
    try:
        for scene in args.scenes:
            diag = check_scene(scene, open_files=not args.no_files)
            # Names come from the scene: every control character escaped, one line each.
            for line in diag.report_lines():
                print(printable(line))
            print(printable(diag.summary()))
            failed = failed or diag.errors > 0
    except BrokenPipeError:  # `vkengine check x.xml | head`
        sys.stderr.close()
    return 1 if failed else 0
