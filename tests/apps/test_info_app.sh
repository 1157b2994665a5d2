#!/usr/bin/env bash
# pcl_spnerf_info on the real samples and the ScanNet fixture (JSON keys and values), and its
# bad-input behaviour (exit 2, message naming the file, no JSON written).
set -u
: "${BIN:?}" "${SHARED:?}" "${DATA:?}"
APP="$BIN/pcl_spnerf_info"
WORK=$(mktemp -d "${TMPDIR:-/tmp}/spnerf_info.XXXXXX")
trap 'rm -rf "$WORK"' EXIT
fail=0
ok () { echo "ok: $1"; }
bad () { echo "FAIL: $1"; fail=1; }

check_json () { # file, python expression over j
  python3 - "$1" "$2" <<'PY'
import json, sys
j = json.load(open(sys.argv[1]))
keys = ["frames", "width", "height", "fx", "fy", "cx", "cy", "first_pose", "has_depth", "points", "depth_reprojection_median_m"]
missing = [k for k in keys if k not in j]
assert not missing, f"missing keys {missing}"
assert len(j["first_pose"]) == 16
assert eval(sys.argv[2]), sys.argv[2]
PY
}

if "$APP" "$SHARED/data/replica_room0_mini" --format replica --json "$WORK/r.json" > "$WORK/r.txt" && \
   check_json "$WORK/r.json" 'j["frames"] == 20 and j["width"] == 1200 and j["height"] == 680 and j["fx"] == 600 and abs(j["first_pose"][3] - 3.452987) < 1e-5 and j["has_depth"] and j["points"] == 133517 and j["depth_reprojection_median_m"] < 0.01'; then
  ok "replica sample"
else bad "replica sample"; fi
if "$APP" "$SHARED/data/replica_room0_mini/room0" --format replica --json "$WORK/r2.json" > /dev/null && \
   check_json "$WORK/r2.json" 'j["frames"] == 20'; then ok "replica scene folder"; else bad "replica scene folder"; fi
if "$APP" "$SHARED/data/icl_livingroom" --format icl --json "$WORK/i.json" > /dev/null && \
   check_json "$WORK/i.json" 'j["frames"] == 211 and j["fx"] == 525 and j["cx"] == 319.5 and j["first_pose"][0] == 1 and j["points"] == 207928 and j["depth_reprojection_median_m"] < 0.01'; then
  ok "icl sample"
else bad "icl sample"; fi
if "$APP" "$DATA/scannet_mini/scene0000_00" --format scannet --json "$WORK/s.json" > /dev/null && \
   check_json "$WORK/s.json" 'j["frames"] == 3 and j["width"] == 320 and j["points"] == 14913 and j["depth_reprojection_median_m"] < 0.01'; then
  ok "scannet fixture"
else bad "scannet fixture"; fi
grep -q "camera-to-world" "$WORK/r.txt" && ok "text summary" || bad "text summary"

expect_bad () { # description, expected substring, args...
  local desc=$1 needle=$2; shift 2
  rm -f "$WORK/out.json"
  "$APP" "$@" --json "$WORK/out.json" > /dev/null 2> "$WORK/err.txt"
  local rc=$?
  if [ $rc -eq 2 ] && grep -q -- "$needle" "$WORK/err.txt" && [ ! -e "$WORK/out.json" ] && \
     [ -z "$(ls -A "$WORK" | grep '\.tmp\.')" ]; then ok "$desc"; else bad "$desc (rc=$rc: $(cat "$WORK/err.txt"))"; fi
}
expect_bad "missing folder" "/nonexistent/x" /nonexistent/x --format replica
expect_bad "unknown format" "unknown dataset format" "$SHARED/data/icl_livingroom" --format kitti
expect_bad "unknown flag" "--bogus" "$SHARED/data/icl_livingroom" --format icl --bogus
mkdir -p "$WORK/sc/results"
cp "$SHARED/data/replica_room0_mini/cam_params.json" "$WORK/"
cp "$SHARED/data/replica_room0_mini/room0/results/frame000000.jpg" "$WORK/sc/results/"
echo "1 0 0 0 0 1 0 0 0 0 1 0" > "$WORK/sc/traj.txt"
expect_bad "short trajectory row" "traj.txt" "$WORK/sc" --format replica
"$APP" -h > "$WORK/help.txt"; [ $? -eq 0 ] && grep -q -- "--format" "$WORK/help.txt" && ok "help" || bad "help"

[ $fail -eq 0 ] && echo "all info app checks passed" || exit 1
