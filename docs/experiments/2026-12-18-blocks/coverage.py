#!/usr/bin/env python3
"""Coverage of the reported uncertainty: coverage.py RESULT.json ... Over LM runs with a truth, the
parameters whose verdict at the estimate is "determined" and whose sd is reported: how many lie within
3 sd of the truth, and those that do not (with whether the run started at the truth)."""
import json, sys
inside = total = 0
for f in sys.argv[1:]:
    r = json.load(open(f))
    if not r.get("truth") or r.get("solver") != "lm":
        continue
    for n, sd in r["uncertainty"].items():
        if sd is None or (r.get("verdict") or {}).get(n) != "determined":
            continue
        z = abs(r["params"][n] - r["truth"][n]) / sd
        total += 1
        inside += z <= 3
        if z > 3:
            print("%s %s: %.1f sd%s" % (f, n, z, " (started at the truth)" if r["init"] == r["truth"] else ""))
print("%d of %d within 3 sd (%.0f%%)" % (inside, total, 100.0 * inside / max(total, 1)))
