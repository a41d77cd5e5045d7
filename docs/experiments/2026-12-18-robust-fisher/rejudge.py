#!/usr/bin/env python3
"""Judges the suite's estimates against Fisher bounds computed afresh (the estimates do not depend on the bound).
usage: rejudge.py SUITE_JSON FISHER_DIR [RUN_SET=DIR ...]
FISHER_DIR holds new_<truth>_1024_1_0.json (hairceres fisher --params <truth>.json --spp 1024 --seed 1);
each RUN_SET=DIR holds <truth>/result.json; the suite's own runs are the set "base"."""
import json, os, sys

names = ["alpha", "beta_m", "beta_n", "eta", "l", "kappa", "sigma_c_a", "sigma_m_s", "sigma_m_a", "g"]
lower = [0, 0.5, 0.5, 1.01, 0.05, 1e-4, 0, 0, 0, -0.9]
upper = [10, 30, 60, 2.0, 10, 1 - 1e-4, 20, 20, 20, 0.95]
suite = json.load(open(sys.argv[1]))
fisher_dir = sys.argv[2]
sets = dict(a.split("=", 1) for a in sys.argv[3:])
truths = {r["truth"]: {n: r["params"][n]["truth"] for n in names} for r in suite["runs"]}


def errors(label, run):
    if label == "base":
        return {n: run["params"][n]["error_percent_of_range"] for n in names}
    f = os.path.join(sets[label], run["truth"], "result.json")
    if not os.path.exists(f):
        return None
    r = json.load(open(f))
    t = truths[run["truth"]]
    return {n: 100 * (r["params"][n] - t[n]) / (upper[i] - lower[i]) for i, n in enumerate(names)}


def cell(f, n):
    b, sd, res = f["bound_percent_of_range"][n], f["bound_sd_percent"][n], f["resolved"][n]
    s = "%.2g" % b if b is not None else "null"
    s += " ± %.2g" % sd if sd is not None else ""
    return s if res else "(" + s + ")"


print("Bounds (% of range) ± their jackknife sd; in parentheses: unresolved (sd above a quarter of the bound).\n")
print("| truth | " + " | ".join(names) + " |")
print("|" + "---|" * (len(names) + 1))
fishers = {}
for run in suite["runs"]:
    t = run["truth"]
    f = os.path.join(fisher_dir, "new_%s_1024_1_0.json" % t)
    if not os.path.exists(f):
        continue
    fishers[t] = json.load(open(f))
    print("| %s | %s |" % (t, " | ".join(cell(fishers[t], n) for n in names)))
print()
print("| run set | determined and resolved | of them within 5% | determined, unresolved | undetermined and resolved |")
print("|---|---|---|---|---|")
for label in ["base"] + list(sets):
    det = ok = unres = und = 0
    fails = []
    for run in suite["runs"]:
        f = fishers.get(run["truth"])
        e = errors(label, run)
        if f is None or e is None:
            continue
        for n in names:
            v, res = f["verdict"][n], f["resolved"][n]
            if v == "determined" and res:
                det += 1
                if abs(e[n]) <= 5:
                    ok += 1
                else:
                    fails.append("%s %s %.1f%%" % (run["truth"], n, abs(e[n])))
            elif v == "determined":
                unres += 1
            elif v == "undetermined" and res:
                und += 1
    print("| %s | %d | %d | %d | %d |" % (label, det, ok, unres, und))
    if fails:
        print("|  | misses: " + ", ".join(fails) + " | | | |")
