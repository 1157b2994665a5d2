#!/usr/bin/env bash
# The field-fidelity figures (report.json / report.md "fidelity", doc/field.md) on the real
# samples of ../shared/data with the random-weight ViT-B/16-shaped fixture model's dense
# (naclip) features: how well the field reproduces what it is trained on, whatever the
# features are. Random weights: these are not CLIP results and say nothing about segmentation.
#
#   bench/real_fidelity.sh [BUILD_DIR] [OUT_DIR]     env: SHARED (../shared), STEPS (700), THREADS (2)
#
# Runs: Replica room0 (the 20-frame sample, its 51 evaluation classes) and ICL-NUIM living room
# (every 5th frame, 20 of them, a list of indoor classes). Prints each run's fidelity table.
set -euo pipefail
HERE=$(cd "$(dirname "$0")" && pwd)
ROOT=$(cd "$HERE/.." && pwd)
BUILD=$(cd "${1:-$ROOT/build}" && pwd)
OUT=${2:-$ROOT/out/real_fidelity}
SHARED=${SHARED:-$ROOT/../shared}
STEPS=${STEPS:-700}
THREADS=${THREADS:-2}
SEG="$BUILD/apps/pcl_spnerf_segment"
[ -x "$SEG" ] || { echo "error: $SEG not found (build first)" >&2; exit 2; }
MODEL="$SHARED/fixtures/clip/tiny_vit_b16"
export PCL_SPNERF_CLIP_VOCAB="$SHARED/fixtures/clip/bpe_simple_vocab_16e6.txt.gz"
mkdir -p "$OUT"
python3 - "$SHARED/data/replica_labels/replica_classes.json" "$OUT/replica_classes.txt" <<'PY'
import json, sys
c = json.load(open(sys.argv[1]))
open(sys.argv[2], "w").write("".join(e["name"] + "\n" for e in sorted(c["classes"], key=lambda e: e["reduced_id"])))
PY
printf '%s\n' wall floor ceiling sofa table chair cabinet window door picture lamp plant shelf pillow rug > "$OUT/indoor_classes.txt"
python3 - "$STEPS" > "$OUT/config.json" <<'PY'
import json, sys
n = int(sys.argv[1])
print(json.dumps({"train": {"steps": n, "language_start": n // 4, "consistency_start": n // 2,
                            "language_rays_per_batch": 1024,
                            "trainer": {"rays_per_batch": 2048, "depth_guided": True},
                            "radiance": {"encoding": {"n_levels": 12, "log2_hashmap_size": 17}}}}))
PY
run () { # name scene-args...
  local name=$1; shift
  echo "== $name"
  "$SEG" "$@" --clip-weights "$MODEL/model.safetensors" --clip-config "$MODEL/open_clip_config.json" --features naclip \
    --config "$OUT/config.json" --no-renders --threads "$THREADS" --out "$OUT/$name" > "$OUT/$name.log" 2>&1 \
    || { tail -5 "$OUT/$name.log"; echo "FAILED: $name" >&2; exit 1; }
  sed -n '/^## Field fidelity/,/^## /p' "$OUT/$name/report.md" | sed '$d'
}
run replica_room0 "$SHARED/data/replica_room0_mini" --format replica --scene room0 --classes "$OUT/replica_classes.txt"
run icl_livingroom "$SHARED/data/icl_livingroom" --format icl --classes "$OUT/indoor_classes.txt" --stride 5 --max-frames 20
