#!/usr/bin/env bash
# Builds the libFuzzer configuration (cmake --preset fuzz -> build-fuzz/) and runs every
# fuzz target for SECONDS each (default 600), then prints per target: executions, coverage
# (libFuzzer's final cov:/ft:), corpus size and crashes (artifacts written).
#
# Usage: fuzz/run_all.sh [SECONDS]                  (from anywhere)
# Env:   BUILD_DIR   build folder (default <repo>/build-fuzz, configured with the fuzz preset)
#        WORK        corpora, artifacts and logs (default $BUILD_DIR/fuzz-work)
#        JOBS        targets run at the same time (default 1)
#        ONLY        space-separated target names (default: every fuzz_* executable)
#        NO_BUILD=1  skip configure + build
#        NICE        niceness of the fuzzers (default 19)
#        FUZZ_SEED   libFuzzer -seed (default: a random one per run). CI sets it, so that its
#                    short pass replays the same mutations each time (up to where the time
#                    limit stops it) instead of failing at random on a new finding; new ground
#                    is covered by the long unseeded runs.
#        SUMMARY_ONLY=1  only print the table of an earlier (or still running) run in $WORK
#        PCL_SPNERF_SHARED_DIR  shared data (default <repo>/../shared), for extra seeds
# Exit status: 0 when no target crashed, 1 otherwise (see $WORK/artifacts/<target>/).
# Reproduce a crash: $BUILD_DIR/fuzz/<target> <artifact>; minimise: add -minimize_crash=1.
set -uo pipefail
SECONDS_PER_TARGET=${1:-600}
ROOT=$(cd "$(dirname "$0")/.." && pwd)
BUILD_DIR=${BUILD_DIR:-$ROOT/build-fuzz}
WORK=${WORK:-$BUILD_DIR/fuzz-work}
JOBS=${JOBS:-1}
NICE=${NICE:-19}
SHARED=${PCL_SPNERF_SHARED_DIR:-$ROOT/../shared}

if [ "${SUMMARY_ONLY:-0}" = 1 ]; then NO_BUILD=1; fi
if [ "${NO_BUILD:-0}" != 1 ]; then
  if [ ! -f "$BUILD_DIR/CMakeCache.txt" ]; then
    (cd "$ROOT" && cmake --preset fuzz -B "$BUILD_DIR") || exit 2
  fi
  cmake --build "$BUILD_DIR" --target fuzzers -j "${BUILD_JOBS:-$(nproc)}" || exit 2
fi
BIN=$BUILD_DIR/fuzz
targets=${ONLY:-$(cd "$BIN" && ls fuzz_* 2>/dev/null | grep -v '\.' | sort)}
[ -n "$targets" ] || { echo "run_all: no fuzz targets in $BIN" >&2; exit 2; }
mkdir -p "$WORK"/{corpus,artifacts,logs,seeds}

# Seeds: the committed text seeds, binary seeds written by the library (make_fuzz_seeds) and a
# few made from the shared real data (not committed: Replica's terms do not allow copies).
[ "${SUMMARY_ONLY:-0}" = 1 ] || "$BIN/make_fuzz_seeds" "$WORK/seeds" > /dev/null || exit 2
if [ "${SUMMARY_ONLY:-0}" != 1 ] && [ -d "$SHARED/data" ]; then
  s=$WORK/seeds
  mkdir -p "$s/fuzz_trajectory" "$s/fuzz_camera_json" "$s/fuzz_labels" "$s/fuzz_ply"
  r=$SHARED/data/replica_room0_mini
  [ -f "$r/room0/traj.txt" ] && head -n 3 "$r/room0/traj.txt" > "$s/fuzz_trajectory/replica_traj_head.txt"
  [ -f "$r/cam_params.json" ] && cp "$r/cam_params.json" "$s/fuzz_camera_json/replica_cam_params.json"
  l=$SHARED/data/replica_labels
  [ -f "$l/replica_classes.json" ] && cp "$l/replica_classes.json" "$s/fuzz_labels/replica_classes.json"
  [ -f "$l/semantic_labels_room0.txt" ] && head -n 200 "$l/semantic_labels_room0.txt" > "$s/fuzz_labels/room0_labels_head.txt"
  [ -f "$r/points.ply" ] && python3 - "$r/points.ply" "$s/fuzz_ply/replica_points_head.ply" <<'PY' 2>/dev/null || true
