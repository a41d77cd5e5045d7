#!/bin/bash
# LM's first 10 outer iterations of seed 1: two builds (e.g. d947e25, serial replays, and
# dcad662), interleaved, two pairs; prints each run's wall_seconds. Run from a scratch folder.
# usage: replay_ab.sh OLD_BINARY NEW_BINARY   (HAIRCERES_CACHE_DIR: the cache with the target)
set -e
for pair in 1 2; do
  for b in "$1" "$2"; do
    name=$(basename "$(dirname "$b")")_$(basename "$b")
    "$b" --seed 1 --lm-outer 10 --eval-spp 16 --initial-spp 16 --out "out_${name}_$pair" > "log_${name}_$pair" 2>&1
    python3 -c "import json, sys; print(sys.argv[1], sys.argv[2], json.load(open(sys.argv[3]))['wall_seconds'])" \
      "$b" "$pair" "out_${name}_$pair/result.json"
  done
done
