#!/usr/bin/env bash
# pcl_spnerf_segment end to end on a small demo scene: every output, the evaluation, stages
# skipped on a rerun, the output-folder lock, bad input (exit 2, no outputs), a baseline, and
# pcl_spnerf_query on the result.
set -u
: "${BIN:?}" "${DATA:?}" "${SRC:?}"
. "$(dirname "${BASH_SOURCE[0]}")/common.sh"
scratch_dir WORK spnerf_segment
CFG="$DATA/configs/tiny_demo.json"
RUN=("$BIN/pcl_spnerf_segment" --demo "$WORK/d" --views 12 --points 8000 --config "$CFG" --threads 2)

if "${RUN[@]}" > "$WORK/log1.txt" 2>&1; then ok "demo run"; else bad "demo run: $(tail -5 "$WORK/log1.txt")"; fi
for f in labels.txt labeled.ply superpoints.ply field.bin embeddings.bin text_embeddings.bin classes.txt report.json report.md \
         renders/views.png renders/labels.png renders/superpoints.png renders/gt_vs_prediction.png renders/relevancy.png \
         renders/training_psnr.png; do
  [ -s "$WORK/d/$f" ] && ok "$f" || bad "missing $f"
done
[ "$(wc -l < "$WORK/d/labels.txt")" -eq 8000 ] && ok "one label per point" || bad "labels.txt line count"
grep -q "mean" "$WORK/log1.txt" && grep -q "SIMULATED" "$WORK/log1.txt" && ok "per-class table printed, marked simulated" \
  || bad "table"
python3 - "$WORK/d/report.json" <<'PY' && ok "report.json" || bad "report.json"
import json, sys
r = json.load(open(sys.argv[1]))
assert r["simulated"] is True and r["method"] == "spnerf", r["method"]
assert len(r["metrics"]["per_class"]) == 14
# Measured 0.174 with this tiny schedule and the default preset realistic (seeds 1, 2: 0.118,
# 0.091; preset v1: 0.171, 0.132, 0.206); labelling everything
# "wall" gives 0.028 and a random class per superpoint 0.00-0.06 (mean 0.018 over 5 draws),
# so a broken merger fails here.
assert r["metrics"]["miou"] > 0.10, r["metrics"]["miou"]
assert r["peak_memory_mib"] > 0 and r["seconds_total"] > 0
for s in ("load", "superpoints", "train", "embeddings", "merge", "outputs"):
    assert s in r["stages"], s
assert r["stages"]["train"]["skipped"] is False
# the effective simulation settings and the demo scene are recorded
assert r["simulated_preset"] == "realistic", r.get("simulated_preset")
assert r["simulated_params"]["dim"] == 32 and r["simulated_params"]["confusion_rate"] > 0
assert r["feature_identity"].startswith("simulated-v2 preset=realistic")
assert r["demo_scene"]["views"] == 12 and r["demo_scene"]["depth_noise"] == 0
PY
grep -q "Simulated features" "$WORK/d/report.md" && grep -q "renders/labels.png" "$WORK/d/report.md" && ok "report.md" || bad "report.md"
# The labeled PLY carries the labels of labels.txt.
python3 - "$WORK/d/labeled.ply" "$WORK/d/labels.txt" <<'PY' && ok "labeled.ply labels = labels.txt" || bad "labeled.ply"
import sys, struct
data = open(sys.argv[1], "rb").read()
head, body = data.split(b"end_header\n", 1)
props = [l.split()[-1].decode() for l in head.splitlines() if l.startswith(b"property")]
types = [l.split()[1].decode() for l in head.splitlines() if l.startswith(b"property")]
n = int([l for l in head.splitlines() if l.startswith(b"element vertex")][0].split()[-1])
fmt = "<" + "".join({"float": "f", "uchar": "B", "int": "i"}[t] for t in types)
size = struct.calcsize(fmt)
li = props.index("label")
labels = [struct.unpack_from(fmt, body, i * size)[li] for i in range(n)]
ref = [int(x) for x in open(sys.argv[2]).read().split()]
assert labels == ref, "differ"
PY

# Rerun: every stage is up to date, same labels.
cp "$WORK/d/labels.txt" "$WORK/labels_first.txt"
"${RUN[@]}" > "$WORK/log2.txt" 2>&1 || bad "rerun failed: $(tail -3 "$WORK/log2.txt")"
grep -q "\[superpoints\] up to date" "$WORK/log2.txt" && grep -q "\[train\] up to date" "$WORK/log2.txt" \
  && ok "rerun skips finished stages" || bad "rerun did not skip: $(head -8 "$WORK/log2.txt")"
