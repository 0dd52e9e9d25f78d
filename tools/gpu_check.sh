#!/usr/bin/env bash
# gpu_check.sh: check the engine on this machine's Vulkan device, in under 5 minutes.
#
# Written for a machine with a real GPU (NVIDIA, with the system's Vulkan ICD, e.g.
# /usr/share/vulkan/icd.d/nvidia_icd.json) that gets a copy of the working tree with its
# .venv and reaches no network. It works with lavapipe as the device too (run here on
# Debian 12: the device is then "llvmpipe" and the pictures are compared with themselves).
#
#   bash tools/gpu_check.sh [--device NAME] [--budget SECONDS] [--no-window]
#
# Steps, each under a timeout, the whole under --budget (default 280 s):
#   1. vkengine --list-devices: the devices, the one chosen and why, the driver. The private
#      lavapipe that make fetched (.venv/mesa) keeps the system's other drivers visible
#      (gpu/driver.py), so a GPU is listed next to it and chosen before it; a .venv carried
#      to another path falls back to the system's drivers by itself. --device (or
#      VKENGINE_DEVICE) names the device, as for vkengine.
#   2. the course's reference scenes (../shared/reference) rendered on the device and on
#      lavapipe (where the machine has it): each picture compared with the course's
#      screenshot and with lavapipe's, within the bounds tests/rendering/test_conformance.py uses
#      (tests/helpers/reference.py SCENES: MAE and IoU).
#   3. the demo's frame rate: benchmarks/bench_demo.py's offscreen loop (1920x1080, no
#      MSAA, no validation) on the device.
#   4. the Vulkan tests (pytest -m vulkan) with the validation layer on (and synchronization
#      validation, tests/conftest.py) on the device, with the time left; the window tests
#      only where Xvfb is installed and --no-window is not given. Cut short by the budget,
#      the tests run until then are counted.
#
# Its last line is one summary:
#   gpu_check: <device>: tests N passed/M failed, reference K/T within bounds, demo X fps, OK|FAIL
# Exit status 0 for OK, 1 for FAIL, 2 for a bad argument. Logs: $GPU_CHECK_OUT (default
# out/gpu_check/).
set -uo pipefail

usage() { sed -n '2,/^set -uo/p' "$0" | sed '$d' | sed 's/^# \{0,1\}//'; }

DEVICE="${VKENGINE_DEVICE:-}"
BUDGET=280
WINDOW=1
while [ $# -gt 0 ]; do
  case "$1" in
    -h|--help) usage; exit 0 ;;
    --device) DEVICE="${2:?--device needs a name or index}"; shift 2 ;;
    --budget) BUDGET="${2:?--budget needs seconds}"; shift 2 ;;
    --no-window) WINDOW=0; shift ;;
    *) echo "gpu_check: unknown argument '$1' (see --help)" >&2; exit 2 ;;
  esac
done
case "$BUDGET" in ''|*[!0-9]*) echo "gpu_check: --budget '$BUDGET' is not seconds" >&2; exit 2 ;; esac

ROOT="$(cd "$(dirname "$0")/.." && pwd)"
cd "$ROOT" || exit 1
PY="$ROOT/.venv/bin/python"
OUT="${GPU_CHECK_OUT:-$ROOT/out/gpu_check}"
mkdir -p "$OUT"
START=$(date +%s)
left() { echo $(( BUDGET - ($(date +%s) - START) )); }
say() { echo "gpu_check: $*"; }
fail_line() { say "${DEVICE_NAME:-no device}: $*, FAIL"; exit 1; }

if [ ! -x "$PY" ]; then
  DEVICE_NAME="no device"; fail_line "no virtualenv at $ROOT/.venv (run make, or carry .venv along)"
fi
[ -n "$DEVICE" ] && export VKENGINE_DEVICE="$DEVICE"
export VKENGINE_VALIDATION=0     # steps 1-3 run without the layer; the tests turn it on

