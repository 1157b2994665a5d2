#!/usr/bin/env bash
# pcl_spnerf_batch over a 3-scene manifest of small demo scenes (two layouts / seeds, one scene
# deliberately broken), for real on both engines:
#   - bad manifests: exit 2 before anything runs, naming the key, nothing written;
#   - local: GNU parallel (-j 2); two scenes done with the labels of a direct pcl_spnerf_segment
#     run, the broken one recorded with its exit code, error and log; the pooled metric equal to
#     the one of confusion counts pooled by hand (python, from the labels and the ground truth);
#     a rerun skips the finished scenes;
#   - Slurm: a single-node cluster on localhost (munged, slurmctld, slurmd with a generated
#     slurm.conf on free ports, private munge key and socket; stopped at the end), the array and
#     the dependent (afterany) report job submitted by `pcl_spnerf_batch slurm --submit`, with
#     pcl_spnerf_batch and pcl_spnerf_segment in two different folders (--segment); the same
#     labels and the same pooled metric as the local run.
# Needs slurm-wlm, munge and parallel (scripts/install_deps.sh installs them).
set -u
: "${BIN:?}" "${DATA:?}"
WORK=$(mktemp -d "${TMPDIR:-/tmp}/spnerf_batch.XXXXXX")
SL="$WORK/slurm"
cleanup () {
  if [ -f "$SL/slurmctld.pid" ]; then kill "$(cat "$SL/slurmctld.pid")" 2>/dev/null; fi
  if [ -f "$SL/slurmd.pid" ]; then kill "$(cat "$SL/slurmd.pid")" 2>/dev/null; fi
  if [ -f "$SL/munged.pid" ]; then kill "$(cat "$SL/munged.pid")" 2>/dev/null; fi
  sleep 1
  rm -rf "$WORK"
}
trap cleanup EXIT
fail=0
ok () { echo "ok: $1"; }
bad () { echo "FAIL: $1"; fail=1; }
export OMP_NUM_THREADS=2
B="$BIN/pcl_spnerf_batch"
SEG="$BIN/pcl_spnerf_segment"

# --- manifests -------------------------------------------------------------------------------
cp "$DATA/configs/tiny_demo.json" "$WORK/tiny.json"
printf '0\n1\n2\n' > "$WORK/short_gt.txt" # 3 labels for a 6000-point cloud: refused at run time (exit 2)
scenes='[{"name": "office_s3", "demo": true, "layout": "office", "seed": 3},
         {"name": "living_s4", "demo": true, "layout": "living_room", "seed": 4},
         {"name": "broken", "demo": true, "layout": "office", "seed": 5, "gt": "short_gt.txt"}]'
opts='{"config": "tiny.json", "views": 10, "points": 6000, "no_renders": true}'
cat > "$WORK/local.json" <<EOF
{"output_root": "runs/local", "options": $opts, "scenes": $scenes}
EOF
cat > "$WORK/slurm.json" <<EOF
{"output_root": "runs/slurm", "options": $opts, "scenes": $scenes}
EOF

# --- bad manifests: exit 2, the key named, nothing written ------------------------------------
expect_bad () { # name manifest-json expected-message-regex
  printf '%s\n' "$2" > "$WORK/bad.json"
  "$B" run "$WORK/bad.json" > "$WORK/bad.log" 2>&1
  local rc=$?
  if [ $rc -eq 2 ] && grep -Eq "$3" "$WORK/bad.log" && [ ! -e "$WORK/runs/bad" ]; then ok "bad manifest: $1"
  else bad "bad manifest $1: rc $rc, $(cat "$WORK/bad.log")"; fi
}
expect_bad "unknown key, near miss" \
  '{"output_root": "runs/bad", "scenes": [{"name": "a", "demo": true, "layuot": "office"}]}' \
  'scenes\[0\] \("a"\)\.layuot: unknown key, did you mean layout\?'
expect_bad "unknown top-level key" '{"output_root": "runs/bad", "scene": []}' 'scene: unknown key, did you mean scenes\?'
expect_bad "missing scene folder" \
  '{"output_root": "runs/bad", "scenes": [{"name": "a", "path": "no_such_dir", "format": "replica"}]}' \
  'scenes\[0\] \("a"\)\.path: scene folder .*no_such_dir does not exist'
expect_bad "duplicate output folder" \
  '{"output_root": "runs/bad", "scenes": [{"name": "a", "demo": true}, {"name": "a", "demo": true}]}' \
  'scenes\[1\] \("a"\)\.name: duplicate'
expect_bad "unknown format" \
  "{\"output_root\": \"runs/bad\", \"scenes\": [{\"name\": \"a\", \"path\": \"$WORK\", \"format\": \"replika\"}]}" \
  'format'
