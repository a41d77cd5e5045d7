#!/usr/bin/env python3
"""Which track the probe kept, with both tail averages' probe losses, and the run's parameter RMS error
(% of the ranges) beside those of one start and of broad lobes first (50 outer iterations each, from the
broad-lobe notebook). Run from docs/experiments."""
import json, re
R = {"alpha": (0, 10), "beta_m": (0.5, 30), "beta_n": (0.5, 60), "eta": (1.01, 2.0), "l": (0.05, 10),
     "kappa": (1e-4, 1 - 1e-4), "sigma_c_a": (0, 20), "sigma_m_s": (0, 20), "sigma_m_a": (0, 20), "g": (-0.9, 0.95)}
B, T = "2026-12-18-broad-lobes", "2026-12-18-two-widths"
BASE = {"2027": "2026-12-18-blocks/suite2027/base/{t}/result.json", "2028": B + "/s2028base/{t}/result.json"}
suite26 = {r["truth"]: r for r in json.load(open("2026-12-18-global-phase/suite.json"))["runs"]}


def rms(r):
    return 100 * (sum(((r["params"][n] - r["truth"][n]) / (R[n][1] - R[n][0])) ** 2 for n in R) / len(R)) ** 0.5


def choice(r):
    note = next(n for n in r["notes"] if "two widths' probe losses" in n)
    narrow, broad = (float(x) for x in re.search(r"narrow: ([0-9.e+-]+) broad: ([0-9.e+-]+)", note).groups())
    return ("broad" if "broad track's" in note else "narrow"), narrow, broad


print("| truths | truth | kept | probe: narrow | probe: broad | beta_n error % | RMS % | one start RMS % | broad first RMS % |")
print("|---|---|---|---|---|---|---|---|---|")
kept = {"narrow": 0, "broad": 0}
sums = [0.0, 0.0, 0.0]  # RMS: two widths, one start, broad first
for k in ["2027", "2026", "2028"]:
    for t in ["seed", "uniform1", "uniform2", "light1", "light2"]:
        r = json.load(open(T + "/runs/s%s/%s/result.json" % (k, t)))
        w = json.load(open(B + "/runs/s%s/%s/result.json" % (k, t)))
        if k == "2026":
            base = 100 * (sum((p["error_percent_of_range"] / 100) ** 2 for p in suite26[t]["params"].values()) / 10) ** 0.5
        else:
            base = rms(json.load(open(BASE[k].format(t=t))))
        c, n, b = choice(r)
        kept[c] += 1
        e = 100 * abs(r["params"]["beta_n"] - r["truth"]["beta_n"]) / 59.5
        for i, v in enumerate((rms(r), base, rms(w))): sums[i] += v
        print("| %s | %s | %s | %.4f | %.4f | %.1f | %.1f | %.1f | %.1f |" % (k, t, c, n, b, e, rms(r), base, rms(w)))
print("\nkept:", kept)
print("mean RMS %%: two widths %.1f, one start %.1f, broad first %.1f" % tuple(x / 15 for x in sums))
