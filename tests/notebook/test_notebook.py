"""The notebook viewer (``vkengine.notebook``) on the kernel's side.

The session (camera, clock, keys, reload) and the widget are driven here in this process,
with jupyter_rfb's events as the browser sends them; the example notebook is executed
headless with nbclient in a fresh kernel (the validation layer on there too) and must
leave its pictures in the saved file. tests/notebook/test_notebook_browser.py opens it in
JupyterLab in headless Chromium.
"""

from __future__ import annotations

import base64
import io
import json
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from conftest import ARTIFACTS, ROOT
from helpers.scenes import colour, model, scene_file
from PIL import Image

from vkengine.errors import EngineError
from vkengine.notebook import INSTALL, close_all, show, view
from vkengine.notebook.session import ViewSession, animation_length
from vkengine.notebook.shared import open_views, shared_renderer

pytestmark = pytest.mark.vulkan

LIGHT = '<light type="directional" dirx="0.3" diry="0.5" dirz="1"/>'
NOTEBOOK = ROOT / "examples" / "notebook.ipynb"


def spinning(tmp: Path, diffuse: str = "200 60 60") -> Path:
    """A box beside a sphere on a turntable (one turn in 4 s), lit."""
    body = ("<transform><rotate time='4' x='0' y='1' z='0'/></transform>"
            "<group><transform><translate x='-0.8' y='0' z='0'/>"
            "<scale x='0.6' y='0.6' z='0.6'/></transform>"
            + model("box.3d", colour(diffuse)) + "</group>"
            "<group><transform><translate x='0.8' y='0' z='0'/>"
            "<scale x='0.5' y='0.5' z='0.5'/></transform>"
            + model("sphere.3d", colour("60 200 60")) + "</group>")
    return scene_file(tmp, body, LIGHT, size=160)


def drawn(pixels: np.ndarray) -> float:
    """The share of pixels that are not the black background."""
    return float((pixels[..., :3].max(axis=2) > 16).mean())


@pytest.fixture
def session(tmp_path: Path):
    s = ViewSession(spinning(tmp_path), (200, 120), time=0.5)
    yield s
    s.close()


# -- importing and the extra --------------------------------------------------------------

def run_python(code: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          cwd=ROOT, timeout=120)


def test_importing_costs_nothing_without_a_view() -> None:
    done = run_python(
        "import sys, vkengine, vkengine.notebook\n"
        "heavy = ('jupyter_rfb', 'ipywidgets', 'IPython', 'anywidget', 'vulkan', 'numpy')\n"
        "print(sorted(m for m in sys.modules if m.split('.')[0] in heavy))")
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == "[]"
    # import vkengine alone does not even import the notebook module.
    done = run_python("import sys, vkengine; print('vkengine.notebook' in sys.modules)")
    assert done.stdout.strip() == "False"


def test_view_without_the_extra_says_what_to_install() -> None:
    done = run_python(
        "import sys\n"
        "sys.modules['jupyter_rfb'] = None   # as if not installed\n"
        "import vkengine.notebook as vn\n"
        "try:\n"
        "    vn.view('examples/10_solar_system.xml')\n"
        "except vn.EngineError as e:\n"
        "    print(e)\n")
    assert done.returncode == 0, done.stderr
    line = done.stdout.strip()
    assert "\n" not in line and INSTALL in line and "jupyter_rfb" in line, line
    assert "ipywidgets" not in line   # only what is missing is named


def test_the_notebook_extra_is_declared() -> None:
    import tomllib

    meta = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    extras = meta["optional-dependencies"]
    names = {d.split(">")[0].split("=")[0] for d in extras["notebook"]}
    assert names == {"jupyter-rfb", "ipywidgets"}
    test = {d.split(">")[0].split("=")[0] for d in extras["test"]}
    assert names | {"nbclient", "ipykernel", "jupyterlab", "selenium"} <= test   # make test


# -- the session: the window's controls on offscreen frames ------------------------------

