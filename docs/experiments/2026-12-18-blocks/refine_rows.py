#!/usr/bin/env python3
"""The refinement table: errors in % of range at the tail average, after each refinement and at the
estimate, with each row's subset loss (the whole image's, for the refinements' rows), and each
run's first subset loss. refine_rows.py RUN_DIR [OTHER_RUN_DIR ...]; the first is the refined run."""
import csv, json, sys
R = {"alpha": (0, 10), "beta_m": (0.5, 30), "beta_n": (0.5, 60), "eta": (1.01, 2.0), "l": (0.05, 10),
     "kappa": (1e-4, 1 - 1e-4), "sigma_c_a": (0, 20), "sigma_m_s": (0, 20), "sigma_m_a": (0, 20), "g": (-0.9, 0.95)}
run = sys.argv[1]
r = json.load(open(run + "/result.json"))
rows = list(csv.DictReader(open(run + "/history.csv")))
refined = r["iterations"] - r["settings"]["lm_max_outer"]  # the last rows are the refinements' starts
def errors(p):
    return " | ".join("%.1f" % (100 * abs(float(p[n]) - r["truth"][n]) / (R[n][1] - R[n][0])) for n in R)
print("| point | " + " | ".join(R) + " | loss at it |")
for k, row in enumerate(rows[len(rows) - refined:]):
    label = "tail average" if k == 0 else "after refinement %d" % k
    print("| %s | %s | %.4f |" % (label, errors(row), float(row["loss"])))
print("| the estimate | %s | |" % errors(r["params"]))
for d in sys.argv[1:]:
    print(d, "first subset loss", list(csv.DictReader(open(d + "/history.csv")))[0]["loss"])