cmp -s "$WORK/d/labels.txt" "$WORK/labels_first.txt" && ok "rerun gives the same labels" || bad "rerun labels differ"

# A second run on the same folder while one holds it is refused.
if command -v flock > /dev/null; then
  flock -n "$WORK/d/.lock" -c "\"$BIN/pcl_spnerf_segment\" --demo \"$WORK/d\" --views 12 --points 8000 --config \"$CFG\" > \"$WORK/log3.txt\" 2>&1; echo \$? > \"$WORK/rc3\""
  [ "$(cat "$WORK/rc3")" = 2 ] && grep -q "another run is using this output folder" "$WORK/log3.txt" && ok "lock refuses a second run" \
    || bad "lock: rc $(cat "$WORK/rc3") $(cat "$WORK/log3.txt")"
else bad "flock(1) missing"; fi

# The viewer reads the folder (offscreen snapshot under a private X server).
if "$SRC/tests/tools/with_display.sh" "$BIN/pcl_spnerf_view" "$WORK/d" --snapshot "$WORK/view.png" --mode superpoints \
     > "$WORK/v.txt" 2>&1 && [ -s "$WORK/view.png" ]; then ok "pcl_spnerf_view snapshot of the output folder"
else bad "pcl_spnerf_view: $(tail -3 "$WORK/v.txt")"; fi

# Query the processed scene.
"$BIN/pcl_spnerf_query" "$WORK/d" sofa --out "$WORK/q.ply" --threshold 0.4 > "$WORK/q.txt" 2>&1 && [ -s "$WORK/q.ply" ] \
  && grep -q "query" "$WORK/q.txt" && ok "query a class" || bad "query: $(cat "$WORK/q.txt")"
"$BIN/pcl_spnerf_query" "$WORK/d" "a red chair" --out "$WORK/q2.ply" > /dev/null 2> "$WORK/q2.txt"
rc=$?
[ $rc -eq 2 ] && [ ! -e "$WORK/q2.ply" ] && grep -q "SIMULATED" "$WORK/q2.txt" && ok "free text on a simulated run → exit 2" \
  || bad "free text query (rc=$rc)"

# Several texts in one call (the first call writes query_index.bin, later ones map it), the
# per-point arg-max labels identical to the float path (--legacy), texts on stdin, a corrupt index.
Q=("$BIN/pcl_spnerf_query" "$WORK/d" sofa wall floor)
"${Q[@]}" --out "$WORK/m.ply" --labels "$WORK/m_labels.txt" > "$WORK/m.txt" 2>&1 && [ -s "$WORK/m_2.ply" ] \
  && [ -s "$WORK/d/query_index.bin" ] && ok "three texts in one call" || bad "three texts: $(cat "$WORK/m.txt")"
"${Q[@]}" --out "$WORK/m.ply" --labels "$WORK/m_labels.txt" > "$WORK/m2.txt" 2>&1 && grep -q "(query index)" "$WORK/m2.txt" \
  && ok "second call maps the query index" || bad "second call: $(cat "$WORK/m2.txt")"
"${Q[@]}" --legacy --out "$WORK/l.ply" --labels "$WORK/l_labels.txt" > /dev/null 2>&1 \
  && cmp -s "$WORK/m_labels.txt" "$WORK/l_labels.txt" && ok "labels identical to the float path" \
  || bad "labels differ from --legacy"
printf 'sofa\n\nwall\n' | "$BIN/pcl_spnerf_query" "$WORK/d" --stdin --out "$WORK/s.ply" > /dev/null 2>&1 \
  && [ -s "$WORK/s_1.ply" ] && [ ! -e "$WORK/s_2.ply" ] && ok "texts on stdin" || bad "texts on stdin"
printf 'X' | dd of="$WORK/d/query_index.bin" bs=1 seek=0 conv=notrunc 2> /dev/null
"$BIN/pcl_spnerf_query" "$WORK/d" sofa --out "$WORK/c.ply" > /dev/null 2> "$WORK/c.txt"
rc=$?
[ $rc -eq 2 ] && [ ! -e "$WORK/c.ply" ] && grep -q "query_index.bin" "$WORK/c.txt" && ok "corrupt query index → exit 2" \
  || bad "corrupt query index (rc=$rc): $(cat "$WORK/c.txt")"