def test_drag_wheel_pan_and_keys_change_the_picture(session: ViewSession) -> None:
    first = session.frame()
    assert first.shape == (120, 200, 4) and drawn(first) > 0.05
    session.clock.paused = True
    still = session.frame()
    session.drag("left", 60, 0)
    turned = session.frame()
    assert not np.array_equal(turned, still)
    session.scroll(3)   # closer: the models cover more of the picture
    closer = session.frame()
    assert drawn(closer) > drawn(turned)
    session.drag("middle", 40, 0)
    assert not np.array_equal(session.frame(), closer)
    assert session.key("r") and session.message == "the scene's camera"
    assert np.array_equal(session.frame(), still)   # back to the scene's camera
    assert session.key("f") and session.message == "polygon mode: line"
    wire = session.frame()
    assert drawn(wire) < drawn(still)
    assert session.key("a") and session.options.axes and session.message == "axes on"
    assert session.key("]") and session.message.startswith("time ")
    assert not session.key("x")   # not a key of the window's


def test_time_moves_the_scene_and_play_pauses(session: ViewSession) -> None:
    session.clock.paused = True
    a = session.frame()
    session.set_time(1.5)
    b = session.frame()
    assert not np.array_equal(a, b)
    assert session.clock.time == 1.5
    assert session.key(" ") and not session.clock.paused
    assert session.key(" ") and session.clock.paused
    assert animation_length(session.scene) == 4.0   # the turntable's period
    with pytest.raises(EngineError, match="finite"):
        session.set_time(float("nan"))


def test_the_cells_size_sets_the_frames(session: ViewSession) -> None:
    session.resize(321.7, 99.2)
    assert session.frame().shape == (99, 321, 4)
    session.resize(100000, 0)   # kept within the limits
    w, h = session.size
    assert h == 1 and w <= 3840
    assert session.frame().shape == (1, w, 4)


def test_a_scene_file_reloads_and_an_error_keeps_the_last_picture(tmp_path: Path) -> None:
    path = spinning(tmp_path)
    s = ViewSession(path, (160, 100))
    try:
        s.clock.paused = True
        good = s.frame()
        text = path.read_text()

        def edit(new: str) -> bool:
            path.write_text(new)
            t = 1000.0 + 10 * len(new)
            return s.poll(t) or s.poll(t + 1)   # changed, then settled: reloaded

        assert edit(text.replace("</group></world>", "</world>"))
        assert s.error is not None and "\n" not in s.error
        assert s.error.startswith(str(path)) and "mismatched tag" in s.error
        assert np.array_equal(s.frame(), good)   # the last good picture stays
        assert edit(text.replace('R="200" G="60" B="60"', 'R="60" G="60" B="220"'))
        assert s.error is None
        blue = s.frame()
        assert not np.array_equal(blue, good)
        assert blue[..., 2].sum() > good[..., 2].sum()
        # A model file broken since: the scene loads, the model does not; the picture stays.
        (tmp_path / "box.3d").write_text("3\n0 0 0\n")
        assert edit(path.read_text() + " ")
        assert s.error is not None and "box.3d" in s.error, s.error
        assert np.array_equal(s.frame(), blue)
    finally:
        s.close()


