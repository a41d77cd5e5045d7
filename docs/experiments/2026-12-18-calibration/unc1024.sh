#!/bin/bash
# The broad-first estimates of the 2030 and 2029 suite truths again (same seeds, so the same
# estimates), with --uncertainty-spp 1024: unc1024.sh HAIRCERES_BINARY OUT (from the repository root;
# targets cached in HAIRCERES_CACHE_DIR).
set -u
bin=$1 out=$2
C=docs/experiments/2026-12-18-calibration T=docs/experiments/2026-12-18-two-widths
for t in seed uniform1 uniform2 light1 light2; do
  S=$C/s2030/default/$t/seed
  "$bin" --truth $S/truth.json --init $S/start.json --seed 2030 --eval-spp 1024 --initial-spp 64 \
    --uncertainty-spp 1024 --out "$out/s2030/$t" > "$out/s2030-$t.log" 2>&1
done
for t in seed uniform1 uniform2 light1 light2; do
  S=$T/s2029/$t
  "$bin" --truth $S/truth.json --init $S/start.json --seed 2029 --eval-spp 1024 --initial-spp 64 \
    --uncertainty-spp 1024 --out "$out/s2029/$t" > "$out/s2029-$t.log" 2>&1
done
