#!/bin/bash
# --lm-two-widths was reverted (d4e26a3): HAIRCERES_BINARY must be built from 6b2261e.
# The seed experiment with two widths: seeds.sh HAIRCERES_BINARY OUT. Seed 1 is evaluated at 8192 paths
# (the README's default run with --lm-two-widths); seeds 2 and 3 give parameters only (16 paths).
set -u
bin=$1 out=$2
mkdir -p "$out"
"$bin" --lm-two-widths --out "$out/seed1" > "$out/seed1.log" 2>&1
for s in 2 3; do
  "$bin" --seed $s --eval-spp 16 --lm-two-widths --out "$out/seed$s" > "$out/seed$s.log" 2>&1
done
