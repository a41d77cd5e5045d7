#!/usr/bin/env bash
# The test suite under AddressSanitizer + UndefinedBehaviorSanitizer: the
# Sanitize build type (-O1, line tables, any report fatal), built with clang in its own
# folder (default build-sanitize; the fuzz targets of scripts/fuzz.sh share
# it). Usage: scripts/sanitize.sh [--full] [extra gtest arguments]
#
# Without --full (CI), the longest Monte Carlo and table-sweep tests are left
# out: under ASan each costs 40-120 s of a 2-core machine and repeats code
# paths that shorter tests of the same suite already take (the medulla
# simulation and table build: CMzIntegratesToOne..., BuildDoesNotDependOn...,
# MedullaCache.*; fibre intersection: the other FiberScene tests; the
# estimators end to end and Ctrl-C: Interrupt.*, FurProblem.*,
# RenderViewImage.*, BadInput.*; the compare and sweep reports, whose runs take
# 30 to over 120 s each under ASan: their page checks run in HtmlChecker.*).
# A sanitizer finds a memory error on the first pass through a path, not on
# the thousandth sample.
set -euo pipefail
cd "$(dirname "$0")/.."
# gtest filter syntax: the long tests, left out without --full.
long_tests='FiberScene.ThinBentFiberHasExactSilhouette:MedullaProfiles.CNAndLbarMatchFreshAnalogSimulation:MedullaProfiles.CMzMatchesFreshAnalogSimulation:MedullaProfiles.AreNonNegativeAtNodes:MedullaProfiles.JetDerivativesMatchCentralDifferences:MedullaProfiles.SymmetryInPsiAndZe:MedullaProfiles.ProfilesIntegrateToTheirScatteredFraction:MedullaProfiles.CMzFollowsTheForwardPeakAtHighAnisotropy:MedullaSampling.SamplePhiFollowsPdfPhi:EstimateStart.*:EstimateTest.*:Interrupt.RenderKeepsFinishedViewsAndLeavesNoPartialFile:CompareReport.*:SweepReport.*:ReportInterrupt.*'
filter="-$long_tests"
if [ "${1:-}" = --full ]; then
  filter='*'
  shift
fi
build=${HAIRCERES_SANITIZE_BUILD_DIR:-build-sanitize}
release_build=${HAIRCERES_BUILD_DIR:-build}

cmake -S . -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Sanitize -DCMAKE_CXX_COMPILER=clang++ -DHAIRCERES_FUZZ=ON >/dev/null
cmake --build "$build" -j"$(nproc)" --target hairceres_tests hairceres

# The medulla profiles take ~40 s to simulate in Release and minutes under
# ASan: reuse the Release build's cache when there is one (the simulator's own
# tests still run here, on their small tables).
mkdir -p "$build/cache"
cp -n "$release_build"/cache/medulla_profiles_*.bin "$build/cache/" 2>/dev/null || true

export ASAN_OPTIONS="${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=0:strict_string_checks=1}"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}"
export HAIRCERES_CACHE_DIR="$(cd "$build" && pwd)/cache"
# One gtest process per core, each running half of the tests (gtest
# sharding), rather than ctest's process per test: under ASan a process
# start costs 1-2 s, which for ~280 tests is more than the tests themselves.
# The benchmarks are not built here (timing under ASan means nothing).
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
  grep -h "tests ran\|PASSED\|SKIPPED\|FAILED" "$build/sanitize_shard$i.log" | sed "s/^/shard $i: /"
done
exit $status
