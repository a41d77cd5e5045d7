#!/bin/bash
# --lm-two-widths was reverted (d4e26a3): HAIRCERES_BINARY must be built from 6b2261e.
# Broad lobes first on the fresh truths of the 2029 suite (whose own estimates are two
# widths), from the seed's start, with the suite's estimate seed and evaluation paths:
# r2029.sh HAIRCERES_BINARY SUITE_OUT OUT. Each truth waits for the suite's estimate of it, so that its
# target is in HAIRCERES_CACHE_DIR. The suite: hairceres suite --truths 4 --starts seed --seed 2029
# --eval-spp 1024 --initial-spp 64 --lm-two-widths --out SUITE_OUT
set -u
bin=$1 S=$2/default out=$3
mkdir -p "$out/broad"
for t in seed uniform1 uniform2 light1 light2; do
  while [ ! -f $S/$t/seed/result.json ]; do sleep 20; done
  common="--truth $S/$t/seed/truth.json --init $S/$t/seed/start.json --seed 2029 --eval-spp 1024 --initial-spp 64"
  [ -f "$out/broad/$t/result.json" ] || "$bin" $common --lm-broad-outer 15 --out "$out/broad/$t" > "$out/broad/$t.log" 2>&1
done