expect_bad "wrong type" '{"output_root": "runs/bad", "scenes": [{"name": "a", "demo": true, "views": [1]}]}' \
  'views: must be an integer, got \[1\]'
echo '{"train": ' > "$WORK/broken.json"
expect_bad "config file that is not JSON (read in-process, as the segment app reads it)" \
  '{"output_root": "runs/bad", "scenes": [{"name": "a", "demo": true, "config": "broken.json"}]}' \
  'broken\.json: not valid JSON'
expect_bad "missing input file" \
  '{"output_root": "runs/bad", "options": {"config": "nope.json"}, "scenes": [{"name": "a", "demo": true}]}' \
  'options\.config: .*nope\.json does not exist'
expect_bad "reserved key" '{"output_root": "runs/bad", "scenes": [{"name": "a", "demo": true, "out": "x"}]}' \
  'out: set by pcl_spnerf_batch'

# --- a direct run of one scene: the reference labels ------------------------------------------
"$SEG" --demo "$WORK/direct" --layout office --seed 3 --views 10 --points 6000 --config "$WORK/tiny.json" --no-renders \
  > "$WORK/direct.log" 2>&1 && ok "direct pcl_spnerf_segment run" || bad "direct run: $(tail -3 "$WORK/direct.log")"

# --- local engine ----------------------------------------------------------------------------
t0=$(date +%s)
"$B" run "$WORK/local.json" -j 2 > "$WORK/local.log" 2>&1
rc=$?
[ $rc -eq 1 ] && ok "local run: exit 1 (one scene failed), in $(( $(date +%s) - t0 )) s" \
  || bad "local run rc $rc: $(tail -20 "$WORK/local.log")"
L="$WORK/runs/local"
grep -q "GNU parallel -j 2" "$WORK/local.log" && [ -s "$L/batch/joblog.tsv" ] && ok "GNU parallel with a joblog" \
  || bad "parallel / joblog"
cmp -s "$L/office_s3/labels.txt" "$WORK/direct/labels.txt" && ok "batch labels = direct run labels" \
  || bad "labels differ from the direct run"
[ -s "$L/living_s4/labels.txt" ] && ok "second scene done" || bad "second scene"
python3 - "$L/report.json" "$L/batch/status/broken.json" <<'PY' && ok "report.json: 2 done, broken one failed with its error" || bad "report.json"
import json, sys
r = json.load(open(sys.argv[1]))
st = {s["name"]: s for s in r["scenes"]}
assert st["office_s3"]["status"] == "done" and st["living_s4"]["status"] == "done", st
assert st["broken"]["status"] == "failed", st["broken"]
assert "short_gt.txt" in st["broken"]["reason"] and "labels for a cloud of 6000 points" in st["broken"]["reason"], st["broken"]["reason"]
assert st["broken"]["log"].endswith("broken.log") and st["broken"]["exit_code"] == 2
assert r["scenes_done"] == 2 and r["scenes_failed"] == 1
assert 0 < r["pooled"]["miou"] <= 1 and 0 < r["pooled"]["macc"] <= 1
for n in ("office_s3", "living_s4"):
    assert st[n]["seconds"] > 0 and st[n]["peak_mib"] > 0 and st[n]["miou"] is not None
b = json.load(open(sys.argv[2]))
assert b["status"] == "failed" and b["exit_code"] == 2
PY
[ -s "$L/report.md" ] && [ -s "$L/per_class_iou.png" ] && grep -q "Pooled: mIoU" "$L/report.md" && ok "report.md and the plot" \
  || bad "report.md / per_class_iou.png"

# The pooled metric against confusion counts pooled by hand: the ground truth of the two demo
# clouds (their PLY's label property) against the two labels.txt, counted in python, mIoU and mAcc
# from those counts (OpenNeRF: the plain mean over the classes; every class occurs here).
python3 - "$L/report.json" "$L/office_s3" "$L/living_s4" <<'PY' && ok "pooled mIoU / mAcc = hand-pooled confusion counts" || bad "pooled vs hand-pooled counts"
import json, os, struct, sys
def gt_labels(scene):
    for f in sorted(os.listdir(scene)):
        if not f.endswith(".ply") or "mesh" in f:
            continue
        data = open(os.path.join(scene, f), "rb").read()
        head, body = data.split(b"end_header\n", 1)
        lines = head.decode().splitlines()
        n, props, cur, fmt = 0, [], False, lines[1].split()[1]
        for l in lines:
            w = l.split()
            if w[:2] == ["element", "vertex"]: n = int(w[2]); cur = True
            elif w[0] == "element": cur = False
            elif w[0] == "property" and cur: props.append((w[1], w[2]))
        if not any(p[1] == "label" for p in props): continue
        k = [p[1] for p in props].index("label")
        if fmt == "ascii":
            return [int(float(r.split()[k])) for r in body.decode().split("\n")[:n]]
        codes = {"float": "f", "uchar": "B", "int": "i", "uint": "I", "short": "h", "ushort": "H", "double": "d", "char": "b"}
        st = struct.Struct("<" + "".join(codes[p[0]] for p in props))
        return [int(st.unpack_from(body, i * st.size)[k]) for i in range(n)]
    raise SystemExit("no labelled cloud in " + scene)
