#!/usr/bin/env bash
# The paper's Tables 1-2 on the SIMULATED benchmark (generated scenes, simulated CLIP-like
# features — not CLIP): SPNeRF, its three ablations and the three baselines, over several
# layouts and seeds, printed as mean ± std of mIoU / mAcc (OpenNeRF protocol).
#
#   bench/simulated_table.sh [BUILD_DIR] [OUT_DIR]
#   env: LAYOUTS="living_room office"  SEEDS="1 2 3"  VIEWS=30  POINTS=30000  CONFIG=file.json
#
# Runs share training where the method allows it (the stage manifest of pcl_spnerf_segment
# skips a training whose inputs and settings did not change): per layout and seed one field
# with and one without the consistency loss, and one trained with the LERF recipe. Expected
# run time on 2 cores: ~4 min per training, ~75 min for the default 2 layouts x 3 seeds.
set -euo pipefail
HERE=$(cd "$(dirname "$0")" && pwd)
BUILD=${1:-$HERE/../build}
OUT=${2:-$HERE/../out/simulated_table}
SEG="$BUILD/apps/pcl_spnerf_segment"
[ -x "$SEG" ] || { echo "error: $SEG not found (build the project first)" >&2; exit 2; }
LAYOUTS=${LAYOUTS:-"living_room office"}
SEEDS=${SEEDS:-"1 2 3"}
VIEWS=${VIEWS:-30}
POINTS=${POINTS:-30000}
mkdir -p "$OUT"
CONFIG=${CONFIG:-$OUT/bench_config.json}
if [ ! -f "$CONFIG" ]; then
  cat > "$CONFIG" <<'EOF'
{"train": {"steps": 800, "language_start": 160, "consistency_start": 480, "language_rays_per_batch": 512,
           "trainer": {"rays_per_batch": 1024}, "language": {"out_dim": 128}},
 "simulated": {"dim": 128}}
EOF
fi
RESULTS="$OUT/results.jsonl"
: > "$RESULTS"
run () { # layout seed label dir args...
  local layout=$1 seed=$2 label=$3 dir=$4; shift 4
  mkdir -p "$(dirname "$dir")"
  echo "== $layout seed $seed: $label"
  "$SEG" --demo "$dir" --layout "$layout" --seed "$seed" --views "$VIEWS" --points "$POINTS" --config "$CONFIG" \
    --no-renders "$@" > "$dir.${label//[^A-Za-z0-9]/_}.log" 2>&1 \
    || { echo "FAILED, see $dir.${label//[^A-Za-z0-9]/_}.log" >&2; exit 1; }
  python3 - "$dir/report.json" "$layout" "$seed" "$label" >> "$RESULTS" <<'PY'
import json, sys
r = json.load(open(sys.argv[1]))
print(json.dumps({"layout": sys.argv[2], "seed": int(sys.argv[3]), "row": sys.argv[4],
                  "miou": r["metrics"]["miou"], "macc": r["metrics"]["macc"], "seconds": r["seconds_total"]}))
PY
}
for layout in $LAYOUTS; do
  for seed in $SEEDS; do
    d="$OUT/${layout}_s$seed"
    run "$layout" "$seed" spnerf "$d/full" --method spnerf
    run "$layout" "$seed" "w/o affinity" "$d/full" --method spnerf --ablation no-affinity
    run "$layout" "$seed" "w/o consistency" "$d/nocons" --method spnerf --ablation no-consistency
    run "$layout" "$seed" "w/o both" "$d/nocons" --method spnerf --ablation no-both
    run "$layout" "$seed" "lerf render-project" "$d/lerf" --method lerf-render-project
    run "$layout" "$seed" "lerf pointwise" "$d/lerf" --method lerf-pointwise
    run "$layout" "$seed" "fusion2d (OpenScene-style)" "$d/fusion" --method fusion2d
    run "$layout" "$seed" "fusion2d superpoints" "$d/fusion" --method fusion2d-superpoints
  done
done
python3 - "$RESULTS" <<'PY' | tee "$OUT/table.md"
import json, sys, statistics as st
rows = [json.loads(l) for l in open(sys.argv[1])]
order = ["spnerf", "w/o affinity", "w/o consistency", "w/o both", "lerf render-project", "lerf pointwise",
         "fusion2d (OpenScene-style)", "fusion2d superpoints"]
layouts = sorted({r["layout"] for r in rows})
def cell(vals):
    vals = [100 * v for v in vals if v is not None]
    if not vals: return "-"
    return "%.1f ± %.1f" % (st.mean(vals), st.stdev(vals) if len(vals) > 1 else 0.0)
print("SIMULATED benchmark (simulated CLIP-like features, not CLIP); mean ± std over seeds, OpenNeRF protocol\n")
print("| method | " + " | ".join("%s mIoU | %s mAcc" % (l, l) for l in layouts) + " | all mIoU | all mAcc |")
print("|---|" + "---:|---:|" * (len(layouts) + 1))
for name in order:
    sel = [r for r in rows if r["row"] == name]
    if not sel: continue
    cells = []
    for l in layouts:
        s = [r for r in sel if r["layout"] == l]
        cells += [cell([r["miou"] for r in s]), cell([r["macc"] for r in s])]
    cells += [cell([r["miou"] for r in sel]), cell([r["macc"] for r in sel])]
    print("| %s | %s |" % (name, " | ".join(cells)))
PY
