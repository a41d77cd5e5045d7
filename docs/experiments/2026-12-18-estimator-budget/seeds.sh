#!/bin/bash
# LM (defaults) started at the truth, several seeds: the estimator's own spread.
# usage: seeds.sh BINARY OUT TRUTH SEED...
B=$1; O=$2; t=$3; shift 3
G=$(cd "$(dirname "$0")/../2026-12-18-global-phase/truths" && pwd)
for s in "$@"; do
  $B --truth $G/$t.json --init $G/$t.json --seed $s --eval-spp 1024 --out $O/$t/default_s$s > $O/$t.default_s$s.log 2>&1
done
