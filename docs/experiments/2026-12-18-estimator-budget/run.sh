#!/bin/bash
# LM started at the truth: its stationary spread, default subsets and growing ones.
# usage: run.sh BINARY OUT TRUTH... ; HAIRCERES_CACHE_DIR must hold the suite's targets
B=$1; O=$2; shift 2
G=$(cd "$(dirname "$0")/../2026-12-18-global-phase/truths" && pwd)
for t in "$@"; do
  $B --truth $G/$t.json --init $G/$t.json --seed 7 --eval-spp 1024 --out $O/$t/default > $O/$t.default.log 2>&1
  $B --truth $G/$t.json --init $G/$t.json --seed 7 --eval-spp 1024 --lm-start-pixels 128 --lm-pixels 2048 --out $O/$t/grow2048 > $O/$t.grow2048.log 2>&1
done
