#!/usr/bin/env bash
# Time from Ctrl-C (SIGINT) or SIGTERM to the exit, per phase of the long
# commands, on the default experiment (data/scenes/default.json). Each phase
# runs once per moment: its command starts in a scratch folder and, once the
# line that marks the phase is on its stderr and the moment's delay has
# passed, gets the signal (SIGINT and SIGTERM in turn). Prints one line per
# moment (phase, delay, signal, exit status, seconds from the signal to the
# exit) and the worst per phase. Needs the Release build and its caches (the
# default target at 8192 paths and the medulla profiles, else they are made
# first); about 10 minutes on 2 cores.
# Usage: scripts/interrupt_latency.sh [PHASE ...]   (default: every phase)
set -uo pipefail
cd "$(dirname "$0")/.."
cli=${HAIRCERES_CLI:-build/src/hairceres}
export HAIRCERES_CACHE_DIR=${HAIRCERES_CACHE_DIR:-$PWD/build/cache}
scratch=$(mktemp -d "${TMPDIR:-/tmp}/hairceres_latency.XXXXXX")
trap 'rm -rf "$scratch"' EXIT
params=$scratch/params.json
echo '{"alpha": 2.5, "beta_m": 7, "beta_n": 12, "eta": 1.55, "l": 1, "kappa": 0.4, "sigma_c_a": 1,
  "sigma_m_s": 4, "sigma_m_a": 0.5, "g": 0.3}' >"$params"
default_scene=data/scenes/default.json

# name | marker on stderr | delays (s) | environment | arguments ($out: the run's folder)
phases=(
  "medulla-profiles|Building medulla profiles|0 1 3|HAIRCERES_CACHE_DIR=$scratch/empty|-v --out \$out/est"
  "target-render|target front (100000 spp):   0%|0 1 3||--out \$out/est --target-spp 100000"
  "lm-iterations|lm iteration    1|0 0.5 1.2||--out \$out/est"
  "lm-solve|; solving|0 0.3 0.8||-v --out \$out/est"
  "lm-huge-subset|covered pixels in|0.5 2 5||--out \$out/est --lm-pixels 4194304"
  "initial-render|initial front (1024 spp):   0%|0 1 3||--out \$out/est --lm-outer 1"
  "estimate-render|estimate front (8192 spp):   0%|0 1 3||--out \$out/est --lm-outer 1 --initial-spp 16"
  "uncertainty-trace|uncertainty: tracing|0 0.5 1.5||-v --out \$out/est --lm-outer 1 --eval-spp 16"
  "uncertainty-covariance|uncertainty: covariance|0 0.3 0.8||-v --out \$out/est --lm-outer 1 --eval-spp 16"
  "adam|adam iteration    0|0 0.5 1.5||--solver adam --out \$out/est"
  "probe|probe: 1 point(s)|0 0.5 1.5||probe --params $params --probe-pixels 4 --probe-spp 131072 -o \$out/probe.json"
  "compare-probe|compare: probing|0 0.5 1.5||compare --out \$out/cmp --lm-outer 2 --time-budget 3 --eval-spp 16 --probe-pixels 4 --probe-spp 131072"
  "sweep-probe|sweep: probing|0 0.5 1.5||sweep --out \$out/sweep --solvers lm --lm-pixels 16 --lm-spp 16 --lm-deriv-spp 16 --lm-outer 2 --eval-spp 16 --probe-pixels 4 --probe-spp 131072"
  "render|render front:   0%|0 1 3||render --scene $default_scene --params $params --spp 65536 -o \$out/image.exr"
)

only=" $* "
now() { date +%s.%N; }
printf '%-22s %6s %-8s %6s %8s\n' phase delay signal status seconds
for entry in "${phases[@]}"; do
  IFS='|' read -r name marker delays env args <<<"$entry"
  if [ "$only" != "  " ] && [[ "$only" != *" $name "* ]]; then continue; fi
  worst=0
  n=0
  for delay in $delays; do
    out=$scratch/$name-$n
    mkdir -p "$out"
    rm -rf "$scratch/empty"
    signal=$([ $((n % 2)) -eq 0 ] && echo INT || echo TERM)
    eval "words=($args)"
    env $env "$cli" "${words[@]}" >"$out.stdout" 2>"$out.stderr" &
    pid=$!
    until grep -qF -- "$marker" "$out.stderr" 2>/dev/null || ! kill -0 "$pid" 2>/dev/null; do sleep 0.01; done
    sleep "$delay"
    start=$(now)
    kill -"$signal" "$pid" 2>/dev/null
    wait "$pid"
    status=$?
    seconds=$(echo "$(now) - $start" | bc)
    printf '%-22s %6s %-8s %6s %8.3f\n' "$name" "$delay" "SIG$signal" "$status" "$seconds"
    worst=$(echo "if ($seconds > $worst) $seconds else $worst" | bc)
    n=$((n + 1))
  done
  printf '%-22s worst %.3f s\n' "$name" "$worst"
done
