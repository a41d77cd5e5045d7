#!/bin/bash
# The global phase (--lm-starts 4) on the suite's truths of --seed 2027, from the seed's start, with the
# suite's estimate seed and evaluation paths: ms4.sh HAIRCERES_BINARY OUT_DIR (from this folder; the targets
# are the suite's, from HAIRCERES_CACHE_DIR). The base runs came from
#   hairceres suite --truths 4 --starts seed --seed 2027 --eval-spp 1024 --initial-spp 64 --out base
set -euo pipefail
bin=$1; out=$2
for t in uniform1 light1 uniform2 light2 seed; do
  "$bin" --truth base/$t/truth.json --init base/$t/start.json --seed 2027 --eval-spp 1024 --initial-spp 64 \
      --lm-starts 4 --out "$out/$t"
done