import re, sys
b = open(sys.argv[1], 'rb').read()
end = b.index(b'end_header\n') + len(b'end_header\n')
hdr = b[:end].decode('ascii')
m = re.search(r'element vertex (\d+)', hdr)
props = [l for l in hdr.split('\n') if l.startswith('property')]
sizes = {'float': 4, 'double': 8, 'uchar': 1, 'char': 1, 'int': 4, 'uint': 4, 'short': 2, 'ushort': 2,
         'float32': 4, 'float64': 8, 'uint8': 1, 'int32': 4, 'uint32': 4}
if 'binary' in hdr and 'list' not in hdr and ' face ' not in hdr:
    stride = sum(sizes[p.split()[1]] for p in props)
    n = 20
    open(sys.argv[2], 'wb').write(hdr.replace(m.group(0), 'element vertex %d' % n).encode() + b[end:end + n * stride])
PY
fi

dict_for () {
  case "$1" in
    fuzz_clip_config|fuzz_camera_json|fuzz_nerfstudio|fuzz_labels|fuzz_safetensors|fuzz_language_field|fuzz_radiance_field) echo "-dict=$ROOT/fuzz/dict/json.dict" ;;
    fuzz_ply) echo "-dict=$ROOT/fuzz/dict/ply.dict" ;;
    fuzz_npy) echo "-dict=$ROOT/fuzz/dict/npy.dict" ;;
  esac
}

run_one () {
  local t=$1 c=$WORK/corpus/$1 a=$WORK/artifacts/$1
  mkdir -p "$c" "$a"
  local seeds=()
  for d in "$ROOT/fuzz/corpus/$t" "$WORK/seeds/$t" "$ROOT/fuzz/regressions/$t"; do
    [ -d "$d" ] && seeds+=("$d")
  done
  # -timeout 10 s per input,
  # 2 GB RSS / malloc limit: a slower input or a bigger allocation is a finding.
  nice -n "$NICE" "$BIN/$t" "$c" "${seeds[@]}" $(dict_for "$t") \
    -max_total_time="$SECONDS_PER_TARGET" -timeout=10 -rss_limit_mb=2048 -malloc_limit_mb=2048 \
    ${FUZZ_SEED:+-seed=$FUZZ_SEED} -print_final_stats=1 -artifact_prefix="$a/" > "$WORK/logs/$t.log" 2>&1
  echo $? > "$WORK/logs/$t.rc"
}

running=0
[ "${SUMMARY_ONLY:-0}" = 1 ] && targets_to_run="" || targets_to_run=$targets
for t in $targets_to_run; do
  run_one "$t" &
  running=$((running + 1))
  if [ "$running" -ge "$JOBS" ]; then wait -n; running=$((running - 1)); fi
done
wait

status=0
printf '%-28s %12s %8s %8s %8s %8s  %s\n' target execs cov ft corpus crashes result
for t in $targets; do
  log=$WORK/logs/$t.log
  if [ ! -f "$log" ]; then printf '%-28s %12s\n' "$t" "not run yet"; continue; fi
  rc=$(cat "$WORK/logs/$t.rc" 2>/dev/null || echo '?')
  execs=$(grep -o 'stat::number_executed_units: [0-9]*' "$log" | awk '{print $2}' | tail -1)
  last=$(grep -E '^#[0-9]+' "$log" | tail -1)
  cov=$(echo "$last" | grep -o 'cov: [0-9]*' | awk '{print $2}')
  ft=$(echo "$last" | grep -o 'ft: [0-9]*' | awk '{print $2}')
  corp=$(echo "$last" | grep -o 'corp: [0-9]*' | awk '{print $2}')
  if [ -z "$execs" ]; then execs=$(echo "$last" | sed -n 's/^#\([0-9]*\).*/\1/p'); fi
  crashes=$(find "$WORK/artifacts/$t" -type f \( -name 'crash-*' -o -name 'leak-*' -o -name 'timeout-*' -o -name 'oom-*' -o -name 'slow-unit-*' \) 2>/dev/null | wc -l)
  result=ok
  [ "$rc" = '?' ] && result="running (last stats line so far)"
  if [ "$crashes" -gt 0 ] || { [ "$rc" != 0 ] && [ "$rc" != '?' ]; }; then
    result="FAIL (rc $rc; $(grep -m1 -oE 'ERROR: [A-Za-z]+: [^ ]+( [^ ]+)?|runtime error: .{0,60}|terminate called.{0,60}|out-of-memory.{0,40}|timeout after.{0,20}' "$log"))"
    status=1
  fi
  printf '%-28s %12s %8s %8s %8s %8s  %s\n' "$t" "${execs:-?}" "${cov:-?}" "${ft:-?}" "${corp:-?}" "$crashes" "$result"
done
echo "logs: $WORK/logs/  artifacts: $WORK/artifacts/"
exit $status
