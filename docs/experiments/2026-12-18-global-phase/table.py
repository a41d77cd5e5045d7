#!/usr/bin/env python3
"""Errors (% of range) of the base suite's runs and of the global-phase runs on the same truths.
usage: table.py BASE_SUITE_JSON MS_DIR [MS_DIR2 ...]"""
import json, os, sys
def truth_of(t):
    """The truth of a suite run: the suite's own folder, else truths/ beside suite.json."""
    here = os.path.dirname(sys.argv[1])
    path = os.path.join(here, "default", t, "seed", "truth.json")
    return json.load(open(path if os.path.exists(path) else os.path.join(here, "truths", t + ".json")))


names = ["alpha", "beta_m", "beta_n", "eta", "l", "kappa", "sigma_c_a", "sigma_m_s", "sigma_m_a", "g"]
lower = [0, 0.5, 0.5, 1.01, 0.05, 1e-4, 0, 0, 0, -0.9]
upper = [10, 30, 60, 2.0, 10, 1 - 1e-4, 20, 20, 20, 0.95]
suite = json.load(open(sys.argv[1]))
print("| truth | run | " + " | ".join(names) + " | RMS | image_rel_mse | wall s |")
print("|" + "---|" * (len(names) + 5))
for run in suite["runs"]:
    t = run["truth"]
    p = run["params"]
    def fmt(v, verdict):
        s = "%.1f" % abs(v)
        return "**" + s + "**" if verdict == "determined" and abs(v) > 5 else s
    errs = [p[n]["error_percent_of_range"] for n in names]
    rms = (sum(e * e for e in errs) / len(errs)) ** 0.5 / 100
    print("| %s | base | %s | %.3f | %.4f | %.1f |" % (t, " | ".join(fmt(p[n]["error_percent_of_range"], p[n]["verdict"]) for n in names), rms, run["image_rel_mse"], run["wall_seconds"]))
    for d in sys.argv[2:]:
        f = os.path.join(d, t, "result.json")
        if not os.path.exists(f):
            continue
        r = json.load(open(f))
        truth = truth_of(t)
        e = [100 * (r["params"][n] - truth[n]) / (upper[i] - lower[i]) for i, n in enumerate(names)]
        rms = (sum(x * x for x in e) / len(e)) ** 0.5 / 100
        print("| %s | %s | %s | %.3f | %.4f | %.1f |" % (t, os.path.basename(d.rstrip("/")), " | ".join(fmt(x, p[n]["verdict"]) for x, n in zip(e, names)), rms, r["image_rel_mse"], r["wall_seconds"]))
print()
print("Bounds (% of range) at each truth, from the base suite (null: none):")
for run in suite["runs"]:
    p = run["params"]
    print("- %s: " % run["truth"] + ", ".join("%s %s" % (n, "%.2f" % p[n]["bound_percent_of_range"] if p[n]["bound_percent_of_range"] is not None else "null") for n in names))
print()
print("Determined parameters (bound <= 2%) within 5% of their range, per run set:")
for label in ["base"] + [os.path.basename(d.rstrip("/")) for d in sys.argv[2:]]:
    total = passed = 0
    for run in suite["runs"]:
        t = run["truth"]
        p = run["params"]
        if label == "base":
            errs = {n: p[n]["error_percent_of_range"] for n in names}
        else:
            f = os.path.join([d for d in sys.argv[2:] if os.path.basename(d.rstrip("/")) == label][0], t, "result.json")
            if not os.path.exists(f):
                continue
            r = json.load(open(f))
            truth = truth_of(t)
            errs = {n: 100 * (r["params"][n] - truth[n]) / (upper[i] - lower[i]) for i, n in enumerate(names)}
        for n in names:
            if p[n]["verdict"] == "determined":
                total += 1
                passed += abs(errs[n]) <= 5
    print("- %s: %d of %d" % (label, passed, total))
