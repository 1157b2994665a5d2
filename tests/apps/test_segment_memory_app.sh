#!/usr/bin/env bash
# --estimate-memory covers the whole run, pictures included (issue 26): on the Replica sample
# (20 views 1200x680, 133 k points) with a 512-d random-weight model (the fixture ViT with
# CLIP's embedding width, tests/tools/widen_clip_model.py: features of CLIP's size) and on the
# demo, a short schedule that reaches stage 3 and writes a checkpoint, renders on: the measured
# peak (report.json) is at most the estimate, and the estimate is not vacuous (at most 1.6x the
# peak: pcl_spnerf_batch asks Slurm for it). The run's report carries the same estimate and its
# parts; --no-renders drops the pictures' part. A sanitized build measures its own shadow memory,
# not the run's: the test is skipped there (exit 77).
set -u
: "${BIN:?}" "${SHARED:?}" "${SRC:?}"
. "$(dirname "${BASH_SOURCE[0]}")/common.sh"
SEG="$BIN/pcl_spnerf_segment"
if ldd "$SEG" 2>/dev/null | grep -q 'libasan\|libtsan\|libmsan'; then
  echo "SKIP: sanitized build (memory figures are the sanitizer's)"; exit 77
fi
scratch_dir WORK spnerf_memory
export PCL_SPNERF_CLIP_VOCAB="$SHARED/fixtures/clip/bpe_simple_vocab_16e6.txt.gz"
python3 "$SRC/tests/tools/widen_clip_model.py" "$SHARED/fixtures/clip/tiny_vit_b16" "$WORK/model" 512 \
  && ok "512-d model written" || { bad "widen_clip_model.py"; exit 1; }
python3 - "$SHARED/data/replica_labels/replica_classes.json" "$WORK/classes.txt" <<'PY'
import json, sys
c = json.load(open(sys.argv[1]))
open(sys.argv[2], "w").write("".join(e["name"] + "\n" for e in sorted(c["classes"], key=lambda e: e["reduced_id"])))
PY
echo '{"train": {"steps": 45, "language_start": 15, "consistency_start": 30}}' > "$WORK/cfg.json"

# check_peak ESTIMATE.json RUN_DIR: peak <= estimate <= 1.6 peak; the report has the same estimate
check_peak () {
  python3 - "$1" "$2/report.json" <<'PY'
import json, sys
e = json.load(open(sys.argv[1])); r = json.load(open(sys.argv[2]))
est, peak = e["memory_estimate_mib"], r["peak_memory_mib"]
parts = e["parts_mib"]
print("   estimate %.0f MiB (training %.0f, renders %.0f), measured peak %.0f MiB" % (est, parts["training"], parts["renders"], peak))
assert abs(sum(parts.values()) - est) < 1e-6, parts
assert parts["renders"] > 0, parts
assert "renders" in r and r["renders"], "the run drew its pictures"
assert abs(r["memory_estimate_mib"] - est) < 1e-6, (r["memory_estimate_mib"], est)
assert r["memory_estimate_parts_mib"] == parts, r["memory_estimate_parts_mib"]
assert r["stages"]["outputs"]["peak_memory_mib"] == max(s["peak_memory_mib"] for s in r["stages"].values())
assert peak <= est, "peak %.0f MiB above the estimate %.0f MiB" % (peak, est)
assert est <= 1.6 * peak, "estimate %.0f MiB more than 1.6x the peak %.0f MiB" % (est, peak)
PY
}

REPLICA=("$SHARED/data/replica_room0_mini" --format replica --scene room0 --classes "$WORK/classes.txt"
         --clip-weights "$WORK/model/model.safetensors" --clip-config "$WORK/model/open_clip_config.json"
         --features naclip --config "$WORK/cfg.json" --checkpoint-every 20 --threads 2)
"$SEG" "${REPLICA[@]}" --out "$WORK/r" --estimate-memory "$WORK/r_est.json" > "$WORK/r_est.log" 2>&1 \
  && ok "Replica: --estimate-memory" || bad "Replica estimate: $(tail -3 "$WORK/r_est.log")"
"$SEG" "${REPLICA[@]}" --out "$WORK/r" --no-renders --estimate-memory "$WORK/r_est_nr.json" > /dev/null 2>&1
python3 -c "
import json, sys
a = json.load(open(sys.argv[1])); b = json.load(open(sys.argv[2]))
assert b['parts_mib']['renders'] == 0 and b['parts_mib']['training'] == a['parts_mib']['training'], (a, b)
" "$WORK/r_est.json" "$WORK/r_est_nr.json" && ok "--no-renders: no pictures' part" || bad "--no-renders estimate"
"$SEG" "${REPLICA[@]}" --out "$WORK/r" > "$WORK/r.log" 2>&1 && ok "Replica: run" || bad "Replica run: $(tail -3 "$WORK/r.log")"
check_peak "$WORK/r_est.json" "$WORK/r" && ok "Replica: peak <= estimate <= 1.6 peak" || bad "Replica: estimate vs peak"

DEMO=(--demo "$WORK/d" --config "$WORK/cfg.json" --checkpoint-every 20 --threads 2)
"$SEG" "${DEMO[@]}" --estimate-memory "$WORK/d_est.json" > "$WORK/d_est.log" 2>&1 \
  && ok "demo: --estimate-memory" || bad "demo estimate: $(tail -3 "$WORK/d_est.log")"
"$SEG" "${DEMO[@]}" > "$WORK/d.log" 2>&1 && ok "demo: run" || bad "demo run: $(tail -3 "$WORK/d.log")"
check_peak "$WORK/d_est.json" "$WORK/d" && ok "demo: peak <= estimate <= 1.6 peak" || bad "demo: estimate vs peak"
[ $fail -eq 0 ] && echo "all memory estimate checks passed" || exit 1
