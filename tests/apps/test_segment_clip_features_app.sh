#!/usr/bin/env bash
# pcl_spnerf_segment with CLIP features (tiny random-weight fixture model): the default with
# --clip-weights is the dense method (naclip), the feature-time estimate is printed before
# extracting, `dense` is an alias that says what it maps to, the pyramid stays available, and a
# bad dense parameter is refused (exit 2 naming the config key).
set -u
: "${BIN:?}" "${DATA:?}" "${SHARED:?}"
. "$(dirname "${BASH_SOURCE[0]}")/common.sh"
scratch_dir WORK spnerf_segment_clip
export PCL_SPNERF_CLIP_VOCAB="$SHARED/fixtures/clip/bpe_simple_vocab_16e6.txt.gz"
W="$SHARED/fixtures/clip/tiny_vit_b16/model.safetensors"
RUN=("$BIN/pcl_spnerf_segment" --views 6 --points 3000 --config "$DATA/configs/tiny_demo.json" --threads 2 --clip-weights "$W")

if "${RUN[@]}" --demo "$WORK/d" > "$WORK/log1.txt" 2>&1; then ok "demo run with --clip-weights"; else bad "run: $(tail -5 "$WORK/log1.txt")"; fi
grep -q "^\[features\] naclip: 6 ViT forwards per 320x240 view; one 224x224 forward measured" "$WORK/log1.txt" \
  && ok "estimate printed before extracting" || bad "estimate: $(grep features "$WORK/log1.txt")"
python3 - "$WORK/d/report.json" <<'PY' && ok "default features = naclip, not simulated" || bad "report.json"
import json, sys
r = json.load(open(sys.argv[1]))
assert r["features"] == "naclip" and r["simulated"] is False, (r["features"], r["simulated"])
assert "extractor dense naclip short_side 336" in r["feature_identity"] and "pooled scales 7" in r["feature_identity"], r["feature_identity"]
PY
# --max-memory 1 stops after the feature set-up (before training): enough to see the messages.
"${RUN[@]}" --demo "$WORK/a" --features dense --max-memory 1 > "$WORK/log2.txt" 2>&1
rc=$?; [ $rc -eq 2 ] && grep -q "dense is an alias of maskclip" "$WORK/log2.txt" && grep -q "^\[features\] maskclip: 2 ViT forwards" "$WORK/log2.txt" \
  && ok "dense = alias of maskclip, said" || bad "alias (rc=$rc): $(grep -i "features\|error" "$WORK/log2.txt")"
"${RUN[@]}" --demo "$WORK/p" --features pyramid --max-memory 1 > "$WORK/log3.txt" 2>&1
grep -q "^\[features\] pyramid: [0-9]* ViT forwards per 320x240" "$WORK/log3.txt" && ok "pyramid available, with its estimate" \
  || bad "pyramid: $(grep -i "features\|error" "$WORK/log3.txt")"
"${RUN[@]}" --demo "$WORK/k" --features pyramid --feature-views 2 --max-memory 1 > "$WORK/log5.txt" 2>&1
grep -q "^\[features\] pyramid: .* for 2 feature views of 6 " "$WORK/log5.txt" && ok "--feature-views: the estimate counts K views" \
  || bad "feature views: $(grep -i "features\|error" "$WORK/log5.txt")"
echo '{"clip": {"stride": 0}}' > "$WORK/bad.json"
"$BIN/pcl_spnerf_segment" --demo "$WORK/b" --views 6 --points 3000 --threads 2 --clip-weights "$W" --features sclip \
  --config "$WORK/bad.json" > "$WORK/log4.txt" 2>&1
rc=$?; [ $rc -eq 2 ] && grep -q "clip.stride" "$WORK/log4.txt" && [ ! -e "$WORK/b/labels.txt" ] && ok "clip.stride 0 -> exit 2" \
  || bad "bad stride (rc=$rc): $(tail -2 "$WORK/log4.txt")"
"$BIN/pcl_spnerf_segment" --demo "$WORK/c" --features nope > /dev/null 2>&1
[ $? -eq 2 ] && ok "unknown --features -> 2" || bad "unknown --features"
[ $fail -eq 0 ] && echo "all segment CLIP-feature checks passed" || exit 1
