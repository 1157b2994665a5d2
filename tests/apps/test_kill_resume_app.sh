#!/usr/bin/env bash
# Crash safety: a demo run killed with SIGKILL at random moments and rerun with --resume ends
# with exactly the outputs of an uninterrupted run (same seed, one thread), and after every
# kill the folder holds only complete files (or none).
set -u
: "${BIN:?}" "${DATA:?}"
WORK=$(mktemp -d "${TMPDIR:-/tmp}/spnerf_kill.XXXXXX")
trap 'rm -rf "$WORK"' EXIT
fail=0
ok () { echo "ok: $1"; }
bad () { echo "FAIL: $1"; fail=1; }
CFG="$DATA/configs/tiny_demo.json"
args=(--views 12 --points 8000 --config "$CFG" --threads 1 --checkpoint-every 5 --no-renders --seed 3)

t0=$(date +%s%N)
"$BIN/pcl_spnerf_segment" --demo "$WORK/ref" "${args[@]}" > "$WORK/ref.log" 2>&1 || { echo "FAIL: reference run"; exit 1; }
ref_ms=$(( ($(date +%s%N) - t0) / 1000000 ))
echo "uninterrupted run: $ref_ms ms"

complete () { # every visible output that exists is complete
  local d=$1
  if [ -e "$d/labels.txt" ] && [ "$(wc -l < "$d/labels.txt")" -ne 8000 ]; then return 1; fi
  if [ -e "$d/report.json" ] && ! python3 -c "import json,sys; json.load(open(sys.argv[1]))" "$d/report.json"; then return 1; fi
  if [ -e "$d/stages.json" ] && ! python3 -c "import json,sys; json.load(open(sys.argv[1]))" "$d/stages.json"; then return 1; fi
  return 0
}

RANDOM=42
kills=0; resumed=0
for attempt in $(seq 1 12); do
  "$BIN/pcl_spnerf_segment" --demo "$WORK/k" "${args[@]}" --resume > "$WORK/k$attempt.log" 2>&1 &
  pid=$!
  delay=$(( ref_ms * (10 + RANDOM % 50) / 100 ))   # 10 .. 59 % of an uninterrupted run, in ms
  sleep "$(printf '%d.%03d' $((delay / 1000)) $((delay % 1000)))"
  if kill -0 $pid 2> /dev/null; then
    kill -9 $pid; wait $pid 2> /dev/null
    kills=$((kills + 1))
    complete "$WORK/k" || bad "incomplete output after kill $kills"
  else
    wait $pid; rc=$?
    [ $rc -eq 0 ] || bad "run $attempt exited $rc: $(tail -3 "$WORK/k$attempt.log")"
    break
  fi
  grep -q "resumed from" "$WORK/k$attempt.log" && resumed=$((resumed + 1))
done
# Finish (the loop may have ended on a kill).
"$BIN/pcl_spnerf_segment" --demo "$WORK/k" "${args[@]}" --resume > "$WORK/final.log" 2>&1 || bad "final run: $(tail -3 "$WORK/final.log")"
grep -q "resumed from" "$WORK"/k*.log "$WORK/final.log" && resumed=$((resumed + 1))
echo "kills: $kills, runs that resumed from a checkpoint: $resumed"
[ $kills -ge 2 ] && ok "killed $kills times" || bad "only $kills kills (runs too fast for the delays?)"
[ $resumed -ge 1 ] && ok "resumed from a checkpoint" || bad "never resumed from a checkpoint"
cmp -s "$WORK/ref/labels.txt" "$WORK/k/labels.txt" && ok "labels identical to the uninterrupted run" || bad "labels differ"
cmp -s "$WORK/ref/field.bin" "$WORK/k/field.bin" && ok "field.bin identical to the uninterrupted run" || bad "field.bin differs"
cmp -s "$WORK/ref/embeddings.bin" "$WORK/k/embeddings.bin" && ok "embeddings identical" || bad "embeddings differ"
[ -z "$(find "$WORK/k" -name '.*.tmp.*')" ] && ok "no temporary files left" || bad "temporary files left"
[ $fail -eq 0 ] && echo "all kill/resume checks passed" || exit 1