def test_a_string_of_xml_is_a_scene(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    path = spinning(tmp_path)
    monkeypatch.chdir(tmp_path)   # the string's model paths are relative to here
    xml = path.read_text()
    s = ViewSession(xml, (120, 80))
    try:
        assert s.watch is None
        assert drawn(s.frame()) > 0.05
        assert not s.reload(xml.replace("<world>", "<world><oops>"))
        assert re.match(r"<xml string>:\d+: XML syntax error", s.error) and "\n" not in s.error
        assert s.reload(xml.replace("200 60 60", "0 0 0"))
    finally:
        s.close()
    with pytest.raises(EngineError, match="must be a path, a string of XML"):
        ViewSession(42)


# -- the widget, with the events the browser sends ----------------------------------------

def pointer(kind: str, x: float, y: float, button: int = 1, modifiers: tuple = ()) -> dict:
    return {"type": kind, "x": x, "y": y, "button": button, "buttons": (button,),
            "modifiers": modifiers}


def png_of(bundle: object) -> np.ndarray:
    data = bundle[0] if isinstance(bundle, tuple) else bundle
    return np.asarray(Image.open(io.BytesIO(base64.b64decode(data["image/png"]))))


def test_the_widget_turns_zooms_and_keeps_a_snapshot(tmp_path: Path) -> None:
    v = view(spinning(tmp_path), (200, 120))
    try:
        # frames sent ahead of the browser's acknowledgement: more than jupyter-rfb's 2
        from vkengine.notebook.widget import FRAMES_AHEAD

        assert v.canvas.max_buffered_frames == FRAMES_AHEAD > 2
        snap = png_of(v._repr_mimebundle_())
        assert snap.shape == (120, 200, 3) and drawn(snap) > 0.05
        assert "application/vnd.jupyter.widget-view+json" in v._repr_mimebundle_()
        v.on_event({"type": "resize", "width": 240, "height": 150, "ratio": 1})
        a = v.next_frame()
        assert a.shape == (150, 240, 4)
        v.on_event(pointer("pointer_down", 100, 60))
        v.on_event(pointer("pointer_move", 160, 60))
        v.on_event(pointer("pointer_up", 160, 60))
        b = v.next_frame()
        assert not np.array_equal(a, b)
        assert v.latencies and v.latencies[-1] >= 0
        v.on_event(pointer("pointer_move", 10, 10))   # no button held: nothing moves
        assert np.array_equal(v.next_frame(), b)
        v.on_event({"type": "wheel", "dx": 0, "dy": -300, "x": 5, "y": 5})
        assert drawn(v.next_frame()) > drawn(b)
        v.on_event(pointer("pointer_down", 100, 60, modifiers=("Shift",)))
        before = v.session.camera.orbit.target.copy()
        v.on_event(pointer("pointer_move", 130, 60, modifiers=("Shift",)))
        assert not np.allclose(v.session.camera.orbit.target, before)   # shift-drag pans
        v.on_event({"type": "key_down", "key": "n", "modifiers": ()})
        assert v.session.options.normals and "normals on" in v.status.value
        # The slider and the play button.
        v.slider.value = 2.0
        assert v.session.clock.time == 2.0
        v.play.value = True
        assert not v.session.clock.paused
        v.on_event({"type": "key_down", "key": " ", "modifiers": ()})
        assert v.session.clock.paused and v.play.value is False
        assert "frames/s" in v.status.value or "idle" in v.status.value
        assert "kB/frame" in v.status.value
    finally:
        v.close()
    assert v.session.closed


def test_a_drag_sends_smaller_frames_and_the_release_the_picture_at_rest(tmp_path: Path
                                                                      ) -> None:
    from vkengine.notebook.widget import MOVING_SCALE

    path = spinning(tmp_path)
    v = view(path, (200, 120))
    full = view(path, (200, 120), moving_scale=1.0)   # as every frame was drawn before
    try:
        assert MOVING_SCALE < 1.0
        requests: list[int] = []
        v.canvas.request_draw = lambda: requests.append(1)   # type: ignore[method-assign]
        changes: list[object] = []
        v.status.observe(changes.append, names="value")
        v.next_frame()
        for w in (v, full):
            w.on_event(pointer("pointer_down", 100, 60))
        moving = []
        for x in (110, 120, 130, 140):
            for w in (v, full):
                w.on_event(pointer("pointer_move", x, 60))
            moving.append(v.next_frame())
            assert full.next_frame().shape == (120, 200, 4)
        # While the pointer is down: half the size, the drag's JPEG quality, and the
        # status line (a message the page lays out) not on every frame.
        assert {m.shape for m in moving} == {(60, 100, 4)}
        assert v.canvas.quality == v.moving_quality == v.quality   # the default
        assert len(changes) <= 2, changes
        # The release asks for one more frame: the full size at the view's quality, the
        # same pixels as a view that drew every frame at full size.
        requests.clear()
        for w in (v, full):
            w.on_event(pointer("pointer_up", 140, 60))
        assert requests == [1]
        rest = v.next_frame()
        assert v.canvas.quality == v.quality == 80
        assert rest.shape == (120, 200, 4)
        assert np.array_equal(rest, full.next_frame())
        assert np.array_equal(np.asarray(Image.open(io.BytesIO(v.snapshot())))[..., :3],
                              rest[..., :3])
        # A click without a move asks for nothing more.
        requests.clear()
        v.on_event(pointer("pointer_down", 100, 60))
        v.on_event(pointer("pointer_up", 100, 60))
        assert requests == []
        # Two render targets at most (the cell's size and the drag's), none after close.
        assert len(v.session._targets) == 2
        v.on_event({"type": "resize", "width": 180, "height": 100})
        assert v.next_frame().shape == (100, 180, 4)
        assert list(v.session._targets) == [(180, 100)]
        # The page's acknowledgements of frames are not echoed back to it.
        assert v.canvas.trait_metadata("_frame_feedback", "echo_update") is False
        assert v.canvas.trait_metadata("_frame_feedback", "sync") is True
    finally:
        v.close()
        full.close()
    assert not v.session._targets
    with pytest.raises(EngineError, match=r"^moving_scale 0: expected a number from 0.05"):
        view(path, (200, 120), moving_scale=0)
    # A drag's own quality; a lossless view stays lossless while dragged.
    for quality, moving, expected in ((80, 40, 40), (100, None, 100)):
        w = view(path, (200, 120), quality=quality, moving_quality=moving)
        try:
            w.on_event(pointer("pointer_down", 100, 60))
            w.on_event(pointer("pointer_move", 120, 60))
            w.next_frame()
            assert w.canvas.quality == expected
            w.on_event(pointer("pointer_up", 120, 60))
            w.next_frame()
            assert w.canvas.quality == quality
        finally:
            w.close()


@pytest.mark.parametrize("keyword, value", [("quality", 500), ("quality", "high"),
                                            ("moving_quality", 0), ("moving_quality", 40.5),
                                            ("moving_quality", True)])
def test_a_wrong_jpeg_quality_is_one_line_before_anything_is_made(
        tmp_path: Path, keyword: str, value: object) -> None:
    """Either quality out of 1..100 or not a whole number: one line naming it, at view()
    (jupyter_rfb's own check raised a TraitError once the session was made, and the drag's
    quality was first read at the first drag), and no view left open."""
    path = spinning(tmp_path)
    base = open_views()
    with pytest.raises(EngineError, match=rf"^{keyword} {re.escape(repr(value))}: "
                                          r"expected a whole number from 1 to 100"):
        view(path, (200, 120), **{keyword: value})
    assert open_views() == base


def test_the_widget_shows_a_reload_error_and_keeps_the_picture(tmp_path: Path) -> None:
    path = spinning(tmp_path)
    v = view(path, (160, 100))
    try:
        good = v.next_frame()
        assert not v.update(path.read_text().replace("<world>", "<world><x>"))
        assert re.match(r"<xml string>:\d+: ", v.error.value)
        assert np.array_equal(v.next_frame(), good)
        assert v.update(path)
        assert v.error.value == ""
        # A scene whose animation is shorter: the slider follows, the clock stays.
        v.session.set_time(3.5)
        path.write_text(path.read_text().replace("time='4'", "time='2'"))
        assert v.update(path)
        assert v.slider.max == 2.0 and v.session.clock.time == 3.5
        assert v.slider.value == 1.5
    finally:
        v.close()


def test_fifty_views_opened_and_closed_free_everything(tmp_path: Path) -> None:
    path = spinning(tmp_path)
    # The kernel's Renderer is shared: one Vulkan context for all the views.
    renderer = shared_renderer()

    def rss_mb() -> float:
        return int(Path("/proc/self/statm").read_text().split()[1]) * 4096 / 2**20

    base = open_views()
    sizes = []
    for i in range(50):
        v = view(path, (160 + i % 3, 100))
        v.on_event({"type": "resize", "width": 200, "height": 120 + i % 5})
        v.next_frame()
        v.close()
        if i in (9, 49):
            sizes.append(rss_mb())
    assert open_views() == base
    # Every render target went with its view: the Renderer closes (it refuses while a
    # target is open) and a new one renders again.
    close_all()
    assert renderer.context is not None   # a new context, made on use
    renderer.close()
    growth = sizes[1] - sizes[0]
    assert growth < 25, f"memory grew {growth:.1f} MB over 40 views opened and closed"


def test_a_kernel_that_exits_with_views_open_frees_them(tmp_path: Path) -> None:
    """The kernel's exit closes the views and the shared context: the validation layer,
    on in the subprocess, says nothing when the device goes (a leaked image would be
    named there)."""
    path = spinning(tmp_path)
    done = run_python(
        "import atexit, vkengine.gpu.instance as C, vkengine.notebook.shared as S\n"
        "atexit.register(lambda: print('at exit', S.open_views(), C.validation_log.messages,"
        " flush=True))\n"
        "import vkengine.notebook as vn\n"
        f"views = [vn.view({str(path)!r}, (64 + i, 48)) for i in range(3)]\n"
        "print('open', S.open_views())\n")
    assert done.returncode == 0, done.stderr
    assert "open 3" in done.stdout and "at exit 0 []" in done.stdout, done.stdout


def test_unknown_options_are_one_line_errors(tmp_path: Path) -> None:
    path = spinning(tmp_path)
    with pytest.raises(EngineError, match="unknown option 'wireframe'; the render options"):
        ViewSession(path, wireframe=True)
    with pytest.raises(EngineError, match="unknown option 'colour'"):
        show(path, colour="red")


# -- still pictures --------------------------------------------------------------------

def test_show_makes_a_picture_and_an_animation(tmp_path: Path) -> None:
    path = spinning(tmp_path)
    pic = show(path, time=1.0, size=(128, 96))
    bundle = pic._repr_mimebundle_()
    img = np.asarray(Image.open(io.BytesIO(base64.b64decode(bundle["image/png"]))))
    assert img.shape == (96, 128, 3) and drawn(img) > 0.05
    anim = show(path, size=(64, 48), duration=2.0, fps=5)
    assert anim.mimetype == "image/gif" and anim.frames == 10
    gif = Image.open(io.BytesIO(anim.data))
    assert gif.n_frames == 10 and gif.size == (64, 48)
    with pytest.raises(EngineError, match="both must be positive"):
        show(path, duration=0)
    with pytest.raises(EngineError, match="format 'avi'"):
        show(path, duration=1, format="avi")
    if shutil.which("ffmpeg") is None:
        with pytest.raises(EngineError, match="needs ffmpeg"):
            show(path, size=(64, 48), duration=1, fps=4, format="mp4")
    else:
        video = show(path, size=(64, 48), duration=1, fps=4, format="mp4")
        assert "<video" in video._repr_mimebundle_()["text/html"]


# -- the example notebook, executed headless ----------------------------------------------

def test_the_example_notebook_runs_headless_and_keeps_its_pictures(tmp_path: Path) -> None:
    import nbclient
    import nbformat

    from vkengine.commands.examples import copy_examples

    folder = tmp_path / "examples"
    copy_examples(folder, ROOT / "examples")
    nb = nbformat.read(folder / "notebook.ipynb", as_version=4)
    # The check at the end: the validation layer said nothing in the kernel, and closing
    # every view and the kernel's context works (no target left open).
    nb.cells.append(nbformat.v4.new_code_cell(
        "import vkengine.gpu.instance as C, vkengine.notebook.shared as S\n"
        "print('validation', len(C.validation_log.messages), C.validation_log.messages[:3])\n"
        "print('open', S.open_views()); vn.close_all(); print('closed', S.open_views())"))
    # A mistake in a cell: its one line, no traceback (as the command line says it).
    nb.cells.append(nbformat.v4.new_code_cell("vn.show('no_such_scene.xml')"))
    client = nbclient.NotebookClient(nb, timeout=300, kernel_name="python3", allow_errors=True,
                                     resources={"metadata": {"path": str(folder)}})
    client.execute()
    mistake = nb.cells.pop().outputs
    errors = [o for o in mistake if o.output_type == "error"]
    assert len(errors) == 1 and errors[0].traceback == [
        "SceneError: no_such_scene.xml: scene file not found"], errors
    ARTIFACTS.mkdir(exist_ok=True)
    nbformat.write(nb, ARTIFACTS / "notebook.ipynb")
    outputs = [o for c in nb.cells if c.cell_type == "code" for o in c.outputs]
    assert not [o for o in outputs if o.output_type == "error"]
    text = "".join(o.get("text", "") for o in outputs)
    assert "validation 0 []" in text and "open 3" in text and "closed 0" in text, text
    assert "mismatched tag" in text   # the error line of the broken string
    pngs = [o.data["image/png"] for o in outputs if "image/png" in o.get("data", {})]
    views = [o for o in outputs if "application/vnd.jupyter.widget-view+json" in
             o.get("data", {}) and "image/png" in o.data]
    assert len(views) == 3 and len(pngs) == 5   # three views' snapshots, two show()s
    for b64 in pngs:
        img = np.asarray(Image.open(io.BytesIO(base64.b64decode(b64))))
        assert drawn(img) > 0.01 and img.shape[1] >= 320
    gifs = [o.data["image/gif"] for o in outputs if "image/gif" in o.get("data", {})]
    assert len(gifs) == 1 and Image.open(io.BytesIO(base64.b64decode(gifs[0]))).n_frames == 32
    # The saved file keeps the pictures (what GitHub and nbconvert show).
    saved = json.loads((ARTIFACTS / "notebook.ipynb").read_text())
    assert sum("image/png" in json.dumps(c.get("outputs", [])) for c in saved["cells"]) >= 4
    # Exported to HTML as JupyterLab saves it (without the widgets' state, its default),
    # every picture is an <img>: the views' snapshots, show()'s PNGs and its GIF.
    import nbconvert

    nb.metadata.pop("widgets", None)
    html, _ = nbconvert.HTMLExporter().from_notebook_node(nb)
    assert len(re.findall(r'<img[^>]*src="data:image/png;base64,', html)) == 5
    assert len(re.findall(r'<img[^>]*src="data:image/gif;base64,', html)) == 1


def test_a_view_that_fails_half_way_frees_its_session(tmp_path: Path,
                                                       monkeypatch: pytest.MonkeyPatch) -> None:
    """An error after the view's session was made (here the snapshot's encoding) reaches
    the caller, and the session is closed at once: before, it stayed open (the traceback
    kept the half-made view alive) and the shared Renderer's close at the kernel's exit
    failed on its open target."""
    from vkengine.notebook import widget

    made: list[ViewSession] = []

    class Recorded(ViewSession):
        def __init__(self, *args: object, **kwargs: object) -> None:
            super().__init__(*args, **kwargs)  # type: ignore[arg-type]
            made.append(self)

    def refuse(_pixels: object) -> bytes:
        raise MemoryError("no memory for the snapshot")

    monkeypatch.setattr(widget, "ViewSession", Recorded)
    monkeypatch.setattr(widget, "png_bytes", refuse)
    with pytest.raises(MemoryError):
        view(spinning(tmp_path), (64, 48))
    assert len(made) == 1 and made[0].closed