r = json.load(open(sys.argv[1]))
names = open(os.path.join(sys.argv[2], "classes.txt")).read().split("\n")[:-1]
C = len(names)
counts = [[0] * C for _ in range(C)]
for run in sys.argv[2:]:
    gt = gt_labels(os.path.join(run, "scene"))
    pred = [int(x) for x in open(os.path.join(run, "labels.txt")).read().split()]
    assert len(gt) == len(pred), (run, len(gt), len(pred))
    for g, p in zip(gt, pred):
        if g < 0: continue
        assert 0 <= p < C, p
        counts[g][p] += 1
assert r["pooled"]["confusion"]["counts"] == [c for row in counts for c in row], "pooled counts differ"
iou, acc = [], []
for c in range(C):
    tp = counts[c][c]; fn = sum(counts[c]) - tp; fp = sum(counts[g][c] for g in range(C)) - tp
    assert tp + fn > 0, "class %d absent" % c
    iou.append(tp / (tp + fp + fn)); acc.append(tp / (tp + fn))
miou, macc = sum(iou) / C, sum(acc) / C
assert abs(r["pooled"]["miou"] - miou) < 1e-12 and abs(r["pooled"]["macc"] - macc) < 1e-12, (r["pooled"]["miou"], miou, r["pooled"]["macc"], macc)
print("hand-pooled: %d classes, mIoU %.4f, mAcc %.4f" % (C, miou, macc))
PY

# A rerun skips the finished scenes (and retries the broken one).
t0=$(date +%s)
"$B" run "$WORK/local.json" -j 2 --sequential > "$WORK/local2.log" 2>&1
[ "$(grep -c 'skipped, already finished' "$WORK/local2.log")" -eq 2 ] && ok "rerun skips the 2 finished scenes ($(( $(date +%s) - t0 )) s)" \
  || bad "rerun: $(cat "$WORK/local2.log")"

# A scene killed during its training is recorded as such; the next run finishes it (a longer
# schedule with checkpoints, so that the kill lands inside the training).
python3 -c 'import json, sys; c = json.load(open(sys.argv[1])); c["train"].update({"steps": 600, "language_start": 150, "consistency_start": 350}); json.dump(c, open(sys.argv[2], "w"))' \
  "$WORK/tiny.json" "$WORK/long.json"
printf '%s\n' '{"output_root": "runs/kill", "options": {"config": "long.json", "views": 10, "points": 6000, "no_renders": true,' \
  ' "checkpoint_every": 100}, "scenes": [{"name": "k", "demo": true, "layout": "office", "seed": 6}]}' > "$WORK/kill.json"
K="$WORK/runs/kill"
"$B" exec "$WORK/kill.json" --name k --resume > "$WORK/kill.log" 2>&1 &
epid=$!
for _ in $(seq 600); do grep -q '^\[train\] \[' "$K/batch/logs/k.log" 2> /dev/null && break; sleep 0.1; done
pkill -KILL -f "pcl_spnerf_segment --demo $K/k " ; wait $epid
if python3 -c 'import json, sys; s = json.load(open(sys.argv[1])); assert s["status"] == "failed" and s["exit_code"] == 137 and "signal 9" in s["error"], s' \
  "$K/batch/status/k.json"; then ok "a killed scene is recorded (signal 9)"; else bad "killed scene status: $(cat "$K/batch/status/k.json")"; fi
"$B" run "$WORK/kill.json" --sequential > "$WORK/kill2.log" 2>&1
grep -q "^k: done" "$WORK/kill2.log" && [ -s "$K/k/labels.txt" ] && ok "the next run finishes the killed scene" \
  || bad "after the kill: $(cat "$WORK/kill2.log")"

# --- Slurm engine: a single-node cluster on localhost ------------------------------------------
if ! command -v slurmctld > /dev/null || ! command -v munged > /dev/null; then
  bad "slurm-wlm / munge not installed (scripts/install_deps.sh)"
  exit 1
fi
mkdir -p "$SL"/{state,spool,log}
mungekey -c -k "$SL/munge.key" > /dev/null 2>&1 || dd if=/dev/urandom of="$SL/munge.key" bs=1024 count=1 2> /dev/null
chmod 600 "$SL/munge.key"
munged --force --socket="$SL/munge.sock" --key-file="$SL/munge.key" --pid-file="$SL/munged.pid" \
  --log-file="$SL/log/munged.log" --seed-file="$SL/munged.seed" > "$SL/log/munged.out" 2>&1 \
  || bad "munged: $(cat "$SL/log/munged.out")"
