#!/usr/bin/env bash
# Tables 1 and 2 of the paper on real data: the 8 NICE-SLAM Replica scenes (office0-4,
# room0-2, 200 frames each), OpenNeRF's per-vertex labels, the real OpenCLIP ViT-B/16 weights.
#
#   bench/replica_table1.sh REPLICA_DIR LABELS_DIR WEIGHTS [OUT_DIR]
#
#   REPLICA_DIR  NICE-SLAM's Replica download (cam_params.json, <scene>/results, <scene>_mesh.ply)
#   LABELS_DIR   OpenNeRF's datasets/replica_gt_semantics (semantic_labels_<scene>.txt, raw Replica ids)
#   WEIGHTS      open_clip_model.safetensors of laion/CLIP-ViT-B-16-laion2B-s34B-b88K (doc/clip.md);
#                its open_clip_config.json beside it (or CLIP_CONFIG=...)
#   env: SCENES="office0 ... room2"  FEATURES=pyramid  CLOUD="{scene}_mesh.ply"  EXTRA="--max-frames 200"
#        CONFIG=run.json  CLASSES_JSON=<replica_classes.json of the OpenNeRF protocol>
#        PROTOCOL=opennerf (the paper's; fails, like the original, when a class is absent from
#        both ground truth and prediction — use openscene for subsets of the scenes)
#
# For every scene it runs SPNeRF, the ablations and the baselines (pcl_spnerf_segment; runs of
# the same scene share the trained field where the method allows), then pools the confusion
# matrices over the scenes with pcl_spnerf_eval (OpenNeRF protocol, head/common/tail split) and
# prints both tables with the paper's figures beside them.
# Expected run time (2-core CPU): the CLIP pyramid encodes 1148 crops per 640x480 frame at 2-3
# crops/s, i.e. 6-9 min per frame and about a day per 200-frame scene (cached in
# OUT/<scene>/features and shared by all rows; FEATURES=dense: ~1 s per frame); then three
# trainings per scene (SPNeRF, SPNeRF w/o consistency, LERF). The full 8 scenes want a many-core machine.
set -euo pipefail
[ $# -ge 3 ] || { sed -n 2,22p "$0"; exit 2; }
REPLICA=$1; LABELS=$2; WEIGHTS=$3
HERE=$(cd "$(dirname "$0")" && pwd)
OUT=${4:-$HERE/../out/replica_table1}
BUILD=${BUILD:-$HERE/../build}
SEG="$BUILD/apps/pcl_spnerf_segment"; EVAL="$BUILD/apps/pcl_spnerf_eval"
SCENES=${SCENES:-"office0 office1 office2 office3 office4 room0 room1 room2"}
FEATURES=${FEATURES:-pyramid}
CLOUD=${CLOUD:-"{scene}_mesh.ply"}
EXTRA=${EXTRA:-}
SHARED=${SHARED:-$HERE/../../shared}
CLASSES_JSON=${CLASSES_JSON:-$SHARED/data/replica_labels/replica_classes.json}
for f in "$SEG" "$EVAL"; do [ -x "$f" ] || { echo "error: $f not found (build first)" >&2; exit 2; }; done
for f in "$WEIGHTS" "$CLASSES_JSON"; do [ -f "$f" ] || { echo "error: $f: not found" >&2; exit 2; }; done
mkdir -p "$OUT"
CFG_ARGS=(); [ -n "${CONFIG:-}" ] && CFG_ARGS=(--config "$CONFIG")
CLIP_ARGS=(--clip-weights "$WEIGHTS"); [ -n "${CLIP_CONFIG:-}" ] && CLIP_ARGS+=(--clip-config "$CLIP_CONFIG")

# The 51 evaluated classes in reduced-id order, the split, and raw → reduced label files.
python3 - "$CLASSES_JSON" "$OUT" <<'PY'
import json, sys
c = json.load(open(sys.argv[1]))
out = sys.argv[2]
open(out + "/classes.txt", "w").write("".join(e["name"] + "\n" for e in sorted(c["classes"], key=lambda e: e["reduced_id"])))
json.dump(c["raw_id_to_reduced_id"], open(out + "/raw_to_reduced.json", "w"))
PY

# The rows of doc/baselines.md; rows of one group share the output folder and so the training.
ROWS=("spnerf|full|--method spnerf" "spnerf w/o affinity|full|--method spnerf --ablation no-affinity"
      "spnerf w/o consistency|nocons|--method spnerf --ablation no-consistency"
      "spnerf w/o both|nocons|--method spnerf --ablation no-both"
      "lerf render-project|lerf|--method lerf-render-project" "lerf pointwise|lerf|--method lerf-pointwise"
      "fusion2d|fusion|--method fusion2d" "fusion2d superpoints|fusion|--method fusion2d-superpoints")
for scene in $SCENES; do
  gt_raw="$LABELS/semantic_labels_$scene.txt"
  [ -f "$gt_raw" ] || { echo "error: $gt_raw: not found" >&2; exit 2; }
  python3 - "$gt_raw" "$OUT/raw_to_reduced.json" "$OUT/gt_$scene.txt" <<'PY'
import json, sys
m = {int(k): int(v) for k, v in json.load(open(sys.argv[2])).items()}
ignore = max(m.values())  # the ignore reduced id (51) → -1
with open(sys.argv[3], "w") as f:
    for line in open(sys.argv[1]):
        r = m.get(int(line), ignore)
        f.write("%d\n" % (-1 if r == ignore else r))
PY
  cloud="$REPLICA/${CLOUD//\{scene\}/$scene}"
  for row in "${ROWS[@]}"; do
    IFS='|' read -r name group args <<< "$row"
    dir="$OUT/$scene/$group"
    mkdir -p "$OUT/$scene"
    echo "== $scene: $name"
    # shellcheck disable=SC2086
    "$SEG" "$REPLICA" --format replica --scene "$scene" --cloud "$cloud" --gt "$OUT/gt_$scene.txt" \
      --classes "$OUT/classes.txt" --features "$FEATURES" --feature-cache "$OUT/$scene/features" "${CLIP_ARGS[@]}" "${CFG_ARGS[@]}" --out "$dir" --no-renders \
      $args $EXTRA > "$dir.log" 2>&1 || { echo "FAILED: $dir.log" >&2; tail -5 "$dir.log" >&2; exit 1; }
    mkdir -p "$OUT/pred/$name"
    # Points a baseline could not label (-1) count as wrong, as in OpenNeRF's protocol: they get
    # a class other than their ground truth.
    python3 - "$dir/labels.txt" "$OUT/gt_$scene.txt" "$OUT/pred/$name/$scene.txt" <<'PY'
import sys
pred = [int(x) for x in open(sys.argv[1]).read().split()]
gt = [int(x) for x in open(sys.argv[2]).read().split()]
open(sys.argv[3], "w").write("".join("%d\n" % (p if p >= 0 else ((g + 1) % 51 if g >= 0 else 0)) for p, g in zip(pred, gt)))
PY
  done
done

# Pooled evaluation per row (OpenNeRF protocol: points without a prediction count as wrong).
for row in "${ROWS[@]}"; do
  IFS='|' read -r name group args <<< "$row"
  pairs=()
  for scene in $SCENES; do
    pairs+=(--gt "$OUT/gt_$scene.txt" --pred "$OUT/pred/$name/$scene.txt")
  done
  "$EVAL" "${pairs[@]}" --num-classes 51 --ignore -1 --protocol "${PROTOCOL:-opennerf}" --class-names "$OUT/classes.txt" \
    --split "$CLASSES_JSON" --json "$OUT/pred/$name/metrics.json" > "$OUT/pred/$name/eval.txt"
done
python3 - "$OUT" "$FEATURES" <<'PY' | tee "$OUT/tables.md"
import json, sys, os
out, feats = sys.argv[1], sys.argv[2]
paper1 = {"lerf render-project": (10.5, 25.8), "fusion2d": (15.9, 24.6), "spnerf": (17.25, 31.07)}
paper2 = {"spnerf": (17.25, 31.07), "spnerf w/o affinity": (17.13, 30.77), "spnerf w/o consistency": (15.31, 26.82),
          "spnerf w/o both": (13.78, 24.59)}
def row(name, paper):
    m = json.load(open(os.path.join(out, "pred", name, "metrics.json")))
    p = paper.get(name)
    return "| %s | %.2f | %.2f | %s | %s |" % (name, 100 * m["miou"], 100 * m["macc"],
                                              "%.2f" % p[0] if p else "-", "%.2f" % p[1] if p else "-")
print("Table 1 (features: %s; %s protocol, 51 classes, pooled over the scenes)\n" % (feats, os.environ.get("PROTOCOL", "opennerf")))
print("| method | mIoU | mAcc | paper mIoU | paper mAcc |\n|---|---:|---:|---:|---:|")
for n in ["lerf render-project", "lerf pointwise", "fusion2d", "fusion2d superpoints", "spnerf"]:
    print(row(n, paper1))
print("\nTable 2 (ablations)\n")
print("| variant | mIoU | mAcc | paper mIoU | paper mAcc |\n|---|---:|---:|---:|---:|")
for n in ["spnerf", "spnerf w/o affinity", "spnerf w/o consistency", "spnerf w/o both"]:
    print(row(n, paper2))
PY
