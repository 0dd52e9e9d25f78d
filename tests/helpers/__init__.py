"""Helpers shared by the test modules (no test module imports another one).

    from helpers.scenes import colour, model, scene_file   # small scenes to render
    from helpers.reference import SCENES, prepare_scene    # the course's reference scenes
    from helpers.naive import naive, random_scene          # a naive scene evaluation
    from helpers.window import display, open_app, pump     # the window tests' fixtures
    from helpers.engine import ENV, VKENGINE               # the vkengine command
    from helpers.xvfb import start_xvfb, stop_xvfb         # a private Xvfb server

``tests/`` is on ``sys.path`` when pytest runs (conftest.py's folder, rootdir-based
imports), which makes this package ``helpers``; the benchmarks put ``tests/`` there too.
"""
