#!/usr/bin/env python3
"""Two runs of the simulated Tables 1-2, paired by (preset, layout, seed, row): NEW - OLD mIoU with
a 95 % bootstrap interval (the stats script's) and the scenes where NEW is better.

    python3 bench/simulated_table_compare.py bench/results/simulated_table_nocap.jsonl \
        bench/results/simulated_table.jsonl
"""
import json, sys, random, statistics as st
import os
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from simulated_table_stats import bootstrap
old = {(r["preset"], r["layout"], r["seed"], r["row"]): r for r in map(json.loads, open(sys.argv[1]))}
new = {(r["preset"], r["layout"], r["seed"], r["row"]): r for r in map(json.loads, open(sys.argv[2]))}
rows = ["spnerf", "spnerf w/o affinity", "spnerf w/o consistency", "spnerf w/o both", "fusion2d superpoints", "lerf render-project", "lerf pointwise", "fusion2d"]
print("| row | `realistic`: new − old mIoU [95 % CI] | wins | `hard`: new − old mIoU [95 % CI] | wins |")
print("|---|---:|---:|---:|---:|")
for row in rows:
    cells = []
    for p in ["realistic", "hard"]:
        d = [100 * (new[k]["miou"] - old[k]["miou"]) for k in sorted(new) if k[0] == p and k[3] == row and k in old]
        if not d:  # a preset or row one of the runs does not have
            cells.append("– | –")
            continue
        lo, hi = bootstrap(d)
        cells.append("%+.1f [%+.1f, %+.1f] | %d / %d" % (st.mean(d), lo, hi, sum(x > 0 for x in d), len(d)))
    print("| %s | %s |" % (row, " | ".join(cells)))
