"""The course's scene syntax year by year, 2017/18 to 2024/25: what each year's statement
allowed and how this engine reads it. docs/scene-format.md's table of years is generated
from ``YEARS`` (``python -m vkengine.scene.doc``; tests/scene/test_scene_doc.py checks it); the
rewriting of the earlier syntax is legacy.py's, the roots are ``legacy.ROOTS``.

Sources: the statements ("Practical Assignment CG - YEAR") as groups keep them in their
public repositories (PDFs in ``enunciado``/``tp`` folders), and where none was found the
groups' own scene files of that year.
"""

from __future__ import annotations

_OLD = ("`<scene>`, no camera or window; phase 1 `<model file>` directly in `<scene>`; "
        "phase 2 `<group>` holding `<translate X Y Z>`, `<rotate angle axisX axisY axisZ>`, "
        "`<scale X Y Z>` directly, `<models>` with `<model file>`, nested `<group>`s; phase 3 "
        "`<translate time>` with four or more `<point X Y Z>`, `<rotate time axisX axisY "
        "axisZ>`; phase 4 `<model file texture diffR diffG diffB>` and the specular, "
        "emissive and ambient components alike, on 0..1 (`diffR=0.8`), `<lights>` with "
        '`<light type="POINT" posX posY posZ>`, `DIRECTIONAL` (`dirX dirY dirZ`), `SPOT`')
_OLD_READ = ("read (legacy.py): the transforms as one `<transform>` where the first stands, "
             "`axisX` as `x`, the colour attributes as a `<color>` (0..1 scaled to 0..255), "
             "`texture` as a `<texture>`, root models as one group; without a `<camera>`, "
             "seen from (1, 1, 1) far enough to hold the scene (rendering/camera.py); one "
             "warning naming the syntax")
_NEW = ("`<world>`; `<camera>` with `<position x y z>`, `<lookAt>`, `<up>`, `<projection "
        "fov near far>`; `<group>` holding `<transform>` with `<translate x y z>`, `<rotate "
        "angle x y z>`, `<scale x y z>`, then `<models>` and `<group>`s")
_NEW_3_4 = ("phase 3 `<translate time align>` with `<point x y z>`, `<rotate time x y z>`; "
            "phase 4 `<model file>` holding `<texture file>` and `<color>` with `<diffuse R G "
            "B>`, `<ambient>`, `<specular>`, `<emissive>`, `<shininess value>` (0..255), "
            '`<lights>` with `<light type="point" posX posY posZ>`, `"directional"` (`dirX '
            'dirY dirZ`), `"spotlight"` (`posX`..., `dirX`..., `cutoff`)')

#: (year, where its syntax was read, what it allowed, how the engine reads it), Markdown.
YEARS: tuple[tuple[str, str, str, str], ...] = (
    ("2017/18", "the statement (kept by groups of 2017/18 and 2018/19)", _OLD, _OLD_READ),
    ("2018/19", "no statement of its own found; its groups kept 2017/18's and wrote its "
     "syntax (also `<light type=\"POINT\" X Y Z>`, colour attributes `ambiR`, `emisR`, "
     "`emitR`, `shine`)", "as 2017/18", _OLD_READ + "; a light's `X Y Z` as `posX posY "
     "posZ`, its `angle` as `cutoff`, a coordinate not written 0, a spot's direction and "
     "cutoff not written OpenGL's (0, 0, -1) and 180"),
    ("2019/20", "the statement: 2017/18's text word for word, but the due dates", "as 2017/18",
     _OLD_READ),
    ("2020/21", "the statement of phases 1 and 2; groups' files (some still in 2017/18's "
     "syntax, with `emissR`, `shin`)", _NEW + "; the examples' values unquoted (`x=10`), not "
     "XML", "read as today's; unquoted values as TinyXML reads them (the quotes added, one "
     "warning), `y=1,` as 1 (C's atof)"),
    ("2021/22", "the statement", _NEW + "; " + _NEW_3_4 + '; `align="True"`',
     "read as today's; `True` as true; `axisX axisY axisZ` on `<rotate>` as `x y z`, "
     "`alignAxis`... as `align` (some groups of that year)"),
    ("2022/23", "no statement found; groups' files", "as 2021/22", "read as today's"),
    ("2023/24", "the course's test scenes and screenshots (../shared/reference)",
     "as 2021/22, and `<window width height>`", "read as today's; the reference"),
    ("2024/25", "no statement found; groups' files", "as 2023/24", "read as today's"),
)


def years_markdown() -> str:
    """The table of years of docs/scene-format.md, generated from ``YEARS``."""
    rows = ["| year | read from | the syntax it allowed | how the engine reads it |",
            "|---|---|---|---|"]
    rows += [f"| {y} | {source} | {syntax} | {read} |" for y, source, syntax, read in YEARS]
    return "\n".join(rows) + "\n\n"
