#!/bin/bash
# --lm-two-widths was reverted (d4e26a3): HAIRCERES_BINARY must be built from 6b2261e.
# Two widths (--lm-two-widths) on the suite truths of --seed 2027, 2026 and 2028, from the seed's start,
# with each suite's estimate seed and evaluation paths, as the broad-lobe notebook ran them:
# run.sh HAIRCERES_BINARY OUT (from the repository root; the targets come from HAIRCERES_CACHE_DIR,
# rendered there by the suites).
set -u
bin=$1 out=$2
S27=docs/experiments/2026-12-18-blocks/suite2027/base
S26=docs/experiments/2026-12-18-global-phase/truths
S28=docs/experiments/2026-12-18-broad-lobes/s2028base
mkdir -p $out/s2027 $out/s2026 $out/s2028
for t in seed uniform1 uniform2 light1 light2; do
  [ -f $out/s2027/$t/result.json ] || "$bin" --truth $S27/$t/truth.json --init $S27/$t/start.json --seed 2027 \
     --eval-spp 1024 --initial-spp 64 --lm-two-widths --out $out/s2027/$t > $out/s2027/$t.log 2>&1
  [ -f $out/s2028/$t/result.json ] || "$bin" --truth $S28/$t/truth.json --init $S28/$t/start.json --seed 2028 \
     --eval-spp 1024 --initial-spp 64 --lm-two-widths --out $out/s2028/$t > $out/s2028/$t.log 2>&1
  [ -f $out/s2026/$t/result.json ] || "$bin" --truth $S26/$t.json --seed 2026 \
     --eval-spp 1024 --initial-spp 16 --lm-two-widths --out $out/s2026/$t > $out/s2026/$t.log 2>&1
done
