#!/usr/bin/env python3
"""Would the image choose between the two ends? For each suite truth, the image_rel_mse of the run with
one start (base) and of the run with broad lobes first (both rendered with 1024 paths against the same
8192-path target), and the parameter RMS error in % of the ranges. Run from docs/experiments."""
import json
R = {"alpha": (0, 10), "beta_m": (0.5, 30), "beta_n": (0.5, 60), "eta": (1.01, 2.0), "l": (0.05, 10),
     "kappa": (1e-4, 1 - 1e-4), "sigma_c_a": (0, 20), "sigma_m_s": (0, 20), "sigma_m_a": (0, 20), "g": (-0.9, 0.95)}
B = "2026-12-18-broad-lobes"
BASE = {"2027": "2026-12-18-blocks/suite2027/base/{t}/result.json", "2028": B + "/s2028base/{t}/result.json"}
suite26 = {r["truth"]: r for r in json.load(open("2026-12-18-global-phase/suite.json"))["runs"]}


def rms(errors):
    return 100 * (sum(e * e for e in errors) / len(errors)) ** 0.5


print("| truths | truth | base image_rel_mse | base RMS % | broad image_rel_mse | broad RMS % | the image picks | the lower RMS |")
print("|---|---|---|---|---|---|---|---|")
agree = total = 0
for k in ["2027", "2026", "2028"]:
    for t in ["seed", "uniform1", "uniform2", "light1", "light2"]:
        w = json.load(open(B + "/runs/s%s/%s/result.json" % (k, t)))
        broad = rms([(w["params"][n] - w["truth"][n]) / (R[n][1] - R[n][0]) for n in R])
        if k == "2026":
            run = suite26[t]
            mse, base = run["image_rel_mse"], rms([run["params"][n]["error_percent_of_range"] / 100 for n in R])
        else:
            b = json.load(open(BASE[k].format(t=t)))
            mse, base = b["image_rel_mse"], rms([(b["params"][n] - b["truth"][n]) / (R[n][1] - R[n][0]) for n in R])
        picks = "broad" if w["image_rel_mse"] < mse else "base"
        better = "broad" if broad < base else "base"
        total += 1
        agree += picks == better
        print("| %s | %s | %.4f | %.1f | %.4f | %.1f | %s | %s |" % (k, t, mse, base, w["image_rel_mse"], broad, picks, better))
print("\nThe image picks the end with the lower RMS error on %d of %d truths." % (agree, total))
