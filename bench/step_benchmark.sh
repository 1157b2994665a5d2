#!/usr/bin/env bash
# Whole training steps per stage (build/bench/bench_step) and the PyTorch peer of the radiance
# step (bench/torch_radiance_step.py), alternated ROUNDS times in one run, so that the ratio of
# samples per second is measured side by side on the same machine under the same load.
#
#   bash bench/step_benchmark.sh [OUT_DIR] [ROUNDS (2)] [THREADS (2)]
#
# Needs build/bench/bench_step (cmake --build build --target bench_step) and Debian's
# python3-torch (apt-get install python3-torch) for /usr/bin/python3. Prints one table; the
# JSON of every run lands in OUT_DIR (default /tmp/step_benchmark).
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
root=$(dirname "$here")
out=${1:-/tmp/step_benchmark}
rounds=${2:-2}
threads=${3:-2}
bench=${BENCH_STEP:-$root/build/bench/bench_step}
py=${PYTHON:-/usr/bin/python3}
[ -x "$bench" ] || { echo "step_benchmark.sh: $bench not built (cmake --build build --target bench_step)" >&2; exit 2; }
"$py" -c 'import torch' 2>/dev/null || { echo "step_benchmark.sh: $py has no torch (apt-get install python3-torch)" >&2; exit 2; }
mkdir -p "$out"
lscpu | grep -E '^Model name|^CPU\(s\)' | sed 's/  */ /g'
grep -o -w -E 'avx2|avx512f' /proc/cpuinfo | sort -u | tr '\n' ' '; echo
for r in $(seq 1 "$rounds"); do
  OMP_NUM_THREADS=$threads "$bench" --config default --warmup "${WARMUP:-3}" --steps "${STEPS:-8}" \
    --json "$out/bench_step_$r.json" | sed "s/^/[round $r] /"
  spr=$("$py" -c "import json; s=json.load(open('$out/bench_step_$r.json'))['stages']['1']; print(s['samples_per_step']/4096)")
  "$py" "$here/torch_radiance_step.py" --threads "$threads" --samples-per-ray "$spr" --warmup 1 \
    --steps "${TORCH_STEPS:-3}" --json "$out/torch_$r.json" | sed "s/^/[round $r] /"
done
"$py" - "$out" "$rounds" <<'PY'
import json, statistics, sys
out, rounds = sys.argv[1], int(sys.argv[2])
ratios, rows = [], {}
for r in range(1, rounds + 1):
    b = json.load(open(f"{out}/bench_step_{r}.json"))
    t = json.load(open(f"{out}/torch_{r}.json"))
    s1 = b["stages"]["1"]
    ratios.append(s1["samples_per_second"] / t["samples_per_second"])
    for k, s in b["stages"].items():
        rows.setdefault(k, []).append(s)
    peak = b["peak_in_use_gflops"]
print("\nmedians over %d rounds (%s; peak in use %.1f GFLOP/s measured in the last round)" % (rounds, b["kernels"], peak))
print("| stage | s/step | samples/s | GFLOP/step | GFLOP/s | compute bound | x bound |")
print("|---|---:|---:|---:|---:|---:|---:|")
for k in sorted(rows):
    m = lambda key: statistics.median(s[key] for s in rows[k])
    print("| %s | %.4f | %.0f | %.2f | %.1f | %.1f ms | %.2f |" % (k, m("seconds_per_step"), m("samples_per_second"),
          m("flop_per_step") * 1e-9, m("gflops"), m("compute_bound_seconds") * 1e3, m("times_bound")))
s3, s2 = statistics.median(s["seconds_per_step"] for s in rows.get("3", [{"seconds_per_step": 0}])), \
    statistics.median(s["seconds_per_step"] for s in rows.get("2", [{"seconds_per_step": 1}]))
print("stage 3 / stage 2 per step: %.2f" % (s3 / s2))
print("radiance step (stage 1) vs PyTorch peer, samples/s, per round: %s; median %.2fx"
      % (", ".join("%.2f" % x for x in ratios), statistics.median(ratios)))
PY
