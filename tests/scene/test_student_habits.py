"""Scenes as students wrote them, round 3 (issue 30 §2, §3): habits of Windows and macOS
(backslash paths, names that differ only in case, Windows-1252 text, BOM, CRLF), and what
their engines drew without complaint (a camera looking straight down, a rotate with both angle
and time, a curve with a negative time). Each rule has small scenes of the same shape as
theirs; where the picture changes it is rendered under the validation layer (the pictures are
saved in tests/_artifacts/student_habits/)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from conftest import ARTIFACTS
from helpers.scenes import render_saved
from PIL import Image

import vkengine
from generator import sphere, write_model
from vkengine.scene import load_scene
from vkengine.scene.files import normalise_file_name

pytestmark = pytest.mark.cpu

SHOTS = ARTIFACTS / "student_habits"
W = H = 96
CAMERA = ('<camera><position x="0" y="0" z="8"/><lookAt x="0" y="0" z="0"/>'
          '<up x="0" y="1" z="0"/><projection fov="60" near="1" far="100"/></camera>')


def world(body: str, camera: str = CAMERA, lights: str = "") -> str:
    return (f'<world>\n<window width="{W}" height="{H}"/>\n{camera}\n{lights}\n{body}\n'
            "</world>\n")


def model(file: str, x: float = 0.0, z: float = 0.0, inner: str = "") -> str:
    return (f'<group>\n<transform><translate x="{x}" z="{z}"/></transform>\n'
            f'<models>\n<model file="{file}">{inner}</model>\n</models>\n</group>')


def ball(path: Path) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    write_model(path, sphere(1, 12, 6))
    return path


def render(path: Path, shot: str) -> np.ndarray:
    return render_saved(path, SHOTS, shot)


# ------------------------------------------------------------------ 2. Windows and macOS

@pytest.mark.vulkan
def test_backslashes_are_folder_separators(tmp_path: Path) -> None:
    ball(tmp_path / "models" / "solar" / "ball.3d")
    assert normalise_file_name("models\\solar\\ball.3d") == "models/solar/ball.3d"
    windows = tmp_path / "windows.xml"
    windows.write_text(world(model("models\\solar\\ball.3d")))
    posix = tmp_path / "posix.xml"
    posix.write_text(world(model("models/solar/ball.3d")))
    s = load_scene(windows)
    assert s.model_files == [(tmp_path / "models" / "solar" / "ball.3d").resolve()]
    assert s.warnings == []
    img = render(windows, "backslashes")
    assert img[..., :3].max() == 255   # drawn (before: model file not found)
    np.testing.assert_array_equal(img, vkengine.render(posix))


@pytest.mark.vulkan
def test_a_name_that_differs_only_in_case_is_found_with_a_warning(tmp_path: Path) -> None:
    ball(tmp_path / "Models" / "Ball.3d")
    path = tmp_path / "case.xml"
    path.write_text(world(model("models/ball.3D")))
    s = load_scene(path)
    assert s.model_files == [(tmp_path / "Models" / "Ball.3d").resolve()]
    assert s.warnings == [
        f'{path}:8: model file "models/ball.3D" is not there as written: using '
        '"Models/Ball.3d", whose name differs only in case (Windows and macOS find it; '
        "Linux does not: rename one of them)"]
    exact = tmp_path / "exact.xml"
    exact.write_text(world(model("Models/Ball.3d")))
    assert load_scene(exact).warnings == []
    np.testing.assert_array_equal(render(path, "case"), vkengine.render(exact))
    # A name with no such file in any case is still the error it was.
    missing = tmp_path / "missing.xml"
    missing.write_text(world(model("models/bal.3d")))
    try:
        load_scene(missing)
    except vkengine.SceneError as err:
        assert "model file not found" in str(err)
    else:
        raise AssertionError("a missing file loaded")


@pytest.mark.vulkan
def test_windows_1252_bom_and_crlf_load(tmp_path: Path) -> None:
    ball(tmp_path / "ball.3d")
    text = world("<!-- a posição do Sol, ação -->\n" + model("ball.3d"))
    plain = tmp_path / "plain.xml"
    plain.write_text(text, encoding="utf-8")
    want = vkengine.render(plain)
    cp = tmp_path / "cp1252.xml"
    cp.write_bytes(text.replace("\n", "\r\n").encode("cp1252"))
    s = load_scene(cp)
    # The line of the first byte that is not UTF-8 (ç, 0xe7), once for the file.
    assert s.warnings == [
        f"{cp}:5: not UTF-8 text (byte 0xe7) and no encoding declared: read as "
        "Windows-1252, as Windows editors save it; declare it: "
        '<?xml version="1.0" encoding="windows-1252"?>']
    np.testing.assert_array_equal(render(cp, "cp1252"), want)
    # A byte Windows-1252 leaves undefined: Latin-1.
    latin = tmp_path / "latin.xml"
    latin.write_bytes(text.replace("ação", "a\x81").encode("latin-1"))
    assert "read as Latin-1 (ISO-8859-1)" in load_scene(latin).warnings[0]
    for name, data in (("bom.xml", b"\xef\xbb\xbf" + text.encode()),
                       ("crlf.xml", text.replace("\n", "\r\n").encode()),
                       ("bom_crlf.xml", b"\xef\xbb\xbf" + text.replace("\n", "\r\n").encode()),
                       ("utf16.xml", text.encode("utf-16"))):
        path = tmp_path / name
        path.write_bytes(data)
        assert load_scene(path).warnings == [], name   # read as written: nothing guessed
        np.testing.assert_array_equal(vkengine.render(path), want, err_msg=name)


# ------------------------------------------------------------------ 3. what their engines drew

@pytest.mark.vulkan
def test_a_camera_looking_straight_down_gets_a_top_view(tmp_path: Path) -> None:
    ball(tmp_path / "ball.3d")
    down = ('<camera><position x="0" y="10" z="0"/><lookAt x="0" y="0" z="0"/>'
            '<up x="0" y="1" z="0"/><projection fov="60" near="1" far="100"/></camera>')
    path = tmp_path / "down.xml"
    path.write_text(world(model("ball.3d", x=3) + "\n" + model("ball.3d", z=-3), down))
    s = load_scene(path)   # before: an error, "up vector is parallel to the view"
    assert s.warnings == [
        f"{path}:3: the camera up vector is parallel to the view direction (looking "
        "straight down): up taken as (0, 0, -1), a top view with X to the right, as their "
        "engines drew it (write another <up> to choose)"]
    np.testing.assert_array_equal(s.camera.up, (0, 0, -1))
    img = render(path, "top_view")[..., :3].max(axis=2)
    ys, xs = np.nonzero(img)
    right = xs > W / 2 + 8   # the ball at +X is right of the centre, at mid height
    assert right.any() and abs(ys[right].mean() - H / 2) < 2
    top = ys < H / 2 - 8     # the ball at -Z is above the centre, at mid width
    assert top.any() and abs(xs[top].mean() - W / 2) < 2
    assert not (xs < W / 2 - 12).any() and not (ys > H / 2 + 12).any()   # nothing else
    # Looking straight up: +Z is up, X still to the right; along X, the course's (0, 1, 0).
    up = down.replace('y="10"', 'y="-10"').replace('y="1" z="0"/><proj', 'y="-3" z="0"/><proj')
    path.write_text(world(model("ball.3d"), up))
    np.testing.assert_array_equal(load_scene(path).camera.up, (0, 0, 1))
    side = down.replace('x="0" y="10"', 'x="10" y="0"').replace('<up x="0" y="1"',
                                                                 '<up x="1" y="0"')
    path.write_text(world(model("ball.3d"), side))
    np.testing.assert_array_equal(load_scene(path).camera.up, (0, 1, 0))


def rotated(tmp_path: Path, rotate: str, name: str) -> Path:
    ball(tmp_path / "ball.3d")
    path = tmp_path / name
    path.write_text(world(f"<group>\n<transform>{rotate}<translate x=\"3\"/></transform>\n"
                          '<models><model file="ball.3d"/></models>\n</group>'))
    return path


@pytest.mark.vulkan
def test_a_rotate_with_angle_and_time_starts_at_that_angle(tmp_path: Path) -> None:
    both = load_scene(rotated(tmp_path, '<rotate angle="90" time="8" z="1"/>', "both.xml"))
    assert both.warnings == []   # before: "angle ignored", and the turn started at 0
    for t, angle in ((0.0, 90), (2.0, 180), (5.0, 315), (-1.0, 45)):
        fixed = load_scene(rotated(tmp_path, f'<rotate angle="{angle}" z="1"/>', "fixed.xml"))
        np.testing.assert_allclose(both.evaluate(t).world, fixed.evaluate(0).world,
                                   atol=1e-5, err_msg=str(t))
    back = load_scene(rotated(tmp_path, '<rotate angle="90" time="-8" z="1"/>', "back.xml"))
    for t, angle in ((0.0, 90), (2.0, 0), (4.0, -90)):
        fixed = load_scene(rotated(tmp_path, f'<rotate angle="{angle}" z="1"/>', "fixed.xml"))
        np.testing.assert_allclose(back.evaluate(t).world, fixed.evaluate(0).world,
                                   atol=1e-5, err_msg=str(t))
    # The picture at t = 0: the ball at (0, 3), not at (3, 0).
    img = render(rotated(tmp_path, '<rotate angle="90" time="8" z="1"/>', "both.xml"),
                 "rotate_angle_time")[..., :3].max(axis=2)
    ys, xs = np.nonzero(img)
    assert ys.mean() < H / 2 - 8 and abs(xs.mean() - W / 2) < 2


POINTS = ('<point x="3" y="0" z="0"/><point x="0" y="3" z="0"/><point x="-3" y="0" z="0"/>'
          '<point x="0" y="-2" z="0"/><point x="1" y="-1" z="0"/>')


@pytest.mark.vulkan
def test_a_negative_curve_time_runs_it_backwards(tmp_path: Path) -> None:
    ball(tmp_path / "ball.3d")
    path = tmp_path / "curve.xml"
    scenes = {}
    for time in ("10", "-10"):
        path.write_text(world(f'<group>\n<transform><translate time="{time}" align="true">'
                              f"{POINTS}</translate></transform>\n"
                              '<models><model file="ball.3d"/></models>\n</group>'))
        scenes[time] = load_scene(path)   # before: -10 was an error
        assert scenes[time].warnings == []
    fwd, back = scenes["10"], scenes["-10"]
    for t in (0.0, 1.3, 2.5, 7.0):
        np.testing.assert_allclose(back.evaluate(t).world[0][:3, 3],
                                   fwd.evaluate(-t).world[0][:3, 3], atol=1e-5)
    # Aligned along the way it moves: its X axis points where it goes next.
    x_axis = back.evaluate(1.0).world[0][:3, 0]
    step = back.evaluate(1.01).world[0][:3, 3] - back.evaluate(1.0).world[0][:3, 3]
    assert float(x_axis @ step) > 0.99 * np.linalg.norm(step)
    # At t = 1 s it has gone from (3, 0) towards the last point (1, -1), below the axis.
    path.write_text(world(f'<group>\n<transform><translate time="-10">{POINTS}</translate>'
                          '</transform>\n<models><model file="ball.3d"/></models>\n</group>'))
    assert back.evaluate(1.0).world[0][1, 3] < -0.5
    render(path, "curve_backwards")


@pytest.mark.vulkan
def test_no_lights_with_textures_or_colours_is_drawn_filled_and_unlit(tmp_path: Path) -> None:
    ball(tmp_path / "ball.3d")
    Image.new("RGB", (4, 4), (200, 100, 50)).save(tmp_path / "brick.png")
    body = "\n".join((
        model("ball.3d", x=-4.5, inner='<texture file="brick.png"/>'),
        model("ball.3d", x=-1.5, inner='<color><diffuse R="0" G="0" B="255"/></color>'),
        model("ball.3d", x=1.5, inner='<color r="0" g="1" b="0"/>'),
        model("ball.3d", x=4.5)))
    path = tmp_path / "unlit.xml"
    path.write_text(world(body))
    s = load_scene(path)
    assert s.filled_unlit and not s.has_lights
    assert s.warnings == [
        f"{path}:1: no <lights>, but textures or colours: drawn filled and unlit (textures "
        "at full brightness, colours flat, models without either white), as the students' "
        "engines drew such scenes; add <lights> to light them"]
    img = render(path, "unlit_filled")[..., :3]
    for x, rgb in ((-4.5, (200, 100, 50)), (-1.5, (0, 0, 255)), (1.5, (0, 255, 0)),
                   (4.5, (255, 255, 255))):
        cx = round(W / 2 + x * W / (2 * 8 * np.tan(np.radians(30))))
        disc = img[H // 2 - 3:H // 2 + 4, cx - 3:cx + 4].reshape(-1, 3)
        assert (disc == rgb).all(), (x, np.unique(disc, axis=0))   # filled, flat, unlit
    # Neither textures nor colours: the course's white wireframe, as before.
    plain = tmp_path / "plain.xml"
    plain.write_text(world(model("ball.3d")))
    s = load_scene(plain)
    assert not s.filled_unlit and s.warnings == []
    wire = render(plain, "unlit_wireframe")[..., :3]
    centre = wire[H // 2 - 8:H // 2 + 9, W // 2 - 8:W // 2 + 9].max(axis=2)
    assert 0.1 < (centre == 255).mean() < 0.7 and set(np.unique(centre)) <= {0, 255}


# ------------------------------------------------------------------ 3. light extensions

def lit(tmp_path: Path, light: str, name: str, spheres: tuple[float, ...] = (0.0,)) -> Path:
    """Fine spheres at (x, 0, 0) lit by ``light``; the camera at (0, 0, 8) as ever."""
    if not (tmp_path / "fine.3d").exists():
        write_model(tmp_path / "fine.3d", sphere(1, 64, 32))
    path = tmp_path / name
    path.write_text(world("\n".join(model("fine.3d", x=x) for x in spheres),
                          lights=f"<lights>{light}</lights>"))
    return path


def pixel(img: np.ndarray, x: float) -> int:
    """The red channel at the projected centre of the sphere at (x, 0, 0)."""
    cx = round(W / 2 + x / (8 * np.tan(np.radians(30))) * W / 2)
    return int(img[H // 2, cx, 0])


POINT = '<light type="point" posx="0" posy="0" posz="8" {}/>'


@pytest.mark.vulkan
def test_attenuation_is_opengls(tmp_path: Path) -> None:
    # Light and eye at (0, 0, 8), the sphere's nearest point at distance 7 with N . L = 1:
    # 50 (ambient) + 200 (diffuse) / (constant + linear 7 + quadratic 49).
    plain = vkengine.render(lit(tmp_path, POINT.format(""), "plain.xml"))
    assert pixel(plain, 0) >= 249
    for shading in ("phong", "gouraud"):
        for fading in ('constant="2"', 'linear="0.142857"', 'quadratic="0.020408"',
                       'constant="0.5" linear="0.0714286"'):   # the last: 1 / (0.5 + 0.5)
            path = lit(tmp_path, POINT.format(fading), "fading.xml")
            assert load_scene(path).warnings == []
            img = vkengine.render(path, shading=shading)
            want = 250 if fading.startswith('constant="0.5"') else 150
            tolerance = 3 if shading == "phong" else 6   # per vertex: the facets show
            assert abs(pixel(img, 0) - want) <= tolerance, (shading, fading, pixel(img, 0))
    Image.fromarray(vkengine.render(lit(tmp_path, POINT.format('linear="0.3"'), "far.xml",
                                        (-3, 0, 3)))).save(SHOTS / "attenuation.png")
    # The defaults written out draw the very same bytes as none written.
    same = lit(tmp_path, POINT.format('constant="1" linear="0" quadratic="0"'), "same.xml")
    np.testing.assert_array_equal(vkengine.render(same), plain)
    # The light's own ambient fades too: 50 + 50 * 255/255 / 2 with no diffuse from it.
    amb = lit(tmp_path, '<light type="point" posx="0" posy="0" posz="8" linear="0.142857">'
              '<diffuse R="0" G="0" B="0"/><ambient R="255" G="255" B="255"/></light>',
              "ambient.xml")
    assert abs(pixel(vkengine.render(amb), 0) - 75) <= 2


SPOT = ('<light type="spot" posx="0" posy="0" posz="8" dirx="0" diry="0" dirz="-1" '
        'cutoff="60" {}/>')


@pytest.mark.vulkan
def test_spot_exponent_is_opengls(tmp_path: Path) -> None:
    # The sphere at (3, 0, 0): the ray from the eye (= the light) through its centre meets
    # it with N . L = 1, at cos 0.936 from the spot's axis: 50 + 200 * 0.936^exponent.
    for shading in ("phong", "gouraud"):
        plain = vkengine.render(lit(tmp_path, SPOT.format(""), "spot.xml", (0, 3)),
                                shading=shading)
        path = lit(tmp_path, SPOT.format('exponent="10"'), "exponent.xml", (0, 3))
        assert load_scene(path).lights[0].exponent == 10
        img = vkengine.render(path, shading=shading)
        Image.fromarray(img).save(SHOTS / f"spot_exponent_{shading}.png")
        assert abs(pixel(img, 0) - pixel(plain, 0)) <= 1        # on the axis: cos 0 = 1
        want = 50 + 200 * (8 / np.hypot(3, 8)) ** 10
        assert abs(pixel(img, 3) - want) <= 4, (shading, pixel(img, 3), want)
        assert pixel(plain, 3) >= 245
    e0 = lit(tmp_path, SPOT.format('exponent="0"'), "e0.xml", (0, 3))
    assert np.array_equal(vkengine.render(e0, shading="gouraud"), plain)


@pytest.mark.vulkan
def test_a_lights_own_colours_in_a_color(tmp_path: Path) -> None:
    red = '<diffuse R="255" G="0" B="0"/><specular R="0" G="0" B="0"/>'
    children = vkengine.render(lit(tmp_path, POINT.format("").replace("/>", f">{red}</light>"),
                                   "children.xml"))
    inside = lit(tmp_path, POINT.format("").replace("/>", f"><color>{red}</color></light>"),
                 "color.xml")
    assert load_scene(inside).warnings == []
    np.testing.assert_array_equal(render(inside, "light_color"), children)
    r, g, b = children[H // 2, W // 2, :3].tolist()
    assert r >= 249 and g == b == 50   # red light on the grey default: ambient 50 elsewhere
    rgb = lit(tmp_path, POINT.format("").replace("/>", '><color R="255" G="0" B="0"/></light>'),
              "rgb.xml")
    img = vkengine.render(rgb)
    assert img[H // 2, W // 2, 0] >= 249 and img[H // 2, W // 2, 1] == 50


def test_light_extension_values(tmp_path: Path) -> None:
    def problems(light: str) -> list[str]:
        from vkengine.scene.loader import check_scene
        return check_scene(lit(tmp_path, light, "bad.xml"), open_files=False).report_lines()

    assert "attenuation must not be negative" in problems(POINT.format('linear="-1"'))[0]
    assert "all 0" in problems(POINT.format('constant="0"'))[0]
    assert "must not be negative" in problems(SPOT.format('exponent="-2"'))[0]
    assert "outside 0..128" in problems(SPOT.format('exponent="200"'))[0]
    (unused,) = problems('<light type="directional" dirx="0" diry="0" dirz="1" linear="1"/>')
    assert 'not used by a directional light "linear"' in unused


# ------------------------------------------------------------------ 3. patch files

TEAPOT = Path(__file__).resolve().parents[2].parent / "shared" / "reference" / "teapot.patch"


def teapot_variants() -> dict[str, str]:
    lines = TEAPOT.read_text().splitlines()
    n = int(lines[0])
    commented = ["// Utah teapot, from the course", "# patches", lines[0] + "  // 32",
                 *lines[1:n + 1], "# the control points", *lines[n + 1:]]
    loose = [lines[0],
             *(ln.replace(", ", " ") if i % 2 else ln.replace(", ", ",, ") + ","
               for i, ln in enumerate(lines[1:n + 1])),
             lines[n + 1], *(ln.replace(", ", "; ") for ln in lines[n + 2:])]
    more = [*lines, " 0.5, 0.5, 0.5"]
    return {"commented": "\n".join(commented) + "\n", "loose": "\n".join(loose) + "\n",
            "more": "\n".join(more) + "\n"}


@pytest.mark.vulkan
def test_patch_files_as_their_readers_read_them(tmp_path: Path) -> None:
    import subprocess
    import sys

    from generator import read_model, read_patch_file
    want = read_patch_file(TEAPOT)
    notes_of = {"commented": ["1: comments (// or #) ignored, from this line on"],
                "loose": ["2: values separated by spaces, semicolons or extra commas: read "
                          "as the values between them"],
                "more": ["325: one control point more than the 290 declared on line 34: "
                         "ignored, as the course's readers read only as many as declared"]}
    for name, text in teapot_variants().items():
        path = tmp_path / f"{name}.patch"
        path.write_text(text)
        notes: list[str] = []
        np.testing.assert_array_equal(read_patch_file(path, notes), want, err_msg=name)
        assert notes == [f"{path}:{n}" for n in notes_of[name]], name
    # The generator says so and writes the same model as from the course's file.
    gen = [sys.executable, "-m", "generator", "patch"]
    subprocess.run([*gen, str(TEAPOT), "4", str(tmp_path / "teapot.3d")], check=True)
    done = subprocess.run([*gen, str(tmp_path / "loose.patch"), "4",
                           str(tmp_path / "loose.3d")], capture_output=True, text=True)
    assert done.returncode == 0
    loose = tmp_path / "loose.patch"
    assert done.stderr == f"generator: warning: {loose}:{notes_of['loose'][0]}\n"
    got, same = read_model(tmp_path / "loose.3d"), read_model(tmp_path / "teapot.3d")
    for field in ("positions", "normals", "uvs", "indices"):   # the header names the file
        np.testing.assert_array_equal(getattr(got, field), getattr(same, field))
    path = tmp_path / "teapot.xml"
    path.write_text(world(model("loose.3d"), lights='<lights><light type="directional" '
                          'dirx="1" diry="1" dirz="1"/></lights>'))
    img = render(path, "teapot_loose_patch")[..., :3]
    assert (img.max(axis=2) > 0).mean() > 0.1


def test_a_patch_file_one_point_short(tmp_path: Path) -> None:
    from generator import ModelError, read_patch_file
    square = ", ".join(str(i) for i in range(16))
    pts = "\n".join(f"{i % 4}, {i // 4}, 0" for i in range(16))
    path = tmp_path / "short.patch"
    path.write_text(f"1\n{square}\n17\n{pts}\n")   # 17 declared, 16 given, none unused
    notes: list[str] = []
    control = read_patch_file(path, notes)
    assert control.shape == (1, 4, 4, 3)
    assert notes == [f"{path}:3: 17 control points declared, 16 given: read as far as every "
                     "index is in range, as the course's readers did"]
    # An index naming the missing point is out of range, as before.
    path.write_text(f"1\n{square.replace('15', '16')}\n17\n{pts}\n")
    try:
        read_patch_file(path)
    except ModelError as err:
        assert "control point index 16 out of range (the file has 16 points" in str(err)
    else:
        raise AssertionError("an index out of range was read")
    # Two short: the error it was.
    path.write_text(f"1\n{square}\n18\n{pts}\n")
    try:
        read_patch_file(path)
    except ModelError as err:
        assert "is 18, but the file has only 16 more lines" in str(err)
    else:
        raise AssertionError("two points short was read")
