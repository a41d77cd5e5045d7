#!/usr/bin/env python3
"""Section 3b: variants of the 10% rule on the kept broad-first runs and on the default run:
rules.py LABEL=DIR=SUITE_JSON ... (as threshold.sh's first line)."""
import json, math, os, sys
R = {"alpha": (0, 10), "beta_m": (0.5, 30), "beta_n": (0.5, 60), "eta": (1.01, 2.0), "l": (0.05, 10),
     "kappa": (1e-4, 1 - 1e-4), "sigma_c_a": (0, 20), "sigma_m_s": (0, 20), "sigma_m_a": (0, 20), "g": (-0.9, 0.95)}
rules = {
 "none": lambda u, pct, v, res: u is None,
 "10%": lambda u, pct, v, res: u is None or pct > 10,
 "10%+resolved": lambda u, pct, v, res: u is None or (pct > 10 and res),
 "10%+verdict und": lambda u, pct, v, res: u is None or (pct > 10 and v == "undetermined"),
 "verdict und": lambda u, pct, v, res: u is None or v == "undetermined",
}
tot = {k: [0,0,0,0] for k in rules}
for arg in sys.argv[1:]:
    label, d, suite = arg.split("=")
    runs = {r["truth"]: r for r in json.load(open(suite))["runs"]}
    for t, run in runs.items():
        f = (os.path.join(os.path.dirname(suite), "default", t, "seed", "result.json") if d == "suite" else os.path.join(d, t, "result.json"))
        if not os.path.exists(f): continue
        r = json.load(open(f))
        for k, p in run["params"].items():
            if p["verdict"] not in ("undetermined", "determined") or p.get("bound_resolved") is not True: continue
            span = R[k][1]-R[k][0]; u = r["uncertainty"][k]; s = r.get("scatter", {}).get(k) or 0.0
            pct = None if u is None else 100*math.sqrt(max(0, u*u-s*s))/span
            for name, rule in rules.items():
                n = rule(u, pct, r["verdict"][k], r["verdict_resolved"][k])
                o = 0 if p["verdict"] == "undetermined" else 2
                tot[name][o] += 1; tot[name][o+1] += n
for name, c in tot.items(): print("%-18s undetermined null %d/%d; determined null %d/%d" % (name, c[1], c[0], c[3], c[2]))
# the default run (seed truth; the 2026-12-14 bound at 2048 paths calls all ten determined)
r = json.load(open("2026-12-18-calibration/runs/default/result.json"))
for name, rule in rules.items():
    nulls = []
    for k in R:
        u = r["uncertainty"][k]; s = r["scatter"][k] or 0.0; span = R[k][1]-R[k][0]
        pct = None if u is None else 100*math.sqrt(max(0, u*u-s*s))/span
        if rule(u, pct, r["verdict"][k], r["verdict_resolved"][k]): nulls.append(k)
    print("%-18s default run null: %s" % (name, ", ".join(nulls)))
