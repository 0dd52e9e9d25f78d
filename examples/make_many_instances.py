"""Write 09_many_instances.xml: 400 copies of one cube on a 20 x 20 grid.

    python examples/make_many_instances.py

A scene file has no loops, so a scene with hundreds of objects is usually written by a
small program like this one. Change N, the wave or the colours and run it again.
"""

from __future__ import annotations

import math
from pathlib import Path

N = 20                 # cubes per side: N * N in all
SPACING = 1.0          # distance between neighbouring cubes
OUT = Path(__file__).resolve().parent / "09_many_instances.xml"

HEADER = f"""<?xml version="1.0" encoding="UTF-8"?>
<!--
  Example 9: many instances of one model ({N * N} cubes).

  Written by make_many_instances.py (edit that script, not this file, and run it again).

  Every cube names the same file, models/cube.3d. The engine reads and uploads it once
  and draws all the copies ("instances") in one instanced draw call, each with its own
  transform and colour; from 64 instances on, a compute shader on the GPU works out each
  one's timed rotation and skips those outside the view. So hundreds or thousands of
  copies of one model cost little more than one.

  Each cube is a <group> with a translate (its place on the grid and its height on a
  wave), a timed rotate (each spins at its own speed) and a scale, and a colour that
  runs from blue at the centre to orange at the edge.

      vkengine models 09_many_instances.xml
      vkengine 09_many_instances.xml

  models (the table "vkengine models" reads: file, then the generator command):
      models/cube.3d  generator box 1 1 models/cube.3d
-->
<world>
    <window width="800" height="600"/>
    <camera>
        <position x="14" y="14" z="18"/>
        <lookAt x="0.8" y="-1.5" z="1.6"/>
        <up x="0" y="1" z="0"/>
        <projection fov="50" near="1" far="200"/>
    </camera>
    <lights>
        <light type="directional" dirX="0.3" dirY="1" dirZ="0.5"/>
        <light type="directional" dirX="-0.6" dirY="0.3" dirZ="-0.3" R="60" G="70" B="110"/>
    </lights>
"""


def cube(i: int, j: int) -> str:
    """One cube's group, on one line."""
    x = (i - (N - 1) / 2) * SPACING
    z = (j - (N - 1) / 2) * SPACING
    r = math.hypot(x, z)
    y = 1.2 * math.cos(r * 0.55)                       # a ripple around the centre
    f = min(r / (N * SPACING * 0.7), 1.0)              # 0 at the centre, 1 at the edge
    red, green, blue = (round(40 + 215 * f), round(110 + 40 * f), round(230 - 200 * f))
    period = round(4 + 3 * ((i * 7 + j * 13) % 10) / 10, 2)
    return (f'    <group><transform><translate x="{x:g}" y="{y:.3f}" z="{z:g}"/>'
            f'<rotate time="{period:g}" x="0" y="1" z="0"/>'
            f'<scale x="0.6" y="0.6" z="0.6"/></transform>'
            f'<models><model file="models/cube.3d"><color>'
            f'<diffuse R="{red}" G="{green}" B="{blue}"/></color></model></models></group>')


def main() -> None:
    lines = [HEADER]
    lines += [cube(i, j) for i in range(N) for j in range(N)]
    lines.append("</world>\n")
    OUT.write_text("\n".join(lines), encoding="utf-8")
    print(f"wrote {OUT.name}: {N * N} cubes")


if __name__ == "__main__":
    main()
