#!/usr/bin/env bash
# The paper's Tables 1-2 on the SIMULATED benchmark (generated scenes, simulated CLIP-like
# features - not CLIP), every row on the same scenes, paired statistics:
#
#   bench/simulated_table.sh [BUILD_DIR] [OUT_DIR]
#   env: PRESETS="realistic hard"  LAYOUTS="living_room office"  SEEDS="1 2 3 4 5"
#        RESULTS=bench/results/simulated_table.jsonl (rewritten)  JOBS=2 (scenes at a time)
#        ONLY_ROWS="row|row..." (run only these rows, e.g. "pointwise superpoints": a field that
#        is missing is trained first, one already in OUT_DIR is reused)
#
# Rows (doc/baselines.md): spnerf, spnerf w/o affinity, spnerf w/o consistency, spnerf w/o both,
# lerf render-project, lerf pointwise, fusion2d, fusion2d superpoints, and the two label-free
# calibrated readouts that are not the paper's (spnerf calibrated, fusion2d superpoints
# calibrated: bench/simulated_table/PRESET_calibrated.json), plus the SPNeRF field read per point
# (pointwise) and voted per superpoint as fusion2d superpoints votes (pointwise superpoints, a
# diagnostic, doc/baselines.md). Per scene (layout, seed)
# and preset, rows of one training recipe run one after the other in one folder, so the stage
# manifest trains each field once (3 trainings: SPNeRF, SPNeRF w/o consistency, LERF).
#
# Every run appends one JSON line to RESULTS with its `command`: self-contained, run from the
# repository root with BUILD (the build folder) and OUT (an empty folder) set, it writes the
# run's report.json into $OUT and gives the same numbers (in an empty folder it trains its field
# itself). Runs use one thread (--threads 1: bit-for-bit deterministic training), JOBS scenes at
# a time. The scene and the configs come from the command line and the committed
# bench/simulated_table/*.json. bench/simulated_table_stats.py turns RESULTS into the table.
set -euo pipefail
HERE=$(cd "$(dirname "$0")" && pwd)
ROOT=$(cd "$HERE/.." && pwd)
BUILD_ARG=$(cd "${1:-$ROOT/build}" && pwd)
OUT_ROOT=${2:-$ROOT/out/simulated_table}
[ -x "$BUILD_ARG/apps/pcl_spnerf_segment" ] || { echo "error: $BUILD_ARG/apps/pcl_spnerf_segment not found (build first)" >&2; exit 2; }
PRESETS=${PRESETS:-"realistic hard"}
LAYOUTS=${LAYOUTS:-"living_room office"}
SEEDS=${SEEDS:-"1 2 3 4 5"}
RESULTS=${RESULTS:-$ROOT/bench/results/simulated_table.jsonl}
mkdir -p "$OUT_ROOT" "$(dirname "$RESULTS")"
JOBS=${JOBS:-2}
cd "$ROOT"
COMMIT=$(git rev-parse --short HEAD 2>/dev/null || echo unknown)
git diff --quiet HEAD -- pcl_spnerf apps bench/simulated_table 2>/dev/null || COMMIT="$COMMIT+dirty"

# The scene of a preset: scene size and geometry noise are in the command; the schedule and the
# feature simulation in bench/simulated_table/PRESET.json.
scene_args () { # preset layout seed
  local geo
  case $1 in
    hard) geo="--depth-noise 0.02 --depth-holes 0.1 --pose-jitter 0.02,1" ;;
    *)    geo="--depth-noise 0.01 --depth-holes 0.05 --pose-jitter 0.01,0.5" ;;
  esac
  echo "--layout $2 --seed $3 --views 28 --points 20000 --holdout-every 7 $geo --config bench/simulated_table/$1$4.json --no-renders --threads 1"
}

