#!/usr/bin/env bash
# pcl_spnerf_train on a small demo scene: outputs (field.bin, renders, report.json keys),
# --resume continuing from the checkpoint, and bad input (exit 2, no report written).
set -u
: "${BIN:?}"
WORK=$(mktemp -d "${TMPDIR:-/tmp}/spnerf_train.XXXXXX")
trap 'rm -rf "$WORK"' EXIT
fail=0
ok () { echo "ok: $1"; }
bad () { echo "FAIL: $1"; fail=1; }
"$BIN/pcl_spnerf_segment" --demo "$WORK/demo" --views 20 --scene-only > /dev/null || { echo "FAIL: demo generation"; exit 1; }
echo '{"trainer": {"rays_per_batch": 512}, "radiance": {"encoding": {"log2_hashmap_size": 15}}}' > "$WORK/cfg.json"
if "$BIN/pcl_spnerf_train" "$WORK/demo/scene" --format synthetic --out "$WORK/t" --steps 20 --holdout-every 10 --eval-every 10 \
     --config "$WORK/cfg.json" > "$WORK/log.txt" 2>&1; then ok "trains"; else bad "trains: $(tail -3 "$WORK/log.txt")"; fi
# A log gets one progress line per ~10 % and no carriage returns (a terminal gets one updating line).
if ! grep -q $'\r' "$WORK/log.txt" && n=$(grep -c '^\[train\] \[' "$WORK/log.txt") && [ "$n" -ge 2 ] && [ "$n" -le 12 ] \
   && grep -q '^\[eval\] step 10: held-out PSNR' "$WORK/log.txt"; then
  ok "progress in a log: $n lines, no carriage return"
else bad "progress in a log: $(od -c "$WORK/log.txt" | head -5)"; fi
[ -s "$WORK/t/field.bin" ] && ok "field.bin" || bad "field.bin"
[ "$(ls "$WORK/t/renders" | grep -c '^heldout_.*\.png$')" -eq 2 ] && ok "held-out renders" || bad "held-out renders"
python3 - "$WORK/t/report.json" <<'PY' && ok "report.json" || bad "report.json"
import json, sys
r = json.load(open(sys.argv[1]))
assert r["steps"] == 20 and r["seconds"] > 0 and r["rays_per_second"] > 0, r
assert 3.0 < r["psnr_heldout"] < 60.0, r["psnr_heldout"]
assert r["samples_per_second"] > r["rays_per_second"], r
assert 0.0 < r["samples_used_fraction"] <= 1.0, r
c = r["curve"]
assert [e["step"] for e in c] == [10, 20] and 0 < c[0]["seconds"] < c[1]["seconds"] <= r["seconds"] + 1e-6, c
assert abs(c[1]["psnr_heldout"] - r["psnr_heldout"]) < 1e-6, (c, r["psnr_heldout"])
assert set(r["seconds_to_psnr"]) == {"25", "30"}, r["seconds_to_psnr"]
PY
if "$BIN/pcl_spnerf_train" "$WORK/demo/scene" --format synthetic --out "$WORK/t" --steps 25 --holdout-every 10 \
     --config "$WORK/cfg.json" --resume > "$WORK/log2.txt" 2>&1 && \
   python3 -c "import json,sys; assert json.load(open(sys.argv[1]))['steps'] == 25" "$WORK/t/report.json"; then
  ok "resume continues to 25 steps"
else bad "resume"; fi
"$BIN/pcl_spnerf_train" "$WORK/nope" --format synthetic --out "$WORK/b" --steps 5 > /dev/null 2> "$WORK/err.txt"
rc=$?
[ $rc -eq 2 ] && grep -q "$WORK/nope" "$WORK/err.txt" && [ ! -e "$WORK/b/report.json" ] && ok "missing scene → exit 2" || bad "missing scene (rc=$rc)"
echo '{"trainer": {"rays_per_batch": 0}}' > "$WORK/badcfg.json"
"$BIN/pcl_spnerf_train" "$WORK/demo/scene" --format synthetic --out "$WORK/c" --config "$WORK/badcfg.json" > /dev/null 2> "$WORK/err2.txt"
rc=$?
[ $rc -eq 2 ] && [ ! -e "$WORK/c/report.json" ] && ok "bad config → exit 2" || bad "bad config (rc=$rc: $(cat "$WORK/err2.txt"))"
# A misspelled key is refused (the typed tables of the segment app's "train" section), naming
# the file, the key path and the closest key.
echo '{"trainer": {"march": {"max_step": 0.1, "cone_angel": 0.0}}}' > "$WORK/typo.json"
"$BIN/pcl_spnerf_train" "$WORK/demo/scene" --format synthetic --out "$WORK/d" --config "$WORK/typo.json" > /dev/null 2> "$WORK/err3.txt"
rc=$?
[ $rc -eq 2 ] && grep -q "typo.json: trainer.march.cone_angel: unknown key, did you mean trainer.march.cone_angle?" "$WORK/err3.txt" &&
  [ ! -e "$WORK/d/report.json" ] && ok "config typo → exit 2 with did-you-mean" || bad "config typo (rc=$rc: $(cat "$WORK/err3.txt"))"
"$BIN/pcl_spnerf_train" "$WORK/demo/scene" --format synthetic --out "$WORK/c" --steps 0 > /dev/null 2>&1
[ $? -eq 2 ] && ok "bad --steps → exit 2" || bad "bad --steps"
[ $fail -eq 0 ] && echo "all train app checks passed" || exit 1
