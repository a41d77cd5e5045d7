#!/bin/bash
# Broad lobes first, then one solve on the whole image (--lm-refine-pixels 1000000: every covered pixel
# once, the refinement's defaults), on the suite truths with determined parameters (uniform1 of 2026, one
# determined parameter, was left out for time: the last line did not run), from the
# seed's start, with each suite's estimate seed and evaluation paths: refine.sh HAIRCERES_BINARY OUT
# (from the repository root; targets from HAIRCERES_CACHE_DIR).
set -u
bin=$1 out=$2
S27=docs/experiments/2026-12-18-blocks/suite2027/base
S26=docs/experiments/2026-12-18-global-phase/truths
S28=docs/experiments/2026-12-18-broad-lobes/s2028base
flags="--eval-spp 1024 --lm-broad-outer 15 --lm-refine-pixels 1000000"
mkdir -p $out/s2027 $out/s2026 $out/s2028 $out/seeds
run() { [ -f $out/$1/result.json ] || "$bin" "${@:2}" $flags --out $out/$1 > $out/$1.log 2>&1; }
run s2028/light2 --truth $S28/light2/truth.json --init $S28/light2/start.json --seed 2028 --initial-spp 64
run s2028/uniform2 --truth $S28/uniform2/truth.json --init $S28/uniform2/start.json --seed 2028 --initial-spp 64
run s2026/light1 --truth $S26/light1.json --seed 2026 --initial-spp 16
run s2027/uniform1 --truth $S27/uniform1/truth.json --init $S27/uniform1/start.json --seed 2027 --initial-spp 64
run s2027/uniform2 --truth $S27/uniform2/truth.json --init $S27/uniform2/start.json --seed 2027 --initial-spp 64
run s2026/uniform2 --truth $S26/uniform2.json --seed 2026 --initial-spp 16
run s2026/uniform1 --truth $S26/uniform1.json --seed 2026 --initial-spp 16
# Then, alone, the seed experiment's seeds 1-3 (parameters only; the solve's wall time is the method's).
for s in 1 2 3; do
  [ -f $out/seeds/seed$s/result.json ] || "$bin" --seed $s --lm-broad-outer 15 --lm-refine-pixels 1000000 \
    --eval-spp 16 --out $out/seeds/seed$s > $out/seeds/seed$s.log 2>&1
done
