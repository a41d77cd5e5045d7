#!/usr/bin/env bash
# The test suite under AddressSanitizer + UndefinedBehaviorSanitizer: the
# Sanitize build type (-O1, line tables, any report fatal), built with clang in its own
# folder (default build-sanitize; the fuzz targets of scripts/fuzz.sh share
# it). Usage: scripts/sanitize.sh [--full | --labels REGEX] [extra gtest arguments]
#
# It selects the gtest tests by their ctest labels (tests/CMakeLists.txt):
# by default (CI) those labelled `sanitize`, the unit tier and the CLI's quick
# error paths; --labels REGEX those with a label that matches (ctest -L REGEX,
# e.g. 'unit|slow'); --full every test. Without --full the slow tier and the
# e2e tests that run an estimate or a report are left out: under ASan each
# costs 1-3 minutes of a 2-core machine and repeats code paths that the
# shorter tests already take (a sanitizer finds a memory error on the first
# pass through a path, not on the thousandth sample). The browser tests
# (*.ChromiumLoadsThePage) never run here: they check the page, which the
# Release run has loaded already, not the code.
set -euo pipefail
cd "$(dirname "$0")/.."
labels='^sanitize$'
if [ "${1:-}" = --full ]; then
  labels=''
  shift
elif [ "${1:-}" = --labels ]; then
  labels=${2:?"--labels needs a regular expression"}
  shift 2
fi
build=${HAIRCERES_SANITIZE_BUILD_DIR:-build-sanitize}
release_build=${HAIRCERES_BUILD_DIR:-build}

cmake -S . -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Sanitize -DCMAKE_CXX_COMPILER=clang++ -DHAIRCERES_FUZZ=ON >/dev/null
cmake --build "$build" -j"$(nproc)" --target hairceres_tests hairceres

# The gtest filter of the selected tests: the --gtest_filter of each ctest test
# with a matching label (one test, or one group run in one process).
skip='*.ChromiumLoadsThePage'
if [ -z "$labels" ]; then
  filter="*-$skip"
else
  selected=$(ctest --test-dir "$build" -N -V -L "$labels" | sed -n 's/.*Test command: .*"--gtest_filter=\([^"]*\)".*/\1/p' |
             paste -sd: -)
  if [ -z "$selected" ]; then
    echo "sanitize: no gtest test has a label matching '$labels'" >&2
    exit 2
  fi
  filter="$selected-$skip"
fi

# The medulla profiles take ~40 s to simulate in Release and minutes under
# ASan: reuse the Release build's cache when there is one (the simulator's own
# tests still run here, on their small tables).
mkdir -p "$build/cache"
cp -n "$release_build"/cache/medulla_profiles_*.bin "$build/cache/" 2>/dev/null || true

export ASAN_OPTIONS="${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=0:strict_string_checks=1}"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}"
export HAIRCERES_CACHE_DIR="$(cd "$build" && pwd)/cache"
# One gtest process per core, each running half of the tests (gtest
# sharding), rather than ctest's process per test: an ASan process of the
# test binary takes 0.4 s to start (it loads 270 shared libraries), which for
# ~290 tests is more than a minute of the two cores. The benchmarks are not
# built here (timing under ASan means nothing).
shards=2
pids=()
for ((i = 0; i < shards; ++i)); do
  GTEST_TOTAL_SHARDS=$shards GTEST_SHARD_INDEX=$i "$build/tests/hairceres_tests" --gtest_brief=1 \
    --gtest_filter="$filter" "$@" >"$build/sanitize_shard$i.log" 2>&1 &
  pids+=($!)
done
status=0
for ((i = 0; i < shards; ++i)); do
  if ! wait "${pids[$i]}"; then
    status=1
    echo "sanitize: shard $i failed:"
    cat "$build/sanitize_shard$i.log"
  fi
  grep -h "tests ran\|PASSED\|SKIPPED\|FAILED" "$build/sanitize_shard$i.log" | sed "s/^/shard $i: /" || true
done
exit $status
