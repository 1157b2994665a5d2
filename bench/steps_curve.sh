#!/usr/bin/env bash
# mIoU and the fidelity figures (report.json "fidelity") against the number of training steps,
# for the SPNeRF and the LERF recipe on the simulated table's scenes (issue 23 item 6):
#
#   bench/steps_curve.sh [BUILD_DIR] [OUT_DIR]
#   env: STEPS="700 1400 2800"  PRESETS="realistic"  LAYOUTS="living_room office"  SEEDS="1"
#        RESULTS=bench/results/steps_curve.jsonl (rewritten)  JOBS=2
#
# A schedule of N steps: stage 2 (L_lang) from N/4, stage 3 (L_c_batch, L_density) from N/2,
# on top of bench/simulated_table/PRESET.json. Per (preset, scene, N): spnerf, spnerf
# calibrated and the SPNeRF field read per point (one training), lerf-pointwise (LERF's recipe);
# per scene once: fusion2d, fusion2d superpoints (calibrated too). Every JSON line holds the
# command that reproduces it (run from the repository root with BUILD and OUT set).
set -euo pipefail
HERE=$(cd "$(dirname "$0")" && pwd)
ROOT=$(cd "$HERE/.." && pwd)
BUILD_ARG=$(cd "${1:-$ROOT/build}" && pwd)
OUT_ROOT=${2:-$ROOT/out/steps_curve}
[ -x "$BUILD_ARG/apps/pcl_spnerf_segment" ] || { echo "error: $BUILD_ARG/apps/pcl_spnerf_segment not found" >&2; exit 2; }
STEPS=${STEPS:-"700 1400 2800"}
PRESETS=${PRESETS:-"realistic"}
LAYOUTS=${LAYOUTS:-"living_room office"}
SEEDS=${SEEDS:-"1"}
RESULTS=${RESULTS:-$ROOT/bench/results/steps_curve.jsonl}
JOBS=${JOBS:-2}
mkdir -p "$OUT_ROOT" "$(dirname "$RESULTS")"
cd "$ROOT"
COMMIT=$(git rev-parse --short HEAD 2>/dev/null || echo unknown)
git diff --quiet HEAD -- pcl_spnerf apps bench/simulated_table 2>/dev/null || COMMIT="$COMMIT+dirty"
export OUT_ROOT BUILD_ARG COMMIT HERE STEPS

# The committed config of a (preset, steps): written under bench/steps_curve/ so that commands
# stay self-contained.
mkdir -p "$ROOT/bench/steps_curve"
for preset in $PRESETS; do for n in $STEPS; do
  python3 - "$ROOT/bench/simulated_table/$preset.json" "$n" > "$ROOT/bench/steps_curve/${preset}_$n.json" <<'PY'
import json, sys
c = json.load(open(sys.argv[1]))
n = int(sys.argv[2])
c["train"].update({"steps": n, "language_start": n // 4, "consistency_start": n // 2})
print(json.dumps(c, indent=1))
PY
  python3 - "$ROOT/bench/steps_curve/${preset}_$n.json" > "$ROOT/bench/steps_curve/${preset}_${n}_calibrated.json" <<'PY'
import json, sys
c = json.load(open(sys.argv[1]))
c.setdefault("merge", {})["calibrated"] = True
c.setdefault("baseline", {})["calibrated"] = True
print(json.dumps(c, indent=1))
PY
done
  python3 - "$ROOT/bench/simulated_table/$preset.json" > "$ROOT/bench/steps_curve/${preset}_fusion_calibrated.json" <<'PY'
import json, sys
c = json.load(open(sys.argv[1]))
c.setdefault("baseline", {})["calibrated"] = True
print(json.dumps(c, indent=1))
PY
done

run_one () { # preset layout seed steps row dir config method-args...
  local preset=$1 layout=$2 seed=$3 steps=$4 row=$5 dir=$6 cfg=$7; shift 7
  local geo
  case $preset in
    hard) geo="--depth-noise 0.02 --depth-holes 0.1 --pose-jitter 0.02,1" ;;
    *)    geo="--depth-noise 0.01 --depth-holes 0.05 --pose-jitter 0.01,0.5" ;;
  esac
  local cmd="\$BUILD/apps/pcl_spnerf_segment --demo \$OUT --layout $layout --seed $seed --views 28 --points 20000 --holdout-every 7 $geo --config $cfg --no-renders --threads 1 $*"
  echo "== $preset $layout s$seed N=$steps: $row"
  BUILD="$BUILD_ARG" OUT="$dir" bash -c "$cmd" > "$dir.$(echo "$row" | tr -c 'A-Za-z0-9\n' '_').log" 2>&1 || { echo "FAILED: $cmd" >&2; exit 1; }
  python3 - "$dir/report.json" "$preset" "$layout" "$seed" "$steps" "$row" "$COMMIT" "$cmd" >> "$(dirname "$dir")/results.jsonl" <<'PY'
import json, sys
r = json.load(open(sys.argv[1]))
m = r["metrics"]
print(json.dumps({"preset": sys.argv[2], "layout": sys.argv[3], "seed": int(sys.argv[4]),
                  "steps": int(sys.argv[5]) if sys.argv[5] != "-" else None, "row": sys.argv[6],
                  "miou": m["miou"], "macc": m["macc"], "fidelity": r.get("fidelity"),
                  "seconds": r["seconds_total"], "train_seconds": r["stages"].get("train", {}).get("seconds"),
                  "commit": sys.argv[7], "command": sys.argv[8]}))
PY
}

scene () { # preset layout seed
  local preset=$1 layout=$2 seed=$3 d="$OUT_ROOT/$1/${2}_s$3"
  mkdir -p "$d"
  : > "$d/results.jsonl"
  run_one "$preset" "$layout" "$seed" - "fusion2d" "$d/fusion" "bench/simulated_table/$preset.json" --method fusion2d
  run_one "$preset" "$layout" "$seed" - "fusion2d superpoints" "$d/fusion" "bench/simulated_table/$preset.json" --method fusion2d-superpoints
  run_one "$preset" "$layout" "$seed" - "fusion2d superpoints calibrated" "$d/fusion" "bench/steps_curve/${preset}_fusion_calibrated.json" --method fusion2d-superpoints
  for n in $STEPS; do
    local cfg="bench/steps_curve/${preset}_$n.json"
    run_one "$preset" "$layout" "$seed" "$n" "spnerf" "$d/spnerf_$n" "$cfg" --method spnerf
    run_one "$preset" "$layout" "$seed" "$n" "spnerf calibrated" "$d/spnerf_$n" "bench/steps_curve/${preset}_${n}_calibrated.json" --method spnerf
    run_one "$preset" "$layout" "$seed" "$n" "pointwise" "$d/spnerf_$n" "$cfg" --method pointwise
    run_one "$preset" "$layout" "$seed" "$n" "lerf pointwise" "$d/lerf_$n" "$cfg" --method lerf-pointwise
  done
}
export -f scene run_one
t0=$(date +%s)
for preset in $PRESETS; do for layout in $LAYOUTS; do for seed in $SEEDS; do echo "$preset $layout $seed"; done; done; done \
  | xargs -P "$JOBS" -L 1 bash -c 'scene "$0" "$1" "$2"'
: > "$RESULTS"
for preset in $PRESETS; do for layout in $LAYOUTS; do for seed in $SEEDS; do
  cat "$OUT_ROOT/$preset/${layout}_s$seed/results.jsonl" >> "$RESULTS"
done; done; done
echo "curve: $(( $(date +%s) - t0 )) s for $(wc -l < "$RESULTS") runs"
