#!/bin/bash
# LM's first 10 outer iterations of seed 1, d947e25 (serial replays) against dcad662, interleaved.
export HAIRCERES_CACHE_DIR=/work/main/build/cache
for pair in 1 2; do
  for b in grow/hairceres_grow hairceres_dcad662; do
    /work/exp/$b --seed 1 --lm-outer 10 --eval-spp 16 --initial-spp 16 --out out_$(basename $b)_$pair > log_$(basename $b)_$pair 2>&1
    python3 -c "import json; r=json.load(open('out_$(basename $b)_$pair/result.json')); print('$(basename $b)', $pair, r['wall_seconds'])"
  done
done
