#!/bin/bash
# Is a miss the optimiser's or the image's? The probe loss (2048 pixels x 2 x 256 paths, an unbiased
# estimate of the image error against the 8192-path target) at the truth, at the broad-first end, at
# the one-start end and at the two-widths end, with two probe seeds: probe.sh HAIRCERES_BINARY OUT
# (from the repository root; the targets come from HAIRCERES_CACHE_DIR).
set -u
bin=$1 out=$2
B=docs/experiments/2026-12-18-broad-lobes T=docs/experiments/2026-12-18-two-widths
mkdir -p "$out"
for k in 2027 2028; do
  for t in seed uniform1 uniform2 light1 light2; do
    if [ $k = 2027 ]; then base=docs/experiments/2026-12-18-blocks/suite2027/base/$t; else base=$B/s2028base/$t; fi
    for s in 1 2; do
      f="$out/$k-$t-$s.json"
      [ -f "$f" ] || "$bin" probe --truth $base/truth.json --params $base/truth.json $B/runs/s$k/$t/result.json \
        $base/result.json $T/runs/s$k/$t/result.json --probe-seed $s -o "$f" > "$f.log" 2>&1
    done
  done
done
