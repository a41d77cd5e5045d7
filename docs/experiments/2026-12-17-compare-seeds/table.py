#!/usr/bin/env python3
"""The speed-up table of a `hairceres compare --seeds ...` run, as Markdown.

    table.py OUT_DIR/compare.json

One row per probe-loss level: per seed Adam's and LM's first seconds at or
below it and their ratio (">" marks a lower bound: Adam never got there, so
time_budget / t_LM), and the median over the seeds; then the headline levels.
"""
import json
import sys

c = json.load(open(sys.argv[1]))


def cell(x, digits=1):
    return "never" if x is None else f"{x:.{digits}f}"


def ratio(p):
    if p.get("speedup") is None:
        return "-"
    return (">" if p.get("lower_bound") else "") + f"{p['speedup']:.1f}"


seeds = c["seeds"]
head = "| level | probe loss | " + " | ".join(f"seed {s}: Adam s / LM s / speed-up" for s in seeds) + " | median |"
print(head)
print("|" + "---|" * (3 + len(seeds)))
for row in c["speedups"]:
    by_seed = {p["seed"]: p for p in row["per_seed"]}
    cells = []
    for s in seeds:
        p = by_seed.get(s, {})
        cells.append(f"{cell(p.get('adam_seconds'))} / {cell(p.get('lm_seconds'))} / {ratio(p)}")
    med = row.get("median")
    med = "-" if med is None else (">" if row.get("lower_bound") else "") + f"{med:.1f}"
    print(f"| {row['label']} | {row['level']:.5f} | " + " | ".join(cells) + f" | **{med}** |")
print()
for key in ("lm_speedup", "lm_speedup_param_error"):
    h = c.get(key)
    if not h:
        print(f"{key}: null")
        continue
    if h.get("median") is None:  # at_start: the start is already at that level
        print(f"{key}: level {h['level']:.5f}, null (at_start {h.get('at_start')})")
        continue
    per = ", ".join(f"seed {p['seed']}: {ratio(p)}" for p in h["per_seed"])
    print(f"{key}: level {h['level']:.5f}, median {'>' if h['lower_bound'] else ''}{h['median']:.1f} ({per})")
probe = c["probe"]
print(f"probe: initial loss {probe['initial_loss']:.5f}, at the truth {probe['truth_loss']}")
for r in c["runs"]:
    for name in ("lm", "adam"):
        s = r["solvers"][name]
        print(f"seed {r['seed']} {name}: {s['iterations']} iterations, {s['wall_seconds']:.1f} s, "
              f"final probe loss {s['final_loss']:.5f}, param RMS error {s['param_rms_error']:.4f}, "
              f"image_rel_mse {s['image_rel_mse']:.5f}")
