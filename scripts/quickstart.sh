#!/usr/bin/env bash
# One-step set-up for a fresh Debian 12 machine: installs the missing packages,
# builds hairceres (Release) and then either runs the default estimation
# (`run`) or the tests (`test`: the suite, then its unit tier and the CLI's
# quick error paths under ASan and UBSan, then a short run of each fuzz
# target; each stage prints its time). `test` also installs Chromium, in which
# the report tests load their pages. .ci/run calls `scripts/quickstart.sh test`.
set -euo pipefail
mode=${1:-run}
case "$mode" in run|test) ;; *) echo "usage: scripts/quickstart.sh run|test" >&2; exit 2;; esac
cd "$(dirname "$0")/.."

packages=(cmake ninja-build g++ pkg-config
  libceres-dev libembree-dev libeigen3-dev libopenimageio-dev libgoogle-glog-dev
  libgtest-dev libbenchmark-dev libtbb-dev nlohmann-json3-dev libcli11-dev gnuplot-nox
  clang libclang-rt-14-dev)
# The browser tests (CompareReport and SweepReport.ChromiumLoadsThePage) load
# the reports in headless Chromium: test mode only.
[ "$mode" = run ] || packages+=(chromium)
start=$SECONDS
stage() { echo "quickstart: $1 took $((SECONDS - start)) s"; start=$SECONDS; }
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  sudo=""; [ "$(id -u)" -eq 0 ] || sudo="sudo"
  $sudo apt-get update -qq
  # Only a Debian without a chromium package goes on without it (the browser
  # tests then skip and say why); any other failure to install stops here.
  if [[ " ${missing[*]} " == *" chromium "* ]] && ! apt-cache show chromium >/dev/null 2>&1; then
    echo "quickstart: this Debian has no chromium package: the browser tests will skip" >&2
    available=()
    for p in "${missing[@]}"; do [ "$p" = chromium ] || available+=("$p"); done
    missing=("${available[@]}")
  fi
  if [ ${#missing[@]} -gt 0 ]; then
    echo "quickstart: installing ${missing[*]}"
    DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}"
  fi
fi
stage install

build=${HAIRCERES_BUILD_DIR:-build}
cmake -S . -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Release
cmake --build "$build" -j"$(nproc)"
stage build
# Caches (medulla profiles, rendered targets) live under the build folder here.
export HAIRCERES_CACHE_DIR="${HAIRCERES_CACHE_DIR:-$PWD/$build/cache}"

if [ "$mode" = run ]; then
  # The default experiment: the built-in scene, its target rendered at the
  # seed truth (cached), LM from the seed's initial values; results in out/.
  "$build/src/hairceres" --solver lm --out out
else
  # Every tier (tests/CMakeLists.txt: unit, slow, e2e); ctest's label summary
  # gives each tier's time.
  ctest --test-dir "$build" --output-on-failure -j2
  stage ctest
  # The unit tier and the CLI's quick error paths under AddressSanitizer +
  # UndefinedBehaviorSanitizer, then each fuzz target for a bounded time from
  # its seed corpus (both in build-sanitize/, clang).
  HAIRCERES_BUILD_DIR="$build" scripts/sanitize.sh
  stage sanitize
  scripts/fuzz.sh "${HAIRCERES_FUZZ_SECONDS:-10}"
  stage fuzz
fi
