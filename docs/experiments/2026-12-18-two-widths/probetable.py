#!/usr/bin/env python3
"""The probe loss of each end minus the truth's, per probe seed, from probe.sh's files:
probetable.py DIR (DIR/<suite>-<truth>-<probe seed>.json; points: truth, broad first, one start, two
widths). Run from docs/experiments."""
import json, sys
d = sys.argv[1]
ends = ["broad first", "one start", "two widths"]
print("| truths | truth | truth's loss (seeds 1 / 2) | " + " | ".join(e + ": end - truth" for e in ends) + " |")
print("|---|---|---|" + "---|" * len(ends))
above = {e: 0 for e in ends}
total = 0
for k in ["2027", "2028"]:
    for t in ["seed", "uniform1", "uniform2", "light1", "light2"]:
        try:
            runs = [[p["loss"] for p in json.load(open("%s/%s-%s-%d.json" % (d, k, t, s)))["points"]] for s in (1, 2)]
        except FileNotFoundError:
            continue
        total += 1
        cells = []
        for i, e in enumerate(ends):
            diffs = [r[i + 1] - r[0] for r in runs]
            above[e] += all(x > 0 for x in diffs)
            cells.append("%+.4f / %+.4f" % tuple(diffs))
        print("| %s | %s | %.4f / %.4f | %s |" % (k, t, runs[0][0], runs[1][0], " | ".join(cells)))
print("\nThe end's loss above the truth's with both probe seeds, of %d truths: %s" %
      (total, ", ".join("%s %d" % (e, above[e]) for e in ends)))