rm -f "$WORK/d/query_index.bin"

# A baseline on the same scene (no training needed for fusion2d).
"$BIN/pcl_spnerf_segment" "$WORK/d/scene" --format synthetic --features simulated --method fusion2d --out "$WORK/f" \
  --config "$CFG" --no-renders > "$WORK/log4.txt" 2>&1 && python3 -c "
import json,sys; r=json.load(open(sys.argv[1])); assert r['method']=='fusion2d' and 0<=r['metrics']['miou']<=1" "$WORK/f/report.json" \
  && [ ! -e "$WORK/f/field.bin" ] && ok "fusion2d baseline" || bad "fusion2d: $(tail -3 "$WORK/log4.txt")"

# Bad input: exit 2, a message naming the problem, no outputs.
"$BIN/pcl_spnerf_segment" "$WORK/nope" --format replica --out "$WORK/b1" > /dev/null 2> "$WORK/e1.txt"
rc=$?; [ $rc -eq 2 ] && [ ! -e "$WORK/b1/labels.txt" ] && ok "missing scene → exit 2" || bad "missing scene (rc=$rc)"
echo '{"train": {' > "$WORK/bad.json"
"$BIN/pcl_spnerf_segment" "$WORK/d/scene" --format synthetic --features simulated --out "$WORK/b2" --config "$WORK/bad.json" \
  > /dev/null 2> "$WORK/e2.txt"
rc=$?; [ $rc -eq 2 ] && grep -q "bad.json" "$WORK/e2.txt" && [ ! -e "$WORK/b2/labels.txt" ] && ok "bad config JSON → exit 2" \
  || bad "bad config (rc=$rc: $(cat "$WORK/e2.txt"))"
"$BIN/pcl_spnerf_segment" "$WORK/d/scene" --format synthetic --features pyramid --out "$WORK/b3" > /dev/null 2> "$WORK/e3.txt"
rc=$?; [ $rc -eq 2 ] && grep -q "clip-weights" "$WORK/e3.txt" && [ ! -e "$WORK/b3/labels.txt" ] && ok "CLIP features without weights → exit 2" \
  || bad "no weights (rc=$rc: $(cat "$WORK/e3.txt"))"
"$BIN/pcl_spnerf_segment" "$WORK/d/scene" --format synthetic --method nope --out "$WORK/b4" > /dev/null 2>&1
[ $? -eq 2 ] && ok "unknown --method → exit 2" || bad "unknown method"
"$BIN/pcl_spnerf_segment" "$WORK/d/scene" --format synthetic --features simulated --method lerf-pointwise \
  --ablation no-consistency --out "$WORK/b6" > /dev/null 2> "$WORK/e6.txt"
rc=$?; [ $rc -eq 2 ] && grep -q -- "--ablation" "$WORK/e6.txt" && [ ! -e "$WORK/b6/labels.txt" ] \
  && ok "an ablation the method does not have → exit 2" || bad "lerf + ablation (rc=$rc: $(cat "$WORK/e6.txt"))"
"$BIN/pcl_spnerf_segment" --demo "$WORK/b5" --max-memory 1 --config "$CFG" --views 12 --points 8000 > /dev/null 2> "$WORK/e5.txt"
rc=$?; [ $rc -eq 2 ] && grep -q "MiB" "$WORK/e5.txt" && [ ! -e "$WORK/b5/labels.txt" ] && ok "--max-memory refuses with the estimate" \
  || bad "--max-memory (rc=$rc: $(cat "$WORK/e5.txt"))"
echo '{"simulated": {"preset": "hard", "part_nosie": 0.1}}' > "$WORK/badsim.json"
"$BIN/pcl_spnerf_segment" --demo "$WORK/b6s" --config "$WORK/badsim.json" --views 12 --points 8000 > /dev/null 2> "$WORK/e6.txt"
rc=$?; [ $rc -eq 2 ] && grep -q "simulated.part_nosie: unknown key" "$WORK/e6.txt" && [ ! -e "$WORK/b6s" ] \
  && ok "unknown simulated key → exit 2, nothing written" || bad "unknown simulated key (rc=$rc: $(cat "$WORK/e6.txt"))"