# -- 1. devices ---------------------------------------------------------------------------
say "step 1: vkengine --list-devices"
timeout 30 "$PY" -m vkengine --list-devices > "$OUT/devices.txt" 2>&1
rc=$?
sed 's/^/  /' "$OUT/devices.txt"
if [ $rc -ne 0 ]; then
  DEVICE_NAME="no device"; fail_line "vkengine --list-devices failed (exit $rc, $OUT/devices.txt)"
fi
DEVICE_NAME=$(sed -n 's/^chosen: [0-9]*: \(.*\): .*$/\1/p' "$OUT/devices.txt" | head -n 1)
DEVICE_NAME="${DEVICE_NAME:-unknown device}"
HAS_LAVAPIPE=0
grep -q '^[0-9]*: llvmpipe' "$OUT/devices.txt" && HAS_LAVAPIPE=1

# -- 2. reference scenes ------------------------------------------------------------------
say "step 2: reference scenes on $DEVICE_NAME$([ $HAS_LAVAPIPE = 1 ] && echo ' and on lavapipe')"
timeout $(( $(left) > 90 ? 90 : $(left) )) "$PY" - "$OUT" "$HAS_LAVAPIPE" > "$OUT/reference.txt" 2>&1 <<'EOF'
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, "tests")
sys.path.insert(0, "tests/rendering")  # test_conformance
import numpy as np
from PIL import Image

from vkengine import Renderer
from vkengine.commands.compare import compare, crop_client
from helpers.reference import SCENES, prepare_scene
from conftest import REFERENCE
from test_conformance import SCREENSHOT_CAMERA

out, lavapipe = Path(sys.argv[1]), sys.argv[2] == "1"
if not (REFERENCE / "README.md").is_file():
    print(f"reference: none at {REFERENCE}")
    print("RESULT 0 0")
    raise SystemExit(0)


def within(name, a, b):
    mae, iou = compare(a, b)
    max_mae, min_iou = SCENES[name]
    return (max_mae is None or mae <= max_mae) and iou >= min_iou, mae, iou


good = 0
with tempfile.TemporaryDirectory() as tmp, Renderer() as gpu:
    cpu = Renderer("llvmpipe") if lavapipe else None
    try:
        for name in SCENES:
            xml = REFERENCE / f"{name}.xml"
            scene = prepare_scene(xml, Path(tmp) / name, SCREENSHOT_CAMERA.get(name))
            img = gpu.render(scene, axes=True, shading="gouraud")[..., :3]
            shot = crop_client(np.asarray(Image.open(xml.with_suffix(".png")).convert("RGB")),
                               512, 512)
            ok, mae, iou = within(name, img, shot)
            line = f"{name}: screenshot MAE {mae:.2f} IoU {iou:.4f}"
            if cpu is not None:
                ref = cpu.render(scene, axes=True, shading="gouraud")[..., :3]
                ok2, mae2, iou2 = within(name, img, ref)
                ok = ok and ok2
                line += f"; lavapipe MAE {mae2:.2f} IoU {iou2:.4f}"
            Image.fromarray(np.ascontiguousarray(img)).save(out / f"{Path(name).name}.png")
            good += ok
            print(f"{line}: {'within bounds' if ok else 'OUT OF BOUNDS'} {SCENES[name]}")
    finally:
        if cpu is not None:
            cpu.close()
print(f"RESULT {good} {len(SCENES)}")
EOF
rc=$?
sed 's/^/  /' "$OUT/reference.txt" | grep -v '^  RESULT'
read -r REF_OK REF_ALL < <(sed -n 's/^RESULT //p' "$OUT/reference.txt")
if [ $rc -ne 0 ] || [ -z "${REF_ALL:-}" ]; then
  say "  reference step failed (exit $rc): $OUT/reference.txt"
  REF_OK=0; REF_ALL="${REF_ALL:-?}"; REF_FAILED=1
