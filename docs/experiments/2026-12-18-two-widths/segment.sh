#!/bin/bash
# The probe along the segment from the truth to the broad-first end, with a larger probe (4096 pixels x
# 2 x 512 paths), on the two 2028 truths whose broad-first ends the image hardly tells from the truth:
# segment.sh HAIRCERES_BINARY OUT (from the repository root; targets from HAIRCERES_CACHE_DIR).
set -u
bin=$1 out=$2
B=docs/experiments/2026-12-18-broad-lobes
mkdir -p "$out"
for t in light2 uniform2; do
  "$bin" probe --truth $B/s2028base/$t/truth.json --params $B/s2028base/$t/truth.json $B/runs/s2028/$t/result.json \
    --segment 3 --probe-pixels 4096 --probe-spp 512 -o "$out/2028-$t.json" > "$out/2028-$t.log" 2>&1
done
# light2's two ends again, with a four times larger probe and another probe seed.
"$bin" probe --truth $B/s2028base/light2/truth.json --params $B/s2028base/light2/truth.json \
  $B/runs/s2028/light2/result.json --probe-pixels 4096 --probe-spp 2048 --probe-seed 3 \
  -o "$out/2028-light2-ends.json" > "$out/2028-light2-ends.log" 2>&1
