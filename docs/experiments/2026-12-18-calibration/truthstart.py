#!/usr/bin/env python3
"""Section 2: LM started at the truth (the budget notebook's light1 runs): per parameter the error e, the
bound b, the reported sd s and the tail sd t, all in % of the range.
truthstart.py SUITE_JSON TRUTH RUN_DIR ... (from docs/experiments), e.g.
2026-12-18-calibration/truthstart.py 2026-12-18-global-phase/suite.json light1 2026-12-18-estimator-budget/runs/light1/default*"""
import csv, json, math, os, sys
R = {"alpha": (0, 10), "beta_m": (0.5, 30), "beta_n": (0.5, 60), "eta": (1.01, 2.0), "l": (0.05, 10),
     "kappa": (1e-4, 1 - 1e-4), "sigma_c_a": (0, 20), "sigma_m_s": (0, 20), "sigma_m_a": (0, 20), "g": (-0.9, 0.95)}
suite = json.load(open(sys.argv[1])); truth = sys.argv[2]
p = {r["truth"]: r for r in suite["runs"]}[truth]["params"]
for d in sys.argv[3:]:
    r = json.load(open(d + "/result.json"))
    rows = list(csv.DictReader(open(d + "/history.csv")))[1:]
    tail = rows[len(rows) - max(1, len(rows)//3):]
    out = []
    for k in R:
        b = p[k]["bound_percent_of_range"]
        if b is None or b > 2: continue
        span = R[k][1]-R[k][0]
        e = 100*abs(r["params"][k]-r["truth"][k])/span
        s = r["uncertainty"].get(k); s = None if s is None else 100*s/span
        v = [float(x[k]) for x in tail]; m = sum(v)/len(v); sd = 100*math.sqrt(sum((x-m)**2 for x in v)/(len(v)-1))/span
        out.append("%s e%.2f b%.2f s%s t%.2f" % (k, e, b, "null" if s is None else "%.2f" % s, sd))
    print(os.path.basename(d), r.get("settings",{}).get("lm_outer", ""), "; ".join(out))
