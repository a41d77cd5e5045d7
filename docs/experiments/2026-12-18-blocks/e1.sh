#!/bin/bash
# Section 1: LM on 4x4 blocks from the truth of light1, seeds 7-9; and every block for 10 outer iterations.
# e1.sh HAIRCERES_BINARY_OF_aee243d OUT_DIR   (HAIRCERES_CACHE_DIR as for any run)
set -euo pipefail
bin=$1; out=$2
T=$(cd "$(dirname "$0")/../2026-12-18-global-phase/truths" && pwd)
mkdir -p "$out"
for s in 7 8 9; do
  "$bin" --truth "$T/light1.json" --init "$T/light1.json" --seed $s --eval-spp 1024 \
      --lm-block-side 4 --lm-spp 64 --lm-deriv-spp 16 --out "$out/b4_light1_$s"
done
"$bin" --truth "$T/light1.json" --init "$T/light1.json" --seed 7 --eval-spp 1024 \
    --lm-block-side 4 --lm-pixels 100000 --lm-spp 64 --lm-deriv-spp 16 --lm-outer 10 -v --out "$out/t1"
