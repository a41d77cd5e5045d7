#!/usr/bin/env python3
"""Errors per truth and run: table.py SUITE.json [LABEL=DIR ...]
The suite's own runs are labelled "base"; each DIR holds <truth>/result.json of further runs on
the suite's truths. A cell is the error in % of the range, bold where the suite's bound at the
truth is resolved and <= 2% (determined) and the error exceeds 5%; each truth's bound row gives
the bound in % of the range (* unresolved)."""
import json, os, sys
R = {"alpha": (0, 10), "beta_m": (0.5, 30), "beta_n": (0.5, 60), "eta": (1.01, 2.0), "l": (0.05, 10),
     "kappa": (1e-4, 1 - 1e-4), "sigma_c_a": (0, 20), "sigma_m_s": (0, 20), "sigma_m_a": (0, 20), "g": (-0.9, 0.95)}
names = list(R)
suite = json.load(open(sys.argv[1]))
extra = [a.split("=", 1) for a in sys.argv[2:]]
print("| truth | run | " + " | ".join(names) + " | wall s |")
print("|---" * (len(names) + 3) + "|")
for run in suite["runs"]:
    t, p = run["truth"], run["params"]
    determined = {n: p[n]["bound_resolved"] and p[n]["bound_percent_of_range"] is not None
                  and p[n]["bound_percent_of_range"] <= 2 for n in names}
    rows = [("base", [abs(p[n]["error_percent_of_range"]) for n in names], run["wall_seconds"])]
    for label, d in extra:
        f = os.path.join(d, t, "result.json")
        if os.path.exists(f):
            r = json.load(open(f))
            rows.append((label, [100 * abs(r["params"][n] - r["truth"][n]) / (R[n][1] - R[n][0]) for n in names],
                         r["wall_seconds"]))
    for label, errors, wall in rows:
        cells = [("**%.1f**" if determined[n] and e > 5 else "%.1f") % e for n, e in zip(names, errors)]
        print("| %s | %s | %s | %.0f |" % (t, label, " | ".join(cells), wall))
    b = ["-" if p[n]["bound_percent_of_range"] is None else
         "%.2f%s" % (p[n]["bound_percent_of_range"], "" if p[n]["bound_resolved"] else "*") for n in names]
    print("| %s | bound | %s | |" % (t, " | ".join(b)))
