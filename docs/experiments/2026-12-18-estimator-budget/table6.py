#!/usr/bin/env python3
"""Section 6's table: table6.py BASE_SUITE_FOLDER RUNS_FOLDER (runs/T/o50r, runs/T/o35r)."""
import csv, json, os, sys
R = {"alpha": (0, 10), "beta_m": (0.5, 30), "beta_n": (0.5, 60), "eta": (1.01, 2.0), "l": (0.05, 10),
     "kappa": (1e-4, 1 - 1e-4), "sigma_c_a": (0, 20), "sigma_m_s": (0, 20), "sigma_m_a": (0, 20), "g": (-0.9, 0.95)}
base, runs = sys.argv[1], sys.argv[2]
print("| truth | run | " + " | ".join(R) + " | wall s | refinement's largest move |")
print("|---" * (len(R) + 4) + "|")
for t in ["seed", "uniform1", "uniform2", "light1", "light2"]:
    for name, path in [("base", os.path.join(base, t, "seed", "result.json")),
                       ("50 outer + refine", os.path.join(runs, t, "o50r", "result.json")),
                       ("35 outer + refine", os.path.join(runs, t, "o35r", "result.json"))]:
        if not os.path.exists(path):
            continue
        r = json.load(open(path))
        err = [100 * abs(r["params"][n] - r["truth"][n]) / (R[n][1] - R[n][0]) for n in R]
        move = "-"
        if name != "base":
            start = list(csv.DictReader(open(os.path.join(os.path.dirname(path), "history.csv"))))[-1]
            move = "%.2f" % max(100 * abs(float(start[n]) - r["params"][n]) / (R[n][1] - R[n][0]) for n in R)
        print(f"| {t} | {name} | " + " | ".join("%.1f" % e for e in err) + " | %.0f | %s |" % (r["wall_seconds"], move))