echo '{"simulated": {"confusion_rate": "high"}}' > "$WORK/badsim2.json"
"$BIN/pcl_spnerf_segment" --demo "$WORK/b7" --config "$WORK/badsim2.json" --views 12 --points 8000 > /dev/null 2> "$WORK/e7.txt"
rc=$?; [ $rc -eq 2 ] && grep -q "simulated.confusion_rate" "$WORK/e7.txt" && [ ! -e "$WORK/b7" ] \
  && ok "wrongly typed simulated key → exit 2" || bad "wrongly typed simulated key (rc=$rc: $(cat "$WORK/e7.txt"))"
# The run specification (pipeline/run_spec.h): a near miss names the file, the key path and the closest key.
echo '{"train": {"languag_start": 10}}' > "$WORK/typo.json"
"$BIN/pcl_spnerf_segment" --demo "$WORK/b9" --config "$WORK/typo.json" --views 12 --points 8000 > /dev/null 2> "$WORK/e9.txt"
rc=$?; [ $rc -eq 2 ] && grep -qF "typo.json: train.languag_start: unknown key, did you mean train.language_start?" "$WORK/e9.txt" \
  && [ ! -e "$WORK/b9" ] && ok "config typo → exit 2 with did-you-mean, nothing written" || bad "config typo (rc=$rc: $(cat "$WORK/e9.txt"))"
echo '{"merge": {"temperature": "hot"}, "superpoints": {"k_threshold": 0.02}}' > "$WORK/badtype.json"
"$BIN/pcl_spnerf_segment" "$WORK/d/scene" --format synthetic --features simulated --out "$WORK/b10" --config "$WORK/badtype.json" \
  > /dev/null 2> "$WORK/e10.txt"
rc=$?; [ $rc -eq 2 ] && grep -qF "badtype.json: merge.temperature: must be a number" "$WORK/e10.txt" && [ ! -e "$WORK/b10" ] \
  && ok "wrongly typed config key → exit 2" || bad "wrongly typed config key (rc=$rc: $(cat "$WORK/e10.txt"))"
# Imperfect geometry: the written depth and poses differ from a clean scene, colour does not.
"$BIN/pcl_spnerf_segment" --demo "$WORK/g" --scene-only --views 6 --points 2000 --depth-noise 0.01 --depth-holes 0.05 \
  --pose-jitter 0.02,1 > /dev/null 2>&1 && "$BIN/pcl_spnerf_segment" --demo "$WORK/g0" --scene-only --views 6 --points 2000 > /dev/null 2>&1
python3 - "$WORK/g/scene" "$WORK/g0/scene" <<'PY' && ok "--depth-noise / --depth-holes / --pose-jitter" || bad "imperfect geometry flags"
import json, sys
a, b = sys.argv[1], sys.argv[2]
sa, sb = json.load(open(a + "/demo_scene.json")), json.load(open(b + "/demo_scene.json"))
assert abs(sa["depth_noise"] - 0.01) < 1e-6 and abs(sa["pose_jitter_rotation"] - 1) < 1e-6 and sb["depth_noise"] == 0, sa
ta = [[float(x) for x in l.split()] for l in open(a + "/demo/traj.txt")]
tb = [[float(x) for x in l.split()] for l in open(b + "/demo/traj.txt")]
d = [max(abs(x - y) for x, y in zip(p, q)) for p, q in zip(ta, tb)]
assert len(d) == 6 and min(d) > 1e-4 and max(d) < 0.2, d
assert open(a + "/demo/results/frame000002.jpg", "rb").read() == open(b + "/demo/results/frame000002.jpg", "rb").read()
assert open(a + "/demo/results/depth000002.png", "rb").read() != open(b + "/demo/results/depth000002.png", "rb").read()
PY
"$BIN/pcl_spnerf_segment" "$WORK/d/scene" --format synthetic --out "$WORK/b8" --depth-noise 0.01 > /dev/null 2> "$WORK/e8.txt"
[ $? -eq 2 ] && grep -q -- "--depth-noise" "$WORK/e8.txt" && ok "--depth-noise without --demo → exit 2" || bad "--depth-noise without --demo"
"$BIN/pcl_spnerf_segment" -h > "$WORK/h.txt" 2>&1 && grep -q -- "--method" "$WORK/h.txt" && ok "-h" || bad "-h"
[ $fail -eq 0 ] && echo "all segment app checks passed" || exit 1
