#!/usr/bin/env bash
# Builds the libFuzzer targets of the file parsers (tests/fuzz; clang with
# -fsanitize=fuzzer,address,undefined) in the Sanitize build folder and runs
# each for a bounded time, starting from the seed corpus of tests/fuzz/corpus
# (copied into the build folder: new inputs never go into the source tree).
# Usage: scripts/fuzz.sh [SECONDS per target, default 60] [hair tfx scene params]
# Prints one line per target: executions, seconds, corpus size, crashes.
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=${1:-60}
shift || true
targets=("$@")
[ ${#targets[@]} -gt 0 ] || targets=(hair tfx scene params)
build=${HAIRCERES_SANITIZE_BUILD_DIR:-build-sanitize}

cmake -S . -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Sanitize -DCMAKE_CXX_COMPILER=clang++ -DHAIRCERES_FUZZ=ON >/dev/null
cmake --build "$build" -j"$(nproc)" --target "${targets[@]/#/fuzz_}"

export ASAN_OPTIONS="${ASAN_OPTIONS:-detect_leaks=1}"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}"
status=0
for t in "${targets[@]}"; do
  work="$build/fuzz/$t"
  mkdir -p "$work/corpus" "$work/artifacts"
  cp -n tests/fuzz/corpus/"$t"/* "$work/corpus/"
  dict=()
  [ -f "tests/fuzz/$t.dict" ] && dict=(-dict="tests/fuzz/$t.dict")
  if "$build/tests/fuzz/fuzz_$t" -max_total_time="$seconds" -print_final_stats=1 -rss_limit_mb=2048 \
      -artifact_prefix="$work/artifacts/" "${dict[@]}" "$work/corpus" >"$work/log" 2>&1; then
    crashes=0
  else
    crashes=$(find "$work/artifacts" -type f | wc -l)
    [ "$crashes" -gt 0 ] || crashes=1
    status=1
  fi
  runs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$work/log" | tail -1)
  time=$(sed -n 's/.*Done [0-9]* runs in \([0-9]*\) second.*/\1/p' "$work/log" | tail -1)
  echo "fuzz_$t: ${runs:-?} executions in ${time:-?} s, corpus $(ls "$work/corpus" | wc -l) inputs, crashes $crashes"
  if [ "$crashes" != 0 ]; then
    tail -n 40 "$work/log"
    echo "fuzz_$t: reproducers in $work/artifacts/ (run: $build/tests/fuzz/fuzz_$t FILE)"
  fi
done
exit $status
