#!/usr/bin/env bash
# examples/full_pipeline and pcl_spnerf_segment run the same stages (SupervoxelGraphCut →
# LanguageFieldEstimator → AffinityMerger, the run specification parsed by RunSpec): on one demo
# scene, config and seed (one thread) they write the same labels.txt and field.bin, byte for byte.
set -u
: "${BIN:?}" "${DATA:?}"
EX="$BIN/../examples/example_full_pipeline"
[ -x "$EX" ] || { echo "FAIL: $EX not built (configure with PCL_SPNERF_BUILD_EXAMPLES=ON)"; exit 1; }
WORK=$(mktemp -d "${TMPDIR:-/tmp}/spnerf_example.XXXXXX")
trap 'rm -rf "$WORK"' EXIT
CFG="$DATA/configs/tiny_demo.json"
fail=0
"$BIN/pcl_spnerf_segment" --demo "$WORK/d" --scene-only --views 12 --points 8000 --seed 3 > /dev/null 2>&1 \
  || { echo "FAIL: demo scene"; exit 1; }
"$BIN/pcl_spnerf_segment" "$WORK/d/scene" --format synthetic --features simulated --config "$CFG" --seed 3 --threads 1 \
  --no-renders --out "$WORK/app" > "$WORK/app.log" 2>&1 || { echo "FAIL: segment app: $(tail -3 "$WORK/app.log")"; exit 1; }
mkdir -p "$WORK/ex"
OMP_NUM_THREADS=1 "$EX" "$WORK/ex" "$WORK/d/scene" "$CFG" 3 > "$WORK/ex.log" 2>&1 \
  || { echo "FAIL: example: $(tail -3 "$WORK/ex.log")"; exit 1; }
[ "$(wc -l < "$WORK/app/labels.txt")" -eq 8000 ] && echo "ok: 8000 labels" || { echo "FAIL: label count"; fail=1; }
cmp "$WORK/app/labels.txt" "$WORK/ex/labels.txt" && echo "ok: labels.txt byte-identical" || { echo "FAIL: labels.txt differs"; fail=1; }
cmp "$WORK/app/field.bin" "$WORK/ex/field.bin" && echo "ok: field.bin byte-identical" || { echo "FAIL: field.bin differs"; fail=1; }
# and the labels are not trivial: several classes occur
[ "$(sort -u "$WORK/app/labels.txt" | wc -l)" -ge 3 ] && echo "ok: several classes" || { echo "FAIL: degenerate labels"; fail=1; }
[ $fail -eq 0 ] && echo "example and app agree" || exit 1
