#!/bin/bash
# Broad lobes first on the suite truths of --seed 2027 and --seed 2026, from the seed's start, with each
# suite's estimate seed and evaluation paths: run.sh HAIRCERES_BINARY OUT K FLOOR (from the repository root;
# the targets come from HAIRCERES_CACHE_DIR, rendered there by the suites).
set -u
bin=$1 out=$2 K=$3 F=$4
S27=docs/experiments/2026-12-18-blocks/suite2027/base
S26=docs/experiments/2026-12-18-global-phase/truths
mkdir -p $out/s2027 $out/s2026
for t in uniform1 uniform2 light1 light2 seed; do
  [ -f $out/s2027/$t/result.json ] && continue
  "$bin" --truth $S27/$t/truth.json --init $S27/$t/start.json --seed 2027 --eval-spp 1024 --initial-spp 64 \
     --lm-broad-outer $K --lm-broad-floor $F --out $out/s2027/$t > $out/s2027/$t.log 2>&1
done
for t in uniform1 light1 uniform2 light2 seed; do
  [ -f $out/s2026/$t/result.json ] && continue
  "$bin" --truth $S26/$t.json --seed 2026 --eval-spp 1024 --initial-spp 16 \
     --lm-broad-outer $K --lm-broad-floor $F --out $out/s2026/$t > $out/s2026/$t.log 2>&1
done
