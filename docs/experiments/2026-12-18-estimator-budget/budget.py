#!/usr/bin/env python3
"""What any estimator could reach in a time budget, from the image's Fisher bound.

An estimator compares the target with its own Monte Carlo render of the model.
Each pixel's residual then carries the target's noise (T paths) and the
render's (S paths): var = v (1/T + 1/S), so the information falls by
S / (S + T). With a budget of B value paths spread evenly over the P covered
pixels, S = B / P, and the best sd it can reach is

    sd = bound * sqrt(1 + T * P / B).

This ignores the Jacobian paths and the solve (so it is generous), and the
box prior (it only ever helps a bound near the box's 28.9%).

usage: budget.py FISHER_JSON PATHS_PER_SECOND SECONDS [GOAL_PERCENT]
"""
import json, math, sys

fisher = json.load(open(sys.argv[1]))
rate, seconds = float(sys.argv[2]), float(sys.argv[3])
goal = float(sys.argv[4]) if len(sys.argv) > 4 else 5.0
T = fisher["target_spp"]
P = fisher["pixels"]["used"] if isinstance(fisher["pixels"], dict) else fisher["pixels"]
B = rate * seconds
factor = math.sqrt(1.0 + T * P / B)
print(f"T {T} paths, P {P} pixels, B {B:.3g} value paths ({rate:.3g}/s x {seconds:g} s): "
      f"{B / P:.0f} paths per pixel, sd = bound x {factor:.2f}")
print("param | bound %% | resolved | best sd %% | P(|err| <= %g%%)" % goal)
p_all = 1.0  # a truth passes only if every determined parameter does: at most the least of them
for name, b in fisher["bound_percent_of_range"].items():
    if b is None:
        continue
    sd = b * factor
    p = math.erf(goal / (sd * math.sqrt(2.0)))
    resolved = fisher.get("resolved", {}).get(name)
    if b <= 2.0 and resolved:
        p_all = min(p_all, p)
    print(f"{name} | {b:.3g} | {resolved} | {sd:.3g} | {p:.3f}")
print(f"every resolved determined parameter (bound <= 2%) within {goal:g}%: probability at most {p_all:.3f}")
