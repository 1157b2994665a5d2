#!/usr/bin/env bash
# SPNeRF training end to end (pcl_spnerf_segment) on the demo scene (simulated features) and on
# the real ICL-NUIM sample (dense extractor on the tiny random-weight CLIP of the fixtures: the
# shapes and the cost of the pipeline, not CLIP results), with time per stage and peak memory.
#
# Usage: bash bench/language_training.sh OUT [short|full] [demo|icl|both]
#   short: 150 steps (50 per stage of the schedule) -> seconds per step of each stage
#   full:  the default schedule (3000 steps: 600 RGB, 1200 + language, 1200 + consistency/density)
# Env: BUILD_DIR (default build), THREADS (default 2), SHARED (default ../shared).
# Run it on an idle machine. Prints one line per run; details in OUT/<run>/report.json.
set -euo pipefail
ROOT=$(cd "$(dirname "$0")/.." && pwd)
OUT=${1:?usage: bench/language_training.sh OUT [short|full] [demo|icl|both]}
MODE=${2:-short}
WHICH=${3:-both}
BUILD_DIR=${BUILD_DIR:-$ROOT/build}
THREADS=${THREADS:-2}
SHARED=${SHARED:-$ROOT/../shared}
BIN=$BUILD_DIR/apps
mkdir -p "$OUT"
case "$MODE" in
  short) echo '{"train": {"steps": 150, "language_start": 50, "consistency_start": 100}}' > "$OUT/config.json" ;;
  full) echo '{}' > "$OUT/config.json" ;;
  *) echo "mode must be short or full" >&2; exit 2 ;;
esac
printf "wall\nfloor\nceiling\nsofa\ntable\nchair\nlamp\ncabinet\nwindow\npicture\n" > "$OUT/icl_classes.txt"

run () {  # name, args...
  local name=$1; shift
  rm -rf "$OUT/$name"
  /usr/bin/time -v "$BIN/pcl_spnerf_segment" "$@" --config "$OUT/config.json" --threads "$THREADS" --seed 1 \
    --out "$OUT/$name" > "$OUT/$name.log" 2> "$OUT/$name.err" || { tail -5 "$OUT/$name.err"; exit 1; }
  python3 - "$OUT/$name" "$OUT/$name.err" <<'PY'
import json, re, sys
d, err = sys.argv[1], sys.argv[2]
r = json.load(open(d + "/report.json"))
st = r["stages"]
wall = re.search(r"Elapsed \(wall clock\) time.*: (\S+)", open(err).read()).group(1)
rss = int(re.search(r"Maximum resident set size \(kbytes\): (\d+)", open(err).read()).group(1)) / 1024 / 1024
per = st["train"].get("per_stage", {})
steps = " ".join(f"{k} {v['steps']}x{v['seconds_per_step']:.3f}s" for k, v in per.items())
stages = " ".join(f"{k} {v['seconds']:.1f}s" for k, v in st.items() if isinstance(v, dict) and "seconds" in v)
feat = st["train"].get("feature_seconds", 0.0)
print(f"{d.rsplit('/', 1)[-1]}: wall {wall}, peak {rss:.2f} GiB | {stages} (features {feat:.1f}s of train) | per step: {steps}")
PY
}

if [ "$WHICH" = demo ] || [ "$WHICH" = both ]; then
  [ -d "$OUT/demo_scene/scene" ] || "$BIN/pcl_spnerf_segment" --demo "$OUT/demo_scene" --scene-only > /dev/null
  run "demo_$MODE" "$OUT/demo_scene/scene" --format synthetic --features simulated
fi
if [ "$WHICH" = icl ] || [ "$WHICH" = both ]; then
  run "icl_$MODE" "$SHARED/data/icl_livingroom" --format icl --classes "$OUT/icl_classes.txt" \
    --clip-weights "$SHARED/fixtures/clip/tiny_vit_b16/model.safetensors" --features dense
fi
