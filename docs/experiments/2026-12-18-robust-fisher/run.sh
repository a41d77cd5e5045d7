#!/bin/sh
# The Fisher bounds of this notebook at the suite's truths (default scene).
# usage: run.sh HAIRCERES OUT_DIR   (HAIRCERES: the binary of 6dbb43d or later)
set -e
bin=$1 out=$2
truths=$(dirname "$0")/../2026-12-18-global-phase/truths
mkdir -p "$out"
for job in "seed 1" "seed 2" "uniform1 1" "uniform2 1" "light1 1" "light2 1" "uniform1 2"; do
  set -- $job
  "$bin" fisher --params "$truths/$1.json" --spp 1024 --seed "$2" -o "$out/new_$1_1024_$2_0.json" > "$out/new_$1_1024_$2_0.log" 2>&1
done
