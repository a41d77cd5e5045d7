#!/bin/bash
# A fresh suite with the new defaults (broad lobes first, the uncertainty widened by the tail's
# scatter), then one start (--lm-broad-outer 0) on the same truths and estimate seeds:
# run2030.sh HAIRCERES_BINARY OUT (from the repository root; targets cached in HAIRCERES_CACHE_DIR).
set -u
bin=$1 out=$2
"$bin" suite --truths 4 --starts seed --seed 2030 --eval-spp 1024 --initial-spp 64 --out "$out/s2030" \
  > "$out/s2030.log" 2>&1
mkdir -p "$out/one2030"
for t in seed uniform1 uniform2 light1 light2; do
  S=$out/s2030/default/$t/seed
  "$bin" --truth $S/truth.json --init $S/start.json --seed 2030 --eval-spp 1024 --initial-spp 64 --lm-broad-outer 0 \
    --out "$out/one2030/$t" > "$out/one2030/$t.log" 2>&1
done
