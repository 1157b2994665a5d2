#!/usr/bin/env bash
# Radiance-field training benchmark (issue #5): kernel throughput (bench_field), held-out PSNR
# curve and time to 25 / 30 dB on the demo scene, PSNR reached in a fixed budget on the real
# ICL-NUIM and Replica samples of ../shared/data. Prints one summary table at the end.
#
# Usage: bench/field_training.sh [OUT_DIR] [SECONDS]     (from the repository root, after a build)
#   OUT_DIR  default /tmp/spnerf_field_bench;  SECONDS  training budget per run (default 300)
# Env: BUILD_DIR (default build), THREADS (default 2), SHARED (default ../shared), SKIP_KERNELS=1
set -euo pipefail
ROOT=$(cd "$(dirname "$0")/.." && pwd)
BUILD_DIR=${BUILD_DIR:-$ROOT/build}
OUT=${1:-/tmp/spnerf_field_bench}
BUDGET=${2:-300}
THREADS=${THREADS:-2}
SHARED=${SHARED:-$ROOT/../shared}
BIN=$BUILD_DIR/apps
mkdir -p "$OUT"
export OMP_NUM_THREADS=$THREADS
if [ "${SKIP_KERNELS:-0}" != 1 ]; then
  "$BUILD_DIR/bench/bench_field" --benchmark_counters_tabular=true > "$OUT/bench_field.txt" 2>&1
fi
[ -d "$OUT/demo/scene" ] || "$BIN/pcl_spnerf_segment" --demo "$OUT/demo" --scene-only > /dev/null
run () {  # name, extra args...
  local name=$1; shift
  /usr/bin/time -v "$BIN/pcl_spnerf_train" "$@" --out "$OUT/$name" --steps 1000000 --max-seconds "$BUDGET" \
    --threads "$THREADS" --seed 1 > "$OUT/$name.log" 2> "$OUT/$name.err" || { tail -5 "$OUT/$name.err"; exit 1; }
  grep "Maximum resident" "$OUT/$name.err" | awk '{print $6}' > "$OUT/$name.maxrss_kb"
}
run demo "$OUT/demo/scene" --format synthetic --eval-every 100
run icl "$SHARED/data/icl_livingroom" --format icl --holdout-every 30
run replica "$SHARED/data/replica_room0_mini" --format replica --scene room0
python3 - "$OUT" <<'PY'
import json, os, sys
out = sys.argv[1]
print(f"{'run':8} {'steps':>7} {'train s':>8} {'rays/s':>9} {'samples/s':>10} {'PSNR dB':>8} {'to 25 dB':>9} {'to 30 dB':>9} {'peak MiB':>9}")
for name in ("demo", "icl", "replica"):
    r = json.load(open(os.path.join(out, name, "report.json")))
    rss = int(open(os.path.join(out, name + ".maxrss_kb")).read().strip() or 0) / 1024
    t = r.get("seconds_to_psnr", {})
    f = lambda v: "-" if v is None else f"{v:.0f} s"
    print(f"{name:8} {r['steps']:>7} {r['seconds']:>8.0f} {r['rays_per_second']:>9.0f} {r['samples_per_second']:>10.0f} "
          f"{r['psnr_heldout']:>8.2f} {f(t.get('25')) if t else 'n/a':>9} {f(t.get('30')) if t else 'n/a':>9} {rss:>9.0f}")
PY
