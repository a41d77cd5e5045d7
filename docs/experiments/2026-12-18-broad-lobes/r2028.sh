#!/bin/bash
# Broad lobes first on the truths of the 2028 suite, from the seed's start, with the suite's estimate
# seed and evaluation paths: r2028.sh HAIRCERES_BINARY SUITE_OUT OUT (the suite's targets come from
# HAIRCERES_CACHE_DIR). The suite: hairceres suite --truths 4 --starts seed --seed 2028 --eval-spp 1024
# --initial-spp 64 --out SUITE_OUT
set -u
bin=$1 B=$2/default out=$3
mkdir -p "$out"
for t in uniform1 uniform2 light1 light2 seed; do
  "$bin" --truth $B/$t/seed/truth.json --init $B/$t/seed/start.json --seed 2028 --eval-spp 1024 --initial-spp 64 \
     --lm-broad-outer 15 --lm-broad-floor 0.3 --out "$out/$t" > "$out/$t.log" 2>&1
done
