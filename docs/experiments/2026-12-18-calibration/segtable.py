#!/usr/bin/env python3
"""The probe loss along each segment from the truth (t = 0) to the broad-first end (t = 1), two probe
seeds, and what it says about the miss: segtable.py DIR ... (DIR/<suite>-<truth>-<seed>.json, as
segments.sh writes them; the two-widths notebook's 2028 files are read as well when given).

noise: |d1 - d2| / sqrt(2), d = loss(end) - loss(truth) per seed: a one-pair estimate of the sd of d.
rise:  the least, over the two seeds, of max(interior) - loss(end): above 0, the end is a minimum
       along the segment.
class: the end above the truth with both seeds by more than 2 noise: "worse minimum" where the rise
       exceeds 2 noise (the optimiser's: a wrong basin), else "slope" (the optimiser's: not there
       yet); the end not above the truth: "second minimum" where the interior rises above both
       ends by more than 2 noise (the image's: as deep as the truth's at this resolution), else
       "flat" (the probe cannot tell the two ends apart).
"""
import glob, json, math, os, re, sys

rows = {}
for d in sys.argv[1:]:
    for f in sorted(glob.glob(os.path.join(d, "*.json"))):
        m = re.match(r"(\d+)-(\w+)-(\d+)\.json$", os.path.basename(f))
        if not m:
            continue
        losses = [p["loss"] for p in json.load(open(f))["points"]]
        rows.setdefault((m.group(1), m.group(2)), []).append(losses)
print("| suite | truth | loss at t = 0, 0.25, 0.5, 0.75, 1 (probe seed 1; seed 2) | end - truth | noise | rise | class |")
print("|---|---|---|---|---|---|---|")
count = {}
for (suite, truth), runs in sorted(rows.items()):
    if len(runs) < 2:
        continue
    d = [r[-1] - r[0] for r in runs]
    noise = abs(d[0] - d[1]) / math.sqrt(2)
    rise = min(max(r[1:-1]) - r[-1] for r in runs)
    barrier = min(max(r[1:-1]) - max(r[0], r[-1]) for r in runs)
    if all(x > 2 * noise for x in d):
        c = "worse minimum" if rise > 2 * noise else "slope"
    else:
        c = "second minimum" if barrier > 2 * noise else "flat"
    count[c] = count.get(c, 0) + 1
    curve = "; ".join(" ".join("%.5f" % x for x in r) for r in runs)
    print("| %s | %s | %s | %+.5f / %+.5f | %.5f | %+.5f | %s |" % (suite, truth, curve, d[0], d[1], noise, rise, c))
print("\n" + ", ".join("%s %d" % kv for kv in sorted(count.items())))
