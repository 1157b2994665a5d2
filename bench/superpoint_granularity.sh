#!/usr/bin/env bash
# mIoU against the number of superpoints (issue 18 item 3): SPNeRF and the superpoint-voted
# fusion row over a sweep of the point-cloud graph cut's max_segment_size (and k_threshold),
# on the scenes and schedule of bench/simulated_table.sh (preset realistic). SIMULATED features.
# The count of superpoints on these clouds hardly moves with k_threshold (59-65 for k from
# 0.0025 to 0.04, measured): flat walls and floors join whatever k is. max_segment_size (no join
# may exceed it; 0 = none, the Segmentator) is the knob that sets the granularity.
#
#   bench/superpoint_granularity.sh [BUILD_DIR] [OUT_DIR]
#   env: KS="0.01"  MAXS="0 600 300 150 75"  LAYOUTS="living_room office"  SEEDS="1 2"  JOBS=2
#        RESULTS=bench/results/superpoint_granularity.jsonl (rewritten)
set -euo pipefail
HERE=$(cd "$(dirname "$0")" && pwd)
ROOT=$(cd "$HERE/.." && pwd)
BUILD_ARG=$(cd "${1:-$ROOT/build}" && pwd)
OUT_ROOT=${2:-$ROOT/out/superpoint_granularity}
KS=${KS:-"0.01"}
MAXS=${MAXS:-"0 600 300 150 75"}
LAYOUTS=${LAYOUTS:-"living_room office"}
SEEDS=${SEEDS:-"1 2"}
JOBS=${JOBS:-2}
RESULTS=${RESULTS:-$ROOT/bench/results/superpoint_granularity.jsonl}
mkdir -p "$OUT_ROOT" "$(dirname "$RESULTS")"
cd "$ROOT"
COMMIT=$(git rev-parse --short HEAD 2>/dev/null || echo unknown)
one () { # layout seed k max
  local layout=$1 seed=$2 k=$3 mn=$4 d="$OUT_ROOT/${1}_s$2_k$3_m$4"
  mkdir -p "$d"
  : > "$d/results.jsonl"
  for row in spnerf fusion2d-superpoints; do
    local cfg="python3 -c 'import json, sys; c = json.load(open(\"bench/simulated_table/realistic.json\")); c[\"superpoints\"] = {\"k_threshold\": $k, \"max_segment_size\": $mn}; json.dump(c, open(sys.argv[1], \"w\"))' \$OUT/config.json"
    local cmd="mkdir -p \$OUT && $cfg && \$BUILD/apps/pcl_spnerf_segment --demo \$OUT --layout $layout --seed $seed --views 28 --points 20000 --holdout-every 7 --depth-noise 0.01 --depth-holes 0.05 --pose-jitter 0.01,0.5 --config \$OUT/config.json --no-renders --threads 1 --method $row"
    BUILD="$BUILD_ARG" OUT="$d/run" bash -c "$cmd" > "$d/$row.log" 2>&1 || { echo "FAILED: $cmd ($d/$row.log)" >&2; return 1; }
    python3 - "$d/run/report.json" "$layout" "$seed" "$k" "$mn" "$row" "$COMMIT" "$cmd" >> "$d/results.jsonl" <<'PY'
import json, sys
r = json.load(open(sys.argv[1]))
print(json.dumps({"layout": sys.argv[2], "seed": int(sys.argv[3]), "k_threshold": float(sys.argv[4]),
                  "max_segment_size": int(sys.argv[5]), "row": sys.argv[6], "superpoints": r["superpoints"],
                  "points": r["points"], "miou": r["metrics"]["miou"], "macc": r["metrics"]["macc"],
                  "seconds": r["seconds_total"], "commit": sys.argv[7], "command": sys.argv[8]}))
PY
  done
}
export -f one
export OUT_ROOT BUILD_ARG COMMIT
for l in $LAYOUTS; do for s in $SEEDS; do for k in $KS; do for m in $MAXS; do echo "$l $s $k $m"; done; done; done; done \
  | xargs -P "$JOBS" -L 1 bash -c 'one "$0" "$1" "$2" "$3"'
: > "$RESULTS"
for l in $LAYOUTS; do for s in $SEEDS; do for k in $KS; do for m in $MAXS; do
  cat "$OUT_ROOT/${l}_s${s}_k${k}_m${m}/results.jsonl" >> "$RESULTS"; done; done; done; done
python3 - "$RESULTS" <<'PY' | tee "$OUT_ROOT/table.md"
import json, sys, statistics as st
rows = [json.loads(l) for l in open(sys.argv[1])]
print("SIMULATED features (preset realistic), mean over %d scenes\n" % len({(r["layout"], r["seed"]) for r in rows}))
print("| k_threshold | max segment size | superpoints (mean) | spnerf mIoU | fusion2d superpoints mIoU |")
print("|---:|---:|---:|---:|---:|")
for k, m in sorted({(r["k_threshold"], r["max_segment_size"]) for r in rows}):
    sel = [r for r in rows if r["k_threshold"] == k and r["max_segment_size"] == m]
    cell = lambda name: "%.1f" % (100 * st.mean(r["miou"] for r in sel if r["row"] == name))
    print("| %g | %d | %.0f | %s | %s |" % (k, m, st.mean(r["superpoints"] for r in sel), cell("spnerf"), cell("fusion2d-superpoints")))
PY
