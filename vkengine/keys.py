"""The window's key lists, in a module of their own so that ``vkengine --help`` can print
them without importing numpy."""

KEYS = """\
keys (window):
  left-drag rotate (orbit) | right-drag or wheel zoom | middle-drag pan
  C switch orbit / first-person camera (WASD + mouse look, shift faster;
    in first person W A S D move, so A and S act as below only in orbit mode;
    the mouse looks without a button: Esc frees the cursor, a click takes it back)
  R reset to the scene's camera     F fill / wireframe / points
  A axes     P Catmull-Rom paths     N normals     O on-screen overlay
  Space pause time     [ / ] one frame back / forward (pauses)     + / - time speed
  S save a screenshot PNG (in --screenshots DIR)     H print this list
  Esc or Q quit (in first person, Esc first frees the cursor)"""

# The overlay's short form of KEYS (it must fit a small window).
OVERLAY_KEYS = """\
drag: left rotate, right zoom, middle pan
C camera  R reset  F fill/wire/points
A axes  P paths  N normals  O overlay
Space pause  [ ] step  + - speed
S screenshot  H keys  Esc/Q quit"""
