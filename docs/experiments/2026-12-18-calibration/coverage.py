#!/usr/bin/env python3
"""Coverage of the reported uncertainty over kept suite runs, and of the same
uncertainty widened by the scatter of the iterates the estimate averages.

usage: coverage.py LABEL=DIR=SUITE_JSON ...   (DIR/<truth>/{result.json,history.csv}; DIR "suite": the
suite's own runs, SUITE_DIR/default/<truth>/seed/)

A parameter counts when the bound at its truth (the suite's fisher) is <= 2% of
its range (add --resolved to also require the bound to be resolved). For each
it prints the share with |error| <= 3 sigma for
  reported: result.json's "uncertainty" (null: a failure, and counted apart);
  widened:  sqrt(sigma^2 + s^2), s the sd of the last third of the outer
            iterates in history.csv (the ones TailAverage averages).
"""
import csv, json, math, os, sys

R = {"alpha": (0, 10), "beta_m": (0.5, 30), "beta_n": (0.5, 60), "eta": (1.01, 2.0), "l": (0.05, 10),
     "kappa": (1e-4, 1 - 1e-4), "sigma_c_a": (0, 20), "sigma_m_s": (0, 20), "sigma_m_a": (0, 20), "g": (-0.9, 0.95)}
names = list(R)
resolved_only = "--resolved" in sys.argv
args = [a for a in sys.argv[1:] if a != "--resolved"]


def tail_sd(history):
    rows = list(csv.DictReader(open(history)))[1:]  # row 0 is the start
    tail = rows[len(rows) - max(1, len(rows) // 3):]
    out = {}
    for n in names:
        v = [float(r[n]) for r in tail]
        m = sum(v) / len(v)
        out[n] = math.sqrt(sum((x - m) ** 2 for x in v) / max(1, len(v) - 1))
    return out


grand = {"n": 0, "null": 0, "rep": 0, "wid": 0}
for arg in args:
    label, d, suite = arg.split("=")
    runs = {r["truth"]: r for r in json.load(open(suite))["runs"]}
    n = null = rep = wid = 0
    misses = []
    for t in ["seed", "uniform1", "uniform2", "light1", "light2"]:
        run_dir = os.path.join(os.path.dirname(suite), "default", t, "seed") if d == "suite" else os.path.join(d, t)
        f = os.path.join(run_dir, "result.json")
        if t not in runs or not os.path.exists(f):
            continue
        p = runs[t]["params"]
        r = json.load(open(f))
        s = tail_sd(os.path.join(run_dir, "history.csv"))
        for k in names:
            b = p[k]["bound_percent_of_range"]
            if b is None or b > 2 or (resolved_only and not p[k].get("bound_resolved", True)):
                continue
            n += 1
            e = abs(r["params"][k] - r["truth"][k])
            sigma = r["uncertainty"].get(k)
            if sigma is not None and r.get("scatter", {}).get(k) is not None:  # already widened (464720c on)
                sigma = math.sqrt(max(0.0, sigma ** 2 - r["scatter"][k] ** 2))
            if sigma is None:
                null += 1
                continue
            rep += e <= 3 * sigma
            w = math.hypot(sigma, s[k])
            wid += e <= 3 * w
            if e > 3 * w:
                span = R[k][1] - R[k][0]
                misses.append("%s %s: error %.1f%%, sigma %.2f%%, tail sd %.2f%%" %
                              (t, k, 100 * e / span, 100 * sigma / span, 100 * s[k] / span))
    print("%s: %d determined; sigma null on %d; |error| <= 3 sigma: reported %d (%.0f%%), widened %d (%.0f%%)" %
          (label, n, null, rep, 100 * rep / max(1, n), wid, 100 * wid / max(1, n)))
    for m in misses:
        print("    outside 3 widened sigma: " + m)
    for key, v in zip(["n", "null", "rep", "wid"], [n, null, rep, wid]):
        grand[key] += v
print("all: %d determined; sigma null on %d; reported %d (%.0f%%); widened %d (%.0f%%)" %
      (grand["n"], grand["null"], grand["rep"], 100 * grand["rep"] / max(1, grand["n"]),
       grand["wid"], 100 * grand["wid"] / max(1, grand["n"])))
