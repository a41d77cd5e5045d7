#!/usr/bin/env python3
"""Errors in % of each range of result.json files: errors.py RESULT..."""
import json, sys
R = {"alpha": (0, 10), "beta_m": (0.5, 30), "beta_n": (0.5, 60), "eta": (1.01, 2.0), "l": (0.05, 10),
     "kappa": (1e-4, 1 - 1e-4), "sigma_c_a": (0, 20), "sigma_m_s": (0, 20), "sigma_m_a": (0, 20), "g": (-0.9, 0.95)}
names = list(R)
print("run | " + " | ".join(names) + " | wall s")
for f in sys.argv[1:]:
    r = json.load(open(f))
    e = [100 * abs(r["params"][n] - r["truth"][n]) / (R[n][1] - R[n][0]) for n in names]
    print(f + " | " + " | ".join("%.1f" % x for x in e) + " | %.0f" % r["wall_seconds"])
