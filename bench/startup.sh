#!/usr/bin/env bash
# Start-up and whole-process figures of pcl_spnerf_superpoints (README "Start-up and linking",
# doc/superpoints.md "Whole process against Segmentator").
#
#   bash bench/startup.sh BUILD_DIR [SEGMENTATOR] [MESH.ply]
#
# 1. `pcl_spnerf_superpoints --help`: mean wall time of RUNS (20) runs (perf stat -r, else a
#    timed loop), peak RSS (/usr/bin/time), number of shared objects loaded (ldd).
# 2. Whole process on a mesh (default: a 200,704-vertex tie-free terrain from
#    bench/make_terrain_mesh.py): ScanNet's `segmentator MESH` (SEGMENTATOR: a built
#    Segmentator binary; without it only our times are printed) against
#    `pcl_spnerf_superpoints MESH --out labels.txt --segs-json f` on 1 thread (Exact, the
#    reference's std::sort) and on 2 threads with --stable-sort; median of REPS (7) runs each,
#    interleaved; wall and CPU (user+sys) time; whether each result is the reference's
#    partition. On a loaded machine compare the CPU times: the wall times then mostly measure
#    the wait for a core.
set -euo pipefail
BUILD=${1:?usage: bench/startup.sh BUILD_DIR [SEGMENTATOR] [MESH.ply]}
SEG=${2:-}
MESH=${3:-}
RUNS=${RUNS:-20}
REPS=${REPS:-7}
HERE=$(cd "$(dirname "$0")" && pwd)
APP="$BUILD/apps/pcl_spnerf_superpoints"
[ -x "$APP" ] || { echo "no $APP"; exit 2; }
WORK=$(mktemp -d "${TMPDIR:-/tmp}/spnerf_startup.XXXXXX")
trap 'rm -rf "$WORK"' EXIT

echo "== pcl_spnerf_superpoints --help ($APP)"
echo "shared objects (ldd): $(ldd "$APP" | wc -l)"
if perf stat -r 1 true > /dev/null 2>&1; then
  perf stat -r "$RUNS" -e task-clock "$APP" --help 2>&1 > /dev/null | grep -E "task-clock|seconds time elapsed" | sed "s/^ */perf stat -r $RUNS: /"
else
  python3 - "$APP" "$RUNS" <<'PY'
import subprocess, sys, time
app, n = sys.argv[1], int(sys.argv[2])
ts = []
for _ in range(n):
    t = time.perf_counter(); subprocess.run([app, "--help"], stdout=subprocess.DEVNULL, check=True); ts.append(time.perf_counter() - t)
print("wall (mean of %d runs): %.4f s (min %.4f, max %.4f)" % (n, sum(ts) / n, min(ts), max(ts)))
PY
fi
/usr/bin/time -f "peak RSS: %M KB" "$APP" --help 2>&1 > /dev/null | tail -1

if [ -z "$MESH" ]; then
  MESH="$WORK/terrain.ply"
  python3 "$HERE/make_terrain_mesh.py" "$MESH" > /dev/null
else
  cp "$MESH" "$WORK/mesh.ply"
  MESH="$WORK/mesh.ply"
fi
echo "== whole process on $(basename "$MESH"): $(grep -a -m1 'element vertex' "$MESH" | awk '{print $3}') vertices, $(grep -a -m1 'element face' "$MESH" | awk '{print $3}') faces; median of $REPS"
python3 - "$APP" "$SEG" "$MESH" "$REPS" "$WORK" <<'PY'
import json, os, statistics, subprocess, sys, time
app, seg, mesh, reps, work = sys.argv[1], sys.argv[2], sys.argv[3], int(sys.argv[4]), sys.argv[5]
env1 = dict(os.environ, OMP_NUM_THREADS="1")
env2 = dict(os.environ, OMP_NUM_THREADS="2")
runs = {}
if seg:
    runs["Segmentator (1 thread)"] = ([seg, mesh], env1, os.path.splitext(mesh)[0] + ".0.010000.segs.json")
runs["pcl_spnerf_superpoints --threads 1"] = (
    [app, mesh, "--threads", "1", "--out", work + "/l1.txt", "--segs-json", work + "/s1.json"], env1, work + "/s1.json")
runs["pcl_spnerf_superpoints --threads 2 --stable-sort"] = (
    [app, mesh, "--threads", "2", "--stable-sort", "--out", work + "/l2.txt", "--segs-json", work + "/s2.json"], env2, work + "/s2.json")
import resource
times = {k: [] for k in runs}
cpu = {k: [] for k in runs}
def child_cpu():
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime
for _ in range(reps):
    for k, (cmd, env, _) in runs.items():
        c = child_cpu()
        t = time.perf_counter()
        subprocess.run(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env, check=True)
        times[k].append(time.perf_counter() - t)
        cpu[k].append(child_cpu() - c)
def partition(path):
    s = json.load(open(path))["segIndices"]
    return s
ref = partition(runs["Segmentator (1 thread)"][2]) if seg else None
def same(a, b):
    pairs = set(zip(a, b))
    return len(pairs) == len(set(a)) == len(set(b))
base = statistics.median(times["Segmentator (1 thread)"]) if seg else None
base_cpu = statistics.median(cpu["Segmentator (1 thread)"]) if seg else None
print("(wall: median, min; CPU: user+sys of the process, median; speed-up = Segmentator / this)")
for k, (cmd, env, out) in runs.items():
    m = statistics.median(times[k])
    mc = statistics.median(cpu[k])
    line = "%-48s wall %.3f s (min %.3f)  CPU %.3f s" % (k, m, min(times[k]), mc)
    if seg and not k.startswith("Segmentator"):
        line += "  speed-up wall %.2fx (min/min %.2fx), CPU %.2fx; same partition: %s" % (
            base / m, min(times["Segmentator (1 thread)"]) / min(times[k]), base_cpu / mc,
            "yes" if same(ref, partition(out)) else "NO")
    print(line)
print("load average: %.2f %.2f %.2f" % os.getloadavg())
PY
