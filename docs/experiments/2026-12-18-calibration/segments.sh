#!/bin/bash
# The probe along the segment from each truth to its broad-first end, for every suite truth whose
# broad-first end misses a determined parameter by more than 5% (table.py's bold cells), but for
# light2 and uniform2 of 2028 (measured before: 2026-12-18-two-widths/segment.sh). 4096 pixels x 2 x
# 512 paths, three points between the ends, two probe seeds.
# segments.sh HAIRCERES_BINARY OUT (from the repository root; targets from HAIRCERES_CACHE_DIR).
set -u
bin=$1 out=$2
E=docs/experiments
mkdir -p "$out"
run() {  # suite truth truth.json result.json
  for s in 1 2; do
    "$bin" probe --truth "$3" --params "$3" "$4" --segment 3 --probe-pixels 4096 --probe-spp 512 --probe-seed $s \
      -o "$out/$1-$2-$s.json" > "$out/$1-$2-$s.log" 2>&1
  done
}
run 2026 uniform2 $E/2026-12-18-global-phase/truths/uniform2.json $E/2026-12-18-broad-lobes/runs/s2026/uniform2/result.json
run 2026 light1 $E/2026-12-18-global-phase/truths/light1.json $E/2026-12-18-broad-lobes/runs/s2026/light1/result.json
for t in uniform1 uniform2; do
  run 2027 $t $E/2026-12-18-blocks/suite2027/base/$t/truth.json $E/2026-12-18-broad-lobes/runs/s2027/$t/result.json
done
for t in uniform1 uniform2 light1 light2; do
  run 2029 $t $E/2026-12-18-two-widths/s2029/$t/truth.json $E/2026-12-18-two-widths/runs/s2029broad/$t/result.json
done
