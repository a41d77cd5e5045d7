#!/usr/bin/env python3
"""The seed experiment's errors against the paper's: seedexp.py RESULT.json ..."""
import json, sys
R = {'alpha': (0, 10), 'beta_m': (0.5, 30), 'beta_n': (0.5, 60), 'eta': (1.01, 2.0), 'l': (0.05, 10),'kappa': (1e-4, 1 - 1e-4), 'sigma_c_a': (0, 20), 'sigma_m_s': (0, 20), 'sigma_m_a': (0, 20), 'g': (-0.9, 0.95)}
paper = dict(alpha=1.57, beta_m=2.85, beta_n=4.98, eta=1.18, l=1.69, kappa=0.49, sigma_c_a=0.39, sigma_m_s=2.27, sigma_m_a=0.07, g=0.12)
print("| run | " + " | ".join(R) + " | not closer than the paper | image_rel_mse | wall s |")
print("|---" * (len(R) + 4) + "|")
t = json.load(open(sys.argv[1]))["truth"]
print("| paper | " + " | ".join("%.2f" % (100 * abs(paper[n] - t[n]) / (R[n][1] - R[n][0])) for n in R) + " | | 0.0063 | ~4800 |")
for f in sys.argv[1:]:
    r = json.load(open(f)); p = r["params"]
    e = {n: 100 * abs(p[n] - t[n]) / (R[n][1] - R[n][0]) for n in R}
    ep = {n: 100 * abs(paper[n] - t[n]) / (R[n][1] - R[n][0]) for n in R}
    worse = [n for n in R if e[n] >= ep[n]]
    print("| %s | %s | %s | %.4f | %.0f |" % (f, " | ".join("%.2f" % e[n] for n in R), ", ".join(worse), r["image_rel_mse"], r["wall_seconds"]))