run_row () { # preset layout seed row dir config-suffix method-args...
  local preset=$1 layout=$2 seed=$3 row=$4 dir=$5 suffix=$6; shift 6
  if [ -n "${ONLY_ROWS:-}" ] && ! printf '%s\n' "$ONLY_ROWS" | tr '|' '\n' | grep -qxF "$row"; then return 0; fi
  local cmd="\$BUILD/apps/pcl_spnerf_segment --demo \$OUT $(scene_args "$preset" "$layout" "$seed" "$suffix") $*"
  local log="$dir.$(echo "$row" | tr -c 'A-Za-z0-9\n' '_').log"
  mkdir -p "$(dirname "$dir")"
  echo "== $preset $layout s$seed: $row"
  BUILD="$BUILD_ARG" OUT="$dir" bash -c "$cmd" > "$log" 2>&1 || { echo "FAILED: $cmd (log $log)" >&2; exit 1; }
  python3 - "$dir/report.json" "$preset" "$layout" "$seed" "$row" "$COMMIT" "$cmd" >> "$(dirname "$dir")/results.jsonl" <<'PY'
import json, sys
r = json.load(open(sys.argv[1]))
m = r["metrics"]
print(json.dumps({"layout": sys.argv[3], "seed": int(sys.argv[4]), "preset": sys.argv[2], "row": sys.argv[5],
                  "miou": m["miou"], "macc": m["macc"],
                  "per_class_iou": {c["class"]: c["iou"] for c in m["per_class"]},
                  "seconds": r["seconds_total"], "train_skipped": r["stages"].get("train", {}).get("skipped"),
                  "heldout_psnr": r.get("heldout_psnr"), "simulated_preset": r.get("simulated_preset"),
                  "fidelity": r.get("fidelity"),
                  "commit": sys.argv[6], "command": sys.argv[7]}))
PY
}

scene () { # preset layout seed: the rows of one scene, in order
  local preset=$1 layout=$2 seed=$3 d="$OUT_ROOT/$1/${2}_s$3"
  mkdir -p "$d"
  : > "$d/results.jsonl"
  run_row "$preset" "$layout" "$seed" "spnerf" "$d/spnerf" "" --method spnerf
  run_row "$preset" "$layout" "$seed" "spnerf w/o affinity" "$d/spnerf" "" --method spnerf --ablation no-affinity
  run_row "$preset" "$layout" "$seed" "spnerf calibrated" "$d/spnerf" "_calibrated" --method spnerf
  run_row "$preset" "$layout" "$seed" "pointwise" "$d/spnerf" "" --method pointwise
  run_row "$preset" "$layout" "$seed" "pointwise superpoints" "$d/spnerf" "" --method pointwise-superpoints
  run_row "$preset" "$layout" "$seed" "spnerf w/o consistency" "$d/nocons" "" --method spnerf --ablation no-consistency
  # not a paper row: the field trained without the density loss of eq. 5 (density_weight 0)
  run_row "$preset" "$layout" "$seed" "spnerf w/o density" "$d/nodensity" "_nodensity" --method spnerf
  # not a paper row: language rays balanced over feature clusters (ray_sampling "balanced")
  run_row "$preset" "$layout" "$seed" "spnerf balanced rays" "$d/balanced" "_balanced" --method spnerf
  run_row "$preset" "$layout" "$seed" "pointwise balanced rays" "$d/balanced" "_balanced" --method pointwise
  run_row "$preset" "$layout" "$seed" "spnerf w/o both" "$d/nocons" "" --method spnerf --ablation no-both
  run_row "$preset" "$layout" "$seed" "lerf render-project" "$d/lerf" "" --method lerf-render-project
  run_row "$preset" "$layout" "$seed" "lerf pointwise" "$d/lerf" "" --method lerf-pointwise
  run_row "$preset" "$layout" "$seed" "fusion2d" "$d/fusion" "" --method fusion2d
  run_row "$preset" "$layout" "$seed" "fusion2d superpoints" "$d/fusion" "" --method fusion2d-superpoints
  run_row "$preset" "$layout" "$seed" "fusion2d superpoints calibrated" "$d/fusion" "_calibrated" --method fusion2d-superpoints
}
export -f scene run_row scene_args
export OUT_ROOT BUILD_ARG COMMIT ONLY_ROWS
t0=$(date +%s)
for preset in $PRESETS; do for layout in $LAYOUTS; do for seed in $SEEDS; do echo "$preset $layout $seed"; done; done; done \
  | xargs -P "$JOBS" -L 1 bash -c 'scene "$0" "$1" "$2"'
: > "$RESULTS"
for preset in $PRESETS; do for layout in $LAYOUTS; do for seed in $SEEDS; do
  cat "$OUT_ROOT/$preset/${layout}_s$seed/results.jsonl" >> "$RESULTS"
done; done; done
echo "table: $(( $(date +%s) - t0 )) s for $(wc -l < "$RESULTS") runs"
python3 "$HERE/simulated_table_stats.py" "$RESULTS" | tee "$OUT_ROOT/table.md"
