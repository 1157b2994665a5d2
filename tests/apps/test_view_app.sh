#!/usr/bin/env bash
# Shell test of pcl_spnerf_view on a small synthetic segmentation folder: no display -> exit 1
# with the hint; --snapshot (every mode) under xvfb-run -> a PNG; the PCLVisualizer window opens
# and closes under Xvfb; bad folders / missing files -> exit 2 naming the file.
# Env: BIN (apps build dir), SRC (source tree).
set -u
: "${BIN:?}" "${SRC:?}"
APP="$BIN/pcl_spnerf_view"
WITH_DISPLAY="$SRC/tests/tools/with_display.sh"
WORK=$(mktemp -d "${TMPDIR:-/tmp}/spnerf_view.XXXXXX")
trap 'rm -rf "$WORK"' EXIT
fail=0
ok () { echo "ok: $1"; }
bad () { echo "FAIL: $1"; fail=1; }

# A tiny room: floor (class 1), a wall (class 0), a box (class 2); superpoints = 0.5 m cells;
# relevancy = closeness to the box.
make_scene () { # dir [no_sp] [no_rel]
  python3 - "$@" <<'PY'
import math, os, sys
d = sys.argv[1]; os.makedirs(d, exist_ok=True)
pts = []
for i in range(40):
    for j in range(40):
        pts.append((i * 0.05, j * 0.05, 0.0, 1))          # floor
        pts.append((0.0, i * 0.05, j * 0.03, 0))          # wall
for i in range(12):
    for j in range(12):
        for k in range(12):
            if min(i, j, k) == 0 or max(i, j, k) == 11:
                pts.append((0.8 + i * 0.04, 0.8 + j * 0.04, k * 0.04, 2))  # box surface
def ply(path, prop, typ, vals):
    with open(path, "w") as f:
        f.write("ply\nformat ascii 1.0\nelement vertex %d\n" % len(pts))
        f.write("property float x\nproperty float y\nproperty float z\n")
        f.write("property uchar red\nproperty uchar green\nproperty uchar blue\n")
        f.write("property %s %s\nend_header\n" % (typ, prop))
        for (x, y, z, l), v in zip(pts, vals):
            f.write("%g %g %g %d %d %d %s\n" % (x, y, z, 90 + 50 * l, 120, 200 - 40 * l, v))
ply(os.path.join(d, "labeled.ply"), "label", "int", [str(p[3]) for p in pts])
if "no_sp" not in sys.argv:
    ply(os.path.join(d, "superpoints.ply"), "superpoint", "int",
        [str(int(p[0] / 0.5) + 10 * int(p[1] / 0.5) + 100 * int(p[2] / 0.5)) for p in pts])
if "no_rel" not in sys.argv:
    ply(os.path.join(d, "relevancy.ply"), "relevancy", "float",
        ["%.4f" % math.exp(-((p[0] - 1.0) ** 2 + (p[1] - 1.0) ** 2)) for p in pts])
open(os.path.join(d, "classes.txt"), "w").write("wall\nfloor\nchair\n")
PY
}
make_scene "$WORK/out"
make_scene "$WORK/bare" no_sp no_rel

png_ok () { # file: a PNG of the expected size, not a blank picture
  python3 - "$1" "$2" "$3" <<'PY'
import struct, sys, zlib
b = open(sys.argv[1], "rb").read()
assert b[:8] == b"\x89PNG\r\n\x1a\n", "not a PNG"
w, h = struct.unpack(">II", b[16:24])
assert (w, h) == (int(sys.argv[2]), int(sys.argv[3])), (w, h)
assert len(b) > 8000, "suspiciously small (blank?) PNG: %d bytes" % len(b)
PY
}
no_tmp () { [ -z "$(ls -A "$1" | grep '\.tmp\.')" ]; }

# 1. no display, no --snapshot: exit 1 with the hint, never a crash or a hang
env -u DISPLAY timeout 60 "$APP" "$WORK/out" > "$WORK/o.txt" 2> "$WORK/e.txt"
rc=$?
if [ $rc -eq 1 ] && grep -q "pcl_spnerf_view: no display available (DISPLAY is not set); use --snapshot out.png or run under xvfb-run" "$WORK/e.txt"; then
  ok "no display: exit 1 with the hint"
else bad "no display (rc=$rc: $(cat "$WORK/e.txt"))"; fi
DISPLAY=:4711 timeout 60 "$APP" "$WORK/out" > /dev/null 2> "$WORK/e.txt"
rc=$?
if [ $rc -eq 1 ] && grep -q "no display available (cannot open DISPLAY=:4711)" "$WORK/e.txt"; then
  ok "unreachable display: exit 1"
else bad "unreachable display (rc=$rc: $(cat "$WORK/e.txt"))"; fi

# 2. --snapshot without a display: exit 1, nothing written
env -u DISPLAY timeout 60 "$APP" "$WORK/out" --snapshot "$WORK/nd.png" > /dev/null 2> "$WORK/e.txt"
rc=$?
if [ $rc -eq 1 ] && grep -q "no X display" "$WORK/e.txt" && [ ! -e "$WORK/nd.png" ]; then
  ok "snapshot without display: exit 1"
else bad "snapshot without display (rc=$rc: $(cat "$WORK/e.txt"))"; fi

