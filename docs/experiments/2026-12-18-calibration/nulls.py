#!/usr/bin/env python3
"""Section 2: the determined parameters (bound <= 2% at the truth) left null, with the verdict at the
estimate and the error: nulls.py LABEL=DIR=SUITE_JSON ... (the arguments of coverage.sh)."""
import json, os, sys
R = {"alpha": (0, 10), "beta_m": (0.5, 30), "beta_n": (0.5, 60), "eta": (1.01, 2.0), "l": (0.05, 10),
     "kappa": (1e-4, 1 - 1e-4), "sigma_c_a": (0, 20), "sigma_m_s": (0, 20), "sigma_m_a": (0, 20), "g": (-0.9, 0.95)}
for arg in sys.argv[1:]:
    label, d, suite = arg.split("=")
    runs = {r["truth"]: r for r in json.load(open(suite))["runs"]}
    for t in runs:
        f = os.path.join(d, t, "result.json")
        if not os.path.exists(f): continue
        r = json.load(open(f)); p = runs[t]["params"]
        for k in R:
            b = p[k]["bound_percent_of_range"]
            if b is None or b > 2: continue
            if r["uncertainty"].get(k) is None:
                e = 100*abs(r["params"][k]-r["truth"][k])/(R[k][1]-R[k][0])
                print(label, t, k, "bound@truth %.2f res %s | verdict@est %s res %s | err %.1f" % (b, p[k].get("bound_resolved"), r["verdict"].get(k), r["verdict_resolved"].get(k), e))