port=$(( 20000 + ($$ % 20000) ))
H=$(hostname -s)
cat > "$SL/slurm.conf" <<EOF
ClusterName=spnerftest
SlurmctldHost=$H(127.0.0.1)
SlurmctldPort=$port
SlurmdPort=$((port + 1))
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
AuthInfo=socket=$SL/munge.sock
CredType=cred/munge
StateSaveLocation=$SL/state
SlurmdSpoolDir=$SL/spool
SlurmctldPidFile=$SL/slurmctld.pid
SlurmdPidFile=$SL/slurmd.pid
SlurmctldLogFile=$SL/log/slurmctld.log
SlurmdLogFile=$SL/log/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core_Memory
SchedulerType=sched/backfill
SchedulerParameters=sched_interval=2
MpiDefault=none
ReturnToService=2
NodeName=$H NodeAddr=127.0.0.1 CPUs=$(nproc) RealMemory=$(( $(free -m | awk '/^Mem:/ {print $2}') - 512 )) State=UNKNOWN
PartitionName=test Nodes=$H Default=YES MaxTime=INFINITE State=UP
EOF
export SLURM_CONF="$SL/slurm.conf"
slurmctld -f "$SLURM_CONF" && slurmd -f "$SLURM_CONF" || bad "slurm daemons: $(tail -5 "$SL"/log/*.log)"
for _ in $(seq 30); do sinfo -h -o %T 2> /dev/null | grep -q idle && break; sleep 1; done
sinfo -h -o %T | grep -q idle && ok "single-node Slurm up ($(sinfo -h -o '%P %D %T'))" || bad "Slurm node not idle: $(sinfo 2>&1)"

# pcl_spnerf_batch and pcl_spnerf_segment in two folders: the tasks get --segment, the report job
# needs no segment program (a batch binary without one beside it).
mkdir -p "$WORK/batch_bin" "$WORK/segment_bin"
cp "$B" "$WORK/batch_bin/" && cp "$SEG" "$WORK/segment_bin/"
[ ! -e "$WORK/batch_bin/pcl_spnerf_segment" ] || bad "a segment program beside the copied batch program"
t0=$(date +%s)
"$WORK/batch_bin/pcl_spnerf_batch" slurm "$WORK/slurm.json" --submit --cpus 2 --segment "$WORK/segment_bin/pcl_spnerf_segment" \
  > "$WORK/slurm.log" 2>&1 && ok "pcl_spnerf_batch slurm --submit (segment program in another folder)" \
  || bad "slurm submit: $(cat "$WORK/slurm.log")"
S="$WORK/runs/slurm"
grep -q -- "--requeue" "$S/batch/slurm/array.sbatch" && grep -q -- "--array=0-2" "$S/batch/slurm/array.sbatch" \
  && grep -Eq -- "--mem=[0-9]+M" "$S/batch/slurm/array.sbatch" && ok "array script: 3 tasks, --requeue, memory from the estimate" \
  || bad "array.sbatch: $(cat "$S/batch/slurm/array.sbatch" 2>&1)"
for _ in $(seq 240); do [ -z "$(squeue -h 2> /dev/null)" ] && [ -s "$S/report.json" ] && break; sleep 1; done
[ -s "$S/report.json" ] && ok "array and dependent report job finished in $(( $(date +%s) - t0 )) s" \
  || bad "Slurm jobs did not finish: $(squeue 2>&1; cat "$S"/batch/slurm/*.out 2>&1 | tail -20)"
cmp -s "$S/office_s3/labels.txt" "$WORK/direct/labels.txt" && cmp -s "$S/living_s4/labels.txt" "$L/living_s4/labels.txt" \
  && ok "Slurm labels = direct / local labels" || bad "Slurm labels differ"
python3 - "$S/report.json" "$L/report.json" <<'PY' && ok "Slurm report: broken scene failed with its error, pooled = local pooled" || bad "Slurm report"
import json, sys
s, l = json.load(open(sys.argv[1])), json.load(open(sys.argv[2]))
st = {x["name"]: x for x in s["scenes"]}
assert st["broken"]["status"] == "failed" and "labels for a cloud of" in st["broken"]["reason"], st["broken"]
assert s["scenes_done"] == 2
assert s["pooled"]["miou"] == l["pooled"]["miou"] and s["pooled"]["macc"] == l["pooled"]["macc"]
PY
grep -q "report: .*report.md" "$S/batch/slurm/report.out" 2> /dev/null && ok "the report job ran (its output: the table and the report)" \
  || bad "report job output: $(cat "$S/batch/slurm/report.out" 2>&1)"
exit $fail
