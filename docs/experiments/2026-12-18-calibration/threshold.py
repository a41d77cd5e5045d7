#!/usr/bin/env python3
"""The uncertainty's 10% rule, applied to kept runs: a reported sd above THRESHOLD% of the range
(the images' part, sqrt(u^2 - scatter^2)) reported null. Per run set: of the parameters the suite's
resolved bound at the truth calls undetermined (> 10%), how many are null without and with the
rule; of those it calls determined (<= 2%), the same, with each newly null one listed.
threshold.py THRESHOLD LABEL=DIR=SUITE_JSON ... (DIR/<truth>/result.json; DIR "suite": the suite's
own runs, SUITE_DIR/default/<truth>/seed/result.json)."""
import json, math, os, sys

R = {"alpha": (0, 10), "beta_m": (0.5, 30), "beta_n": (0.5, 60), "eta": (1.01, 2.0), "l": (0.05, 10),
     "kappa": (1e-4, 1 - 1e-4), "sigma_c_a": (0, 20), "sigma_m_s": (0, 20), "sigma_m_a": (0, 20), "g": (-0.9, 0.95)}
thr = float(sys.argv[1])
total = [0, 0, 0, 0, 0, 0]
for arg in sys.argv[2:]:
    label, d, suite = arg.split("=")
    runs = {r["truth"]: r for r in json.load(open(suite))["runs"]}
    c = [0, 0, 0, 0, 0, 0]  # undetermined, null, null with the rule; determined, null, null with the rule
    truths = [0, 0, 0]  # with an undetermined parameter; every one null; with the rule
    for t, run in runs.items():
        before = c[:]
        f = (os.path.join(os.path.dirname(suite), "default", t, "seed", "result.json") if d == "suite"
             else os.path.join(d, t, "result.json"))
        if not os.path.exists(f):
            continue
        r = json.load(open(f))
        for k, p in run["params"].items():
            if p["verdict"] not in ("undetermined", "determined") or p.get("bound_resolved") is not True:
                continue
            span = R[k][1] - R[k][0]
            u, s = r["uncertainty"][k], r.get("scatter", {}).get(k) or 0.0
            image = None if u is None else math.sqrt(max(0.0, u * u - s * s))
            ruled = u is None or 100 * image / span > thr
            o = 0 if p["verdict"] == "undetermined" else 3
            c[o] += 1
            c[o + 1] += u is None
            c[o + 2] += ruled
            if o == 3 and ruled and u is not None:
                e = 100 * abs(r["params"][k] - r["truth"][k]) / span
                print("    newly null, determined: %s %s %s: sd %.1f%%, error %.1f%%, bound %.2f%%" %
                      (label, t, k, 100 * image / span, e, p["bound_percent_of_range"]))
        if c[0] > before[0]:
            truths[0] += 1
            truths[1] += c[1] - before[1] == c[0] - before[0]
            truths[2] += c[2] - before[2] == c[0] - before[0]
    print("%s: undetermined %d, null %d -> %d; determined %d, null %d -> %d; truths with every undetermined one null: "
          "%d -> %d of %d" % (label, *c, truths[1], truths[2], truths[0]))
    total = [a + b for a, b in zip(total, c)]
print("all: undetermined %d, null %d -> %d; determined %d, null %d -> %d" % tuple(total))
