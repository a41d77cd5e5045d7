#!/bin/bash
# Section 2: 20 outer iterations on 8x8 blocks (128 blocks x (16 + 4) paths per pixel), then 30 on pixels.
# e3.sh HAIRCERES_BINARY_OF_ac1281d OUT_DIR
set -euo pipefail
bin=$1; out=$2
T=$(cd "$(dirname "$0")/../2026-12-18-global-phase/truths" && pwd)
mkdir -p "$out"
for t in light1 uniform1; do
  "$bin" --truth "$T/$t.json" --seed 2026 --eval-spp 1024 --lm-block-side 8 --lm-block-outer 20 \
      --lm-block-spp 16 --lm-block-deriv-spp 4 --out "$out/c8s_$t"
done