fi
# These renders run under the validation layer (tests/conftest.py, imported for the
# bounds, turns it on): any message it printed fails the check.
REF_MESSAGES=$(grep -c 'vkengine: validation:' "$OUT/reference.txt")
[ "$REF_MESSAGES" != 0 ] && say "  $REF_MESSAGES validation message(s) while rendering them"
REF_NOTE=""
[ "$REF_ALL" = 0 ] && REF_NOTE=" (none found: the check needs ../shared/reference)"

# -- 3. demo frame rate -------------------------------------------------------------------
say "step 3: the demo's frame rate, offscreen 1920x1080"
timeout $(( $(left) > 60 ? 60 : $(left) )) "$PY" benchmarks/bench_demo.py --offscreen-child \
  --frames 120 > "$OUT/demo.txt" 2>&1
rc=$?
FPS=$(tail -n 1 "$OUT/demo.txt" | awk 'NF == 2 { printf "%.0f", $1 }')
if [ $rc -ne 0 ] || [ -z "$FPS" ]; then
  say "  demo failed (exit $rc): $(tail -n 3 "$OUT/demo.txt")"; FPS="?"
else
  say "  $FPS frames/s"
fi

# -- 4. the Vulkan tests ------------------------------------------------------------------
MARK="vulkan"
if [ $WINDOW = 0 ] || ! command -v Xvfb > /dev/null; then
  MARK="vulkan and not window"
  say "  (no window tests: $([ $WINDOW = 0 ] && echo '--no-window' || echo 'Xvfb is not installed'))"
fi
TESTS_LEFT=$(( $(left) - 5 ))
[ $TESTS_LEFT -lt 30 ] && TESTS_LEFT=30
say "step 4: pytest -m '$MARK' with validation, on $DEVICE_NAME (at most ${TESTS_LEFT} s)"
VKENGINE_VALIDATION=1 timeout -k 5 "$TESTS_LEFT" "$PY" -m pytest -q -p no:cacheprovider \
  -m "$MARK" -rfE > "$OUT/tests.txt" 2>&1
rc=$?
read -r PASSED FAILED < <("$PY" - "$OUT/tests.txt" <<'EOF'
import re, sys
text = open(sys.argv[1], errors="replace").read()
counts = {k: int(n) for n, k in re.findall(r"(\d+) (passed|failed|errors?)", text.splitlines()[-1]
                                             if text.strip() else "")}
if not counts:   # cut short: count the progress characters of pytest -q
    progress = "".join(line.split(" [")[0] for line in text.splitlines()
                       if re.fullmatch(r"[.FEsxX]+( +\[ *\d+%\])?", line))
    counts = {"passed": progress.count("."), "failed": progress.count("F"),
              "error": progress.count("E")}
print(counts.get("passed", 0), counts.get("failed", 0) + counts.get("error", 0)
      + counts.get("errors", 0))
EOF
)
TIMED_OUT=0
[ $rc -eq 124 ] || [ $rc -eq 137 ] && TIMED_OUT=1
grep -E '^(FAILED|ERROR) ' "$OUT/tests.txt" | head -n 20 | sed 's/^/  /'
say "  $PASSED passed, $FAILED failed$([ $TIMED_OUT = 1 ] && echo ", cut short after $TESTS_LEFT s") ($OUT/tests.txt)"

# -- summary ------------------------------------------------------------------------------
STATUS=OK
[ "$FAILED" != 0 ] || [ "$PASSED" = 0 ] && STATUS=FAIL
[ $TIMED_OUT = 1 ] && STATUS=FAIL
[ -n "${REF_FAILED:-}" ] || [ "$REF_OK" != "$REF_ALL" ] || [ "$REF_MESSAGES" != 0 ] && STATUS=FAIL
[ "$FPS" = "?" ] && STATUS=FAIL
say "done in $(( $(date +%s) - START )) s"
echo "gpu_check: $DEVICE_NAME: tests $PASSED passed/$FAILED failed$([ $TIMED_OUT = 1 ] && echo ' (cut short)'), reference $REF_OK/$REF_ALL within bounds$REF_NOTE, demo $FPS fps, $STATUS"
[ $STATUS = OK ]
