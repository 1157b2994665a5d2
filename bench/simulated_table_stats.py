#!/usr/bin/env python3
"""Tables 1-2 on the SIMULATED benchmark from the raw per-run results.

    python3 bench/simulated_table_stats.py bench/results/simulated_table.jsonl [MORE.jsonl ...] > table.md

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
        "lerf render-project", "lerf pointwise", "fusion2d", "fusion2d superpoints",
        # not the paper's rows: the SPNeRF field read per point (and voted per superpoint as the
        # fusion row votes, a diagnostic), and the label-free calibrated readouts
        "pointwise", "pointwise superpoints", "spnerf calibrated", "fusion2d superpoints calibrated",
        # the field trained without eq. 5's density loss (density_weight 0), and with language
        # rays balanced over feature clusters (ray_sampling "balanced"; and read per point)
        "spnerf w/o density", "spnerf balanced rays", "pointwise balanced rays"]
# Issue 23's targets, each a paired comparison (a - b >= margin): what holds and what does not.
TARGETS = [("pointwise", "fusion2d", 0.0, "the SPNeRF field read per point >= fusion2d"),
           ("lerf pointwise", "fusion2d", 0.0, "the LERF field read per point >= fusion2d"),
           ("spnerf", "fusion2d superpoints", -5.0, "spnerf within 5 mIoU of fusion2d superpoints (or above)"),
           ("spnerf calibrated", "fusion2d superpoints calibrated", -5.0,
            "spnerf calibrated within 5 mIoU of fusion2d superpoints calibrated (or above)"),
           ("spnerf", "lerf pointwise", 0.0, "spnerf > LERF read per point"),
           ("spnerf calibrated", "spnerf", 0.0, "calibration helps spnerf"),
           ("fusion2d superpoints calibrated", "fusion2d superpoints", 0.0, "calibration helps the superpoint vote")]
# Where spnerf's gap to fusion2d superpoints comes from, step by step (the steps add up to it).
ACCOUNT = [("fusion2d superpoints", "pointwise superpoints",
            "the features: fused 2D features vs the field's, the same vote over every point of a superpoint"),
           ("pointwise superpoints", "spnerf w/o affinity",
            "the merging: a vote over every point vs the median relevancy of N_p samples (same field)"),
           ("spnerf w/o affinity", "spnerf", "the affinity step (eq. 8-10)"),
           ("pointwise superpoints", "pointwise", "the superpoint vote over the field read per point")]
FIDELITY_ROWS = ["spnerf", "spnerf w/o consistency", "lerf pointwise", "pointwise balanced rays"]
# The paper's orderings (Table 1: SPNeRF 17.25 > LERF 10.5 mIoU; Table 2: 17.25 > 17.13 > 15.31 > 13.78).
ORDERINGS = [("spnerf", "lerf render-project", "Table 1: SPNeRF > LERF"),
             ("spnerf", "spnerf w/o affinity", "Table 2: full > w/o affinity"),
             ("spnerf", "spnerf w/o consistency", "Table 2: full > w/o consistency"),
             ("spnerf w/o affinity", "spnerf w/o both", "Table 2: w/o affinity > w/o both"),
             ("spnerf w/o consistency", "spnerf w/o both", "Table 2: w/o consistency > w/o both"),
             ("spnerf", "spnerf w/o both", "Table 2: full > w/o both"),
             ("spnerf", "spnerf w/o density", "full > w/o density (eq. 5; not in the paper's Table 2)"),
             ("spnerf balanced rays", "spnerf", "balanced language rays > uniform (not the paper's)"),
             ("pointwise balanced rays", "pointwise", "balanced language rays > uniform, the field read per point")]


def bootstrap(diffs, n=10000, seed=1):
    rng = random.Random(seed)
    k = len(diffs)
    means = sorted(sum(diffs[rng.randrange(k)] for _ in range(k)) / k for _ in range(n))
    return means[int(0.025 * n)], means[int(0.975 * n) - 1]


def paired(by, preset, scenes, a, b):
    """Row a - row b, mIoU in points, per scene of the preset; None unless both ran on every scene."""
    ga = [by.get((preset, l, s, a)) for l, s in scenes]
    gb = [by.get((preset, l, s, b)) for l, s in scenes]
    if any(g is None for g in ga + gb):
        return None
    return [100 * (x["miou"] - y["miou"]) for x, y in zip(ga, gb)]


def main(paths):
    path = " + ".join(paths)
    runs = [json.loads(l) for p in paths for l in open(p) if l.strip()]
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
            if row == "spnerf" or any(by.get((preset, l, s, "spnerf")) is None for l, s in scenes):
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
        print("| issue 23's target | paired mIoU difference a - b [95 % CI] | reading |")
        print("|---|---:|---|")
        for a, b, margin, name in TARGETS:
            d = paired(by, preset, scenes, a, b)
            if d is None:
                continue
            lo, hi = bootstrap(d)
            verdict = ("holds" if lo > margin else ("does not hold" if hi < margin
                       else "not resolved (the interval contains %+.0f)" % margin))
            print("| %s | %+.1f [%+.1f, %+.1f] | %s |" % (name, st.mean(d), lo, hi, verdict))
        print()
        account = [(a, b, name, paired(by, preset, scenes, a, b)) for a, b, name in ACCOUNT]
        if any(d is not None for _, _, _, d in account):
            print("| where spnerf's gap to fusion2d superpoints comes from | paired mIoU difference a - b [95 % CI] |")
            print("|---|---:|")
            for a, b, name, d in account:
                if d is not None:
                    lo, hi = bootstrap(d)
                    print("| %s (`%s` - `%s`) | %+.1f [%+.1f, %+.1f] |" % (name, a, b, st.mean(d), lo, hi))
            print()
        # The first step per class: each class's share of the mIoU gap between the two votes
        # (its IoU difference / the classes scored in the scene, averaged over the scenes).
        a, b = ACCOUNT[0][0], ACCOUNT[0][1]
        pairs = [(by.get((preset, l, s, a)), by.get((preset, l, s, b))) for l, s in scenes]
        if all(x and y for x, y in pairs):
            share, iou_a, iou_b = {}, {}, {}
            for x, y in pairs:
                scored = [c for c, v in x["per_class_iou"].items() if v is not None]
                for c in scored:
                    va, vb = x["per_class_iou"][c], y["per_class_iou"].get(c) or 0.0
                    share.setdefault(c, []).append(100 * (va - vb) / len(scored))
                    iou_a.setdefault(c, []).append(100 * va)
                    iou_b.setdefault(c, []).append(100 * vb)
            print("| class | `%s` IoU | `%s` IoU | its share of the mIoU gap [95 %% CI] |" % (a, b))
            print("|---|---:|---:|---:|")
            for c in sorted(share, key=lambda c: -st.mean(share[c])):
                lo, hi = bootstrap(share[c])
                print("| %s | %.1f | %.1f | %+.2f [%+.2f, %+.2f] |"
                      % (c, st.mean(iou_a[c]), st.mean(iou_b[c]), st.mean(share[c]), lo, hi))
            print()
        # The fields' fidelity to their own features (report.json "fidelity", doc/field.md):
        # mean over the scenes, per query scale.
        fid_rows = [r for r in FIDELITY_ROWS if all(by.get((preset, l, s, r), {}).get("fidelity") for l, s in scenes)]
        if fid_rows:
            print("| field of | scale | mean cos(f, t) | cone f | cone t | cone f - t [95 % CI] | arg-max agreement (2D leave-one-view-out) | accuracy f / t |")
            print("|---|---:|---:|---:|---:|---:|---:|---:|")
            for row in fid_rows:
                fs = [by[(preset, l, s, row)]["fidelity"]["scales"] for l, s in scenes]
                for k in range(min(len(f) for f in fs)):
                    e = [f[k] for f in fs]
                    m = lambda key: st.mean(x[key] for x in e if x.get(key) is not None)
                    dc = [x["field_cone"] - x["target_cone"] for x in e]
                    lo, hi = bootstrap(dc)
                    acc = ("%.3f / %.3f" % (m("field_accuracy"), m("target_accuracy"))
                           if all(x.get("field_accuracy") is not None for x in e) else "-")
                    print("| %s | %d (%.2f m) | %.3f | %.3f | %.3f | %+.3f [%+.3f, %+.3f] | %.3f (%.3f) | %s |"
                          % (row, k, m("scale"), m("mean_cos"), m("field_cone"), m("target_cone"), st.mean(dc), lo, hi,
                             m("agreement"), m("loo_agreement"), acc))
            print()
        # Per class at the smallest scale (runs whose report has fidelity "per_class"): where the
        # field loses to its own targets, the accuracy and the mean class margin of f and of t.
        pc_rows = [r for r in FIDELITY_ROWS + ["pointwise"]
                   if all("per_class" in (by.get((preset, l, s, r), {}).get("fidelity") or {"scales": [{}]})["scales"][0]
                          for l, s in scenes)]
        for row in pc_rows:
            prs = [by[(preset, l, s, row)] for l, s in scenes]
            classes = list(prs[0]["per_class_iou"].keys())
            print("| field of `%s`, smallest scale | points | accuracy f / t | margin f / t | margin f - t [95 %% CI] |" % row)
            print("|---|---:|---:|---:|---:|")
            for k, c in enumerate(classes):
                e = [r["fidelity"]["scales"][0]["per_class"] for r in prs]
                have = [x for x in e if x["field_margin"][k] is not None]
                if not have:
                    continue
                m = lambda key: st.mean(x[key][k] for x in have)
                d = [x["field_margin"][k] - x["target_margin"][k] for x in have]
                lo, hi = bootstrap(d)
                print("| %s | %.0f | %.2f / %.2f | %+.3f / %+.3f | %+.3f [%+.3f, %+.3f] |"
                      % (c, m("points"), m("field_accuracy"), m("target_accuracy"), m("field_margin"),
                         m("target_margin"), st.mean(d), lo, hi))
            print()
        print("| the paper's ordering | paired mIoU difference [95 % CI] | reading |")
        print("|---|---:|---|")
        for a, b, name in ORDERINGS:
            d = paired(by, preset, scenes, a, b)
            if d is None:
                continue
            lo, hi = bootstrap(d)
            verdict = "holds" if lo > 0 else ("reversed" if hi < 0 else "not resolved (the interval contains 0)")
            print("| %s | %+.1f [%+.1f, %+.1f] | %s |" % (name, st.mean(d), lo, hi, verdict))
        print()


if __name__ == "__main__":
    main(sys.argv[1:] if len(sys.argv) > 1 else ["bench/results/simulated_table.jsonl"])
