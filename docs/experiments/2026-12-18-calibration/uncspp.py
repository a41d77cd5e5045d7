#!/usr/bin/env python3
"""Section 3c: the default run's uncertainty at --uncertainty-spp 256 (the default, = --lm-deriv-spp)
and 1024, the images' part sqrt(u^2 - scatter^2) in % of each range, beside the bound of the
8192-path target at the seed truth (2026-12-14-image-information.md) and the estimate's error.
uncspp.py RESULT_256.json RESULT_1024.json (runs/default, runs/default_unc1024)."""
import json, math, sys
R = {"alpha": (0, 10), "beta_m": (0.5, 30), "beta_n": (0.5, 60), "eta": (1.01, 2.0), "l": (0.05, 10),
     "kappa": (1e-4, 1 - 1e-4), "sigma_c_a": (0, 20), "sigma_m_s": (0, 20), "sigma_m_a": (0, 20), "g": (-0.9, 0.95)}
bound = dict(alpha=0.20, beta_m=0.22, beta_n=0.14, eta=0.07, l=0.19, kappa=0.46, sigma_c_a=0.01, sigma_m_s=0.67,
             sigma_m_a=0.07, g=0.39)
a, b = (json.load(open(f)) for f in sys.argv[1:3])


def image(r, k):
    u, s = r["uncertainty"][k], r["scatter"][k] or 0.0
    return "null" if u is None else "%.2f" % (100 * math.sqrt(max(0.0, u * u - s * s)) / (R[k][1] - R[k][0]))


print("| parameter | bound at the truth | image sd, 256 paths | verdict | image sd, 1024 paths | verdict | scatter | error |")
print("|---|---|---|---|---|---|---|---|")
for k in R:
    span = R[k][1] - R[k][0]
    print("| %s | %.2f | %s | %s | %s | %s | %.2f | %.2f |" % (
        k, bound[k], image(a, k), a["verdict"][k], image(b, k), b["verdict"][k], 100 * (b["scatter"][k] or 0) / span,
        100 * abs(b["params"][k] - b["truth"][k]) / span))
