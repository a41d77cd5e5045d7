#!/bin/bash
# LM from the seed's start on the suite's five truths, with a refinement.
# usage: suite_refine.sh BINARY OUT NAME "FLAGS" TRUTH...
B=$1; O=$2; name=$3; flags=$4; shift 4
G=$(cd "$(dirname "$0")/../2026-12-18-global-phase/truths" && pwd)
for t in "$@"; do
  $B --truth $G/$t.json --seed 2026 --eval-spp 16 --initial-spp 16 $flags --out $O/$t/$name > $O/$t.$name.log 2>&1
done
