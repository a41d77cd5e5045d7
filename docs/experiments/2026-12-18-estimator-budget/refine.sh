#!/bin/bash
# One LM outer iteration on a subset the size of the image, started at the truth:
# the spread of a single full-image Gauss-Newton solve.
# usage: refine.sh BINARY OUT TRUTH NAME "FLAGS" SEED...
B=$1; O=$2; t=$3; name=$4; flags=$5; shift 5
G=$(cd "$(dirname "$0")/../2026-12-18-global-phase/truths" && pwd)
for s in "$@"; do
  $B --truth $G/$t.json --init $G/$t.json --seed $s --eval-spp 16 --initial-spp 16 $flags --out $O/$t/${name}_s$s > $O/$t.${name}_s$s.log 2>&1
done
