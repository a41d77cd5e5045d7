#!/usr/bin/env python3
"""The notebook's tables from the kept runs: table.py (from this folder)."""
import json, math, os
R = {"alpha": (0, 10), "beta_m": (0.5, 30), "beta_n": (0.5, 60), "eta": (1.01, 2.0), "l": (0.05, 10),
     "kappa": (1e-4, 1 - 1e-4), "sigma_c_a": (0, 20), "sigma_m_s": (0, 20), "sigma_m_a": (0, 20), "g": (-0.9, 0.95)}
# light1's robust bounds in % of range (2 x 1024 paths; 2026-12-18-robust-fisher.md), determined ones only.
BOUND = {"alpha": 0.32, "beta_m": 0.23, "beta_n": 0.50, "eta": 1.26, "l": 1.75, "sigma_c_a": 0.047, "sigma_m_a": 0.44}
BASE = "../2026-12-18-estimator-budget/runs"
names = list(R)

def errors(path):
    r = json.load(open(path))
    return [100 * abs(r["params"][n] - r["truth"][n]) / (R[n][1] - R[n][0]) for n in names], r

def table(title, runs):
    print("\n" + title + "\n")
    print("| run | " + " | ".join(names) + " | image_rel_mse | its eval paths |")
    print("|---" * (len(names) + 3) + "|")
    for label, path in runs:
        if not os.path.exists(path):
            continue
        e, r = errors(path)
        print("| " + label + " | " + " | ".join("%.1f" % x for x in e) + " | %.4f | %d |" % (r["image_rel_mse"], r["settings"]["eval_spp"]))

def rms_in_bounds(title, paths):
    out = []
    for n in BOUND:
        i = names.index(n)
        sq = [errors(p)[0][i] ** 2 for p in paths]
        out.append("%s %.1f" % (n, math.sqrt(sum(sq) / len(sq)) / BOUND[n]))
    print("\n" + title + ": " + ", ".join(out))

base_truth = [BASE + "/light1/default/result.json", BASE + "/light1/default_s8/result.json",
              BASE + "/light1/default_s9/result.json"]
blocks_truth = ["runs/b4_light1_%d/result.json" % s for s in (7, 8, 9)]
table("From the truth of light1 (seeds 7, 8, 9), errors in % of each range",
      [("defaults, seed %d" % s, p) for s, p in zip((7, 8, 9), base_truth)] +
      [("4 x 4 blocks, seed %d" % s, p) for s, p in zip((7, 8, 9), blocks_truth)] +
      [("4 x 4 blocks, whole image, 10 outer, seed 7", "runs/t1/result.json")])
rms_in_bounds("RMS over the seeds in bounds, defaults", base_truth)
rms_in_bounds("RMS over the seeds in bounds, 4 x 4 blocks", blocks_truth)
runs = []
for t in ("light1", "uniform1"):
    runs += [(t + ": defaults", BASE + "/base/%s/seed/result.json" % t),
             (t + ": 4 x 4 blocks", "runs/b4s_%s/result.json" % t),
             (t + ": 8 x 8 blocks for 20, then pixels", "runs/c8s_%s/result.json" % t)]
table("From the seed's start (estimate --seed 2026), errors in % of each range", runs)
