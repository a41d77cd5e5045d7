#!/bin/bash
# LM with the global phase on the base suite's truths (targets from the shared cache).
# usage: ms.sh BINARY BASE_SUITE_DIR OUT STARTS   (set HAIRCERES_CACHE_DIR to the suite's cache to reuse its targets)
bin=$1 base=$2 out=$3 starts=$4
mkdir -p "$out"
for name in seed uniform1 uniform2 light1 light2; do
  t="$base/default/$name/seed/truth.json"
  while [ ! -f "$base/default/$name/seed/result.json" ]; do sleep 20; done
  [ -f "$out/$name/result.json" ] && continue
  "$bin" --truth "$t" --seed 2026 --lm-starts "$starts" \
    --eval-spp 1024 --initial-spp 16 --out "$out/$name" > "$out/$name.log" 2>&1
done
