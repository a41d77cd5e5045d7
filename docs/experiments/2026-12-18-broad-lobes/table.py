#!/usr/bin/env python3
"""Errors (% of range) of runs on the suite truths: table.py LABEL=DIR=SUITE_JSON ... (DIR/<truth>/result.json;
DIR "suite": the suite's own runs).
Bold: the bound at the truth (from the 2027 suite.json, or the 2026 one) is resolved and <= 2%, error > 5%.
After the table, per run: the determined parameters within 5% and every parameter within 5%, over its truths."""
import json, os, sys
R = {"alpha": (0, 10), "beta_m": (0.5, 30), "beta_n": (0.5, 60), "eta": (1.01, 2.0), "l": (0.05, 10),
     "kappa": (1e-4, 1 - 1e-4), "sigma_c_a": (0, 20), "sigma_m_s": (0, 20), "sigma_m_a": (0, 20), "g": (-0.9, 0.95)}
names = list(R)
print("| truth | run | " + " | ".join(names) + " | det. within 5% | wall s |")
print("|---" * (len(names) + 4) + "|")
totals = []
for arg in sys.argv[1:]:
    label, d, suite = arg.split("=")
    det_ok = det_all = every_ok = every_all = 0
    runs = {r["truth"]: r for r in json.load(open(suite))["runs"]}
    for t in ["seed", "uniform1", "uniform2", "light1", "light2"]:
        f = os.path.join(d, t, "result.json")
        if t not in runs or (d != "suite" and not os.path.exists(f)): continue
        p = runs[t]["params"]
        r = json.load(open(f)) if d != "suite" else {"wall_seconds": runs[t]["wall_seconds"]}
        det = {n: p[n].get("bound_resolved", True) and p[n]["bound_percent_of_range"] is not None and p[n]["bound_percent_of_range"] <= 2 for n in names}
        e = ({n: abs(p[n]["error_percent_of_range"]) for n in names} if d == "suite" else
             {n: 100 * abs(r["params"][n] - r["truth"][n]) / (R[n][1] - R[n][0]) for n in names})
        cells = [("**%.1f**" if det[n] and e[n] > 5 else "%.1f") % e[n] for n in names]
        ok = sum(1 for n in names if det[n] and e[n] <= 5); nd = sum(det.values())
        print("| %s | %s | %s | %d/%d | %.0f |" % (t, label, " | ".join(cells), ok, nd, r["wall_seconds"]))
        det_ok += ok; det_all += nd
        every_ok += sum(1 for n in names if e[n] <= 5); every_all += len(names)
    totals.append("%s: determined within 5%% %d/%d, every parameter within 5%% %d/%d" %
                  (label, det_ok, det_all, every_ok, every_all))
print("\n" + "\n".join(totals))
