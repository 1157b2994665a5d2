#!/usr/bin/env python3
"""Tables 1-2 on the SIMULATED benchmark from the raw per-run results.

    python3 bench/simulated_table_stats.py bench/results/simulated_table.jsonl > table.md

Per preset: every row's mean +- std over the scenes (layout x seed), and for `spnerf` against
every other row the paired difference (same scene, same seed) with a 95 % bootstrap interval
(10 000 resamples of the scenes, fixed seed) and the wins; then the paper's orderings, each
read as "holds" (the interval is above 0), "reversed" (below 0) or "not resolved" (contains 0).
Simulated CLIP-like features, not CLIP.
"""
import json
import random
import statistics as st
import sys

ROWS = ["spnerf", "spnerf w/o affinity", "spnerf w/o consistency", "spnerf w/o both",
        "lerf render-project", "lerf pointwise", "fusion2d", "fusion2d superpoints"]
# The paper's orderings (Table 1: SPNeRF 17.25 > LERF 10.5 mIoU; Table 2: 17.25 > 17.13 > 15.31 > 13.78).
ORDERINGS = [("spnerf", "lerf render-project", "Table 1: SPNeRF > LERF"),
             ("spnerf", "spnerf w/o affinity", "Table 2: full > w/o affinity"),
             ("spnerf", "spnerf w/o consistency", "Table 2: full > w/o consistency"),
             ("spnerf w/o affinity", "spnerf w/o both", "Table 2: w/o affinity > w/o both"),
             ("spnerf w/o consistency", "spnerf w/o both", "Table 2: w/o consistency > w/o both"),
             ("spnerf", "spnerf w/o both", "Table 2: full > w/o both")]


def bootstrap(diffs, n=10000, seed=1):
    rng = random.Random(seed)
    k = len(diffs)
    means = sorted(sum(diffs[rng.randrange(k)] for _ in range(k)) / k for _ in range(n))
    return means[int(0.025 * n)], means[int(0.975 * n) - 1]


def main(path):
    runs = [json.loads(l) for l in open(path) if l.strip()]
    by = {}
    for r in runs:
        by[(r["preset"], r["layout"], r["seed"], r["row"])] = r
    presets = sorted({r["preset"] for r in runs}, key=lambda p: ["v1", "realistic", "hard"].index(p) if p in ["v1", "realistic", "hard"] else 9)
    commits = sorted({r["commit"] for r in runs})
    print("# Tables 1-2 on the SIMULATED benchmark (simulated CLIP-like features, not CLIP)\n")
    print("Raw results: `%s` (%d runs, commit%s %s); each line holds the command that reproduces it.\n"
          % (path, len(runs), "s" if len(commits) > 1 else "", ", ".join(commits)))
    for preset in presets:
        scenes = sorted({(r["layout"], r["seed"]) for r in runs if r["preset"] == preset})
        print("## preset `%s`: %d scenes (%s)\n" % (preset, len(scenes), ", ".join("%s s%d" % s for s in scenes)))
        # Rows marked "shared" reuse the field of the row above (train_skipped), and rows that
        # differ only in the language stage train the same radiance field: the PSNR is taken
        # over the distinct fields (scene, value), not over the rows that report one.
        trained = [r for r in runs if r["preset"] == preset and r.get("heldout_psnr") is not None
                   and not r.get("train_skipped")]
        fields = sorted({(r["layout"], r["seed"], r["heldout_psnr"]) for r in trained})
        psnr = [f[2] for f in fields]
        if psnr:
            print("Held-out PSNR of the radiance fields: %.1f +- %.1f dB (%d distinct fields of %d trainings).\n"
                  % (st.mean(psnr), st.stdev(psnr) if len(psnr) > 1 else 0, len(psnr), len(trained)))
        print("| row | mIoU | mAcc | spnerf - row, mIoU [95 % CI] | spnerf wins | spnerf - row, mAcc [95 % CI] | s/run |")
        print("|---|---:|---:|---:|---:|---:|---:|")
        for row in ROWS:
            got = [by.get((preset, l, s, row)) for l, s in scenes]
            if any(g is None for g in got):
                if any(g is not None for g in got):
                    print("| %s | incomplete (%d of %d scenes) | | | | | |" % (row, sum(g is not None for g in got), len(got)))
                continue
            mi = [100 * g["miou"] for g in got]
            ma = [100 * g["macc"] for g in got]
            sec = st.mean(g["seconds"] for g in got)
            cells = ["%.1f +- %.1f" % (st.mean(mi), st.stdev(mi) if len(mi) > 1 else 0),
                     "%.1f +- %.1f" % (st.mean(ma), st.stdev(ma) if len(ma) > 1 else 0)]
            if row == "spnerf":
                cells += ["-", "-", "-"]
            else:
                ref = [by[(preset, l, s, "spnerf")] for l, s in scenes]
                dmi = [100 * (a["miou"] - b["miou"]) for a, b in zip(ref, got)]
                dma = [100 * (a["macc"] - b["macc"]) for a, b in zip(ref, got)]
                lo, hi = bootstrap(dmi)
                lo2, hi2 = bootstrap(dma)
                cells += ["%+.1f [%+.1f, %+.1f]" % (st.mean(dmi), lo, hi),
                          "%d / %d" % (sum(d > 0 for d in dmi), len(dmi)),
                          "%+.1f [%+.1f, %+.1f]" % (st.mean(dma), lo2, hi2)]
            cells.append("%.0f" % sec)
            print("| %s | %s |" % (row, " | ".join(cells)))
        print()
        print("| the paper's ordering | paired mIoU difference [95 % CI] | reading |")
        print("|---|---:|---|")
        for a, b, name in ORDERINGS:
            ga = [by.get((preset, l, s, a)) for l, s in scenes]
            gb = [by.get((preset, l, s, b)) for l, s in scenes]
            if any(g is None for g in ga + gb):
                continue
            d = [100 * (x["miou"] - y["miou"]) for x, y in zip(ga, gb)]
            lo, hi = bootstrap(d)
            verdict = "holds" if lo > 0 else ("reversed" if hi < 0 else "not resolved (the interval contains 0)")
            print("| %s | %+.1f [%+.1f, %+.1f] | %s |" % (name, st.mean(d), lo, hi, verdict))
        print()


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "bench/results/simulated_table.jsonl")
