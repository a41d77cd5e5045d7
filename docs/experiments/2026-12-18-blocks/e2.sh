#!/bin/bash
# Section 2: LM on 4x4 blocks (128 blocks x (64 + 16) paths per pixel) from the seed's start.
# e2.sh HAIRCERES_BINARY_OF_aee243d OUT_DIR
set -euo pipefail
bin=$1; out=$2
T=$(cd "$(dirname "$0")/../2026-12-18-global-phase/truths" && pwd)
mkdir -p "$out"
for t in light1 uniform1; do
  "$bin" --truth "$T/$t.json" --seed 2026 --eval-spp 1024 --lm-block-side 4 --lm-spp 64 --lm-deriv-spp 16 \
      --out "$out/b4s_$t"
done