# 3. --snapshot under Xvfb, every mode
for mode in labels superpoints relevancy rgb; do
  env -u DISPLAY timeout 120 "$WITH_DISPLAY" "$APP" "$WORK/out" --snapshot "$WORK/$mode.png" \
      --mode $mode --width 640 --height 480 > "$WORK/o.txt" 2> "$WORK/e.txt"
  rc=$?
  if [ $rc -eq 0 ] && [ -s "$WORK/$mode.png" ] && png_ok "$WORK/$mode.png" 640 480 && \
     grep -q "wrote $WORK/$mode.png" "$WORK/o.txt"; then
    ok "snapshot --mode $mode"
  else bad "snapshot --mode $mode (rc=$rc: $(cat "$WORK/e.txt"))"; fi
done
[ -n "${PCL_SPNERF_VIZ_KEEP:-}" ] && mkdir -p "$PCL_SPNERF_VIZ_KEEP" && \
  for mode in labels superpoints relevancy rgb; do cp "$WORK/$mode.png" "$PCL_SPNERF_VIZ_KEEP/view_$mode.png"; done
no_tmp "$WORK" && ok "no temporary files" || bad "temporary files left"

# 4. the PCLVisualizer window opens (under Xvfb), prints the keys and closes
env -u DISPLAY timeout 120 "$WITH_DISPLAY" "$APP" "$WORK/out" --exit-after-frames 5 --width 320 --height 240 \
    > "$WORK/o.txt" 2> "$WORK/e.txt"
rc=$?
if [ $rc -eq 0 ] && grep -q "keys: l = semantic labels, s = superpoints, r = relevancy" "$WORK/o.txt"; then
  ok "window mode under Xvfb"
else bad "window mode (rc=$rc: $(cat "$WORK/o.txt" "$WORK/e.txt"))"; fi

env -u DISPLAY timeout 120 "$WITH_DISPLAY" "$APP" "$WORK/out" --exit-after-frames 8 --simulate-keys slrcl \
    > "$WORK/o.txt" 2> "$WORK/e.txt"
rc=$?
if [ $rc -eq 0 ] && grep -q "showing superpoints" "$WORK/o.txt" && grep -q "showing relevancy" "$WORK/o.txt" && \
   grep -q "showing rgb" "$WORK/o.txt" && grep -q "showing labels" "$WORK/o.txt"; then
  ok "window mode: keys switch the colouring"
else bad "window mode keys (rc=$rc: $(cat "$WORK/o.txt" "$WORK/e.txt"))"; fi
env -u DISPLAY timeout 120 "$WITH_DISPLAY" "$APP" "$WORK/bare" --exit-after-frames 4 --simulate-keys sr \
    > "$WORK/o.txt" 2> "$WORK/e.txt"
rc=$?
if [ $rc -eq 0 ] && grep -q "no superpoints.ply in this folder" "$WORK/o.txt" && grep -q "no relevancy.ply in this folder" "$WORK/o.txt"; then
  ok "window mode: absent layers are reported"
else bad "window mode absent layers (rc=$rc: $(cat "$WORK/o.txt" "$WORK/e.txt"))"; fi

# 5. bad input: exit 2, the message names the file
expect_bad () { # description, expected substring, args...
  local desc=$1 needle=$2; shift 2
  env -u DISPLAY timeout 60 "$APP" "$@" > /dev/null 2> "$WORK/e.txt"
  local rc=$?
  if [ $rc -eq 2 ] && grep -q -- "$needle" "$WORK/e.txt"; then ok "$desc"; else bad "$desc (rc=$rc: $(cat "$WORK/e.txt"))"; fi
}
expect_bad "missing folder" "$WORK/nope: does not exist" "$WORK/nope"
expect_bad "a file, not a folder" "not a folder" "$WORK/out/classes.txt"
mkdir -p "$WORK/empty"
expect_bad "no labeled.ply" "$WORK/empty/labeled.ply: missing" "$WORK/empty"
mkdir -p "$WORK/nocls" && cp "$WORK/out/labeled.ply" "$WORK/nocls/"
expect_bad "no classes.txt" "$WORK/nocls/classes.txt: missing" "$WORK/nocls"
mkdir -p "$WORK/nolabel" && cp "$WORK/out/classes.txt" "$WORK/nolabel/" && cp "$WORK/out/relevancy.ply" "$WORK/nolabel/labeled.ply"
expect_bad "labeled.ply without labels" "labeled.ply: no per-vertex \`label\` property" "$WORK/nolabel"
mkdir -p "$WORK/trunc" && cp "$WORK/out/classes.txt" "$WORK/trunc/" && head -c 2000 "$WORK/out/labeled.ply" > "$WORK/trunc/labeled.ply"
expect_bad "truncated labeled.ply" "$WORK/trunc/labeled.ply" "$WORK/trunc"
expect_bad "superpoints mode without superpoints.ply" "superpoints.ply: missing" "$WORK/bare" --mode superpoints --snapshot "$WORK/x.png"
expect_bad "relevancy mode without relevancy.ply" "relevancy.ply: missing" "$WORK/bare" --mode relevancy --snapshot "$WORK/x.png"
expect_bad "unknown mode" "--mode" "$WORK/out" --mode depth
expect_bad "snapshot into a missing folder" "$WORK/none/x.png" "$WORK/out" --snapshot "$WORK/none/x.png"
[ ! -e "$WORK/x.png" ] && ok "nothing written on bad input" || bad "a PNG was written on bad input"
"$APP" -h > "$WORK/help.txt"; [ $? -eq 0 ] && grep -q -- "--snapshot" "$WORK/help.txt" && ok "help" || bad "help"

[ $fail -eq 0 ] && echo "all view app checks passed" || exit 1
