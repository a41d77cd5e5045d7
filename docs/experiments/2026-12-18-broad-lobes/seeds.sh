#!/bin/bash
# The seed experiment with and without broad lobes first: seeds.sh HAIRCERES_BINARY OUT
# (parameters only: the estimate is rendered with 16 paths).
set -u
bin=$1 out=$2
mkdir -p "$out"
for s in 2 3; do
  "$bin" --seed $s --eval-spp 16 --lm-broad-outer 15 --out "$out/broad$s" > "$out/broad$s.log" 2>&1
  "$bin" --seed $s --eval-spp 16 --out "$out/base$s" > "$out/base$s.log" 2>&1
done
"$bin" --seed 1 --eval-spp 16 --out "$out/base1" > "$out/base1.log" 2>&1
"$bin" --lm-broad-outer 15 --out "$out/broad1"   # seed 1, evaluated at 8192 paths
