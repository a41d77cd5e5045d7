#!/usr/bin/env bash
# Regenerates the README's pictures in docs/figures/: runs the default
# estimate and a `hairceres compare` into a scratch folder under the build
# folder, copies the estimate's target, estimate and error map, and converts
# compare's probe_loss.svg to PNG (rsvg-convert from Debian's librsvg2-bin,
# else headless chromium; librsvg2-bin is installed when neither is there).
#
# Usage: docs/figures/make_figures.sh [--reuse | --from-compare DIR]
#   --reuse              run nothing: convert what an earlier run left in the scratch folder
#   --from-compare DIR   run nothing: take the pictures from a `hairceres compare --out DIR`
#                        of the default experiment (its LM run of the first seed is the
#                        default run; with --seeds 1,2,3 the plot shows every seed)
#
# About 35 minutes on 2 cores: the default run with its 8192-path renders
# (the target only once: it is cached), then compare's LM run, 600 s of Adam
# and the probe. Set HAIRCERES_BUILD_DIR for another build folder.
set -euo pipefail
cd "$(dirname "$0")/../.."
figures=docs/figures
build=${HAIRCERES_BUILD_DIR:-build}
scratch="$build/figures"
export HAIRCERES_CACHE_DIR="${HAIRCERES_CACHE_DIR:-$PWD/$build/cache}"
reuse=0
estimate_dir="$scratch/estimate"
compare_dir="$scratch/compare"
case "${1:-}" in
  "") ;;
  --reuse) reuse=1 ;;
  --from-compare)
    reuse=1
    compare_dir=${2:?"--from-compare needs the folder of a compare run"}
    estimate_dir="$compare_dir/lm"
    first_seed=$(find "$compare_dir" -maxdepth 1 -type d -name 'seed*' | sort -V | head -n 1)
    [ -z "$first_seed" ] || estimate_dir="$first_seed/lm"
    ;;
  *) echo "usage: docs/figures/make_figures.sh [--reuse | --from-compare DIR]" >&2; exit 2 ;;
esac

as_root() { if [ "$(id -u)" -eq 0 ]; then "$@"; else sudo "$@"; fi; }

if [ $reuse = 0 ]; then
  # The executable: built by scripts/quickstart.sh, else built here.
  find_binary() { find "$build/src" -maxdepth 2 -type f -name hairceres -perm -u+x 2>/dev/null | head -n 1; }
  hairceres=$(find_binary)
  if [ -z "$hairceres" ]; then
    cmake -S . -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Release
    cmake --build "$build" -j"$(nproc)" --target hairceres
    hairceres=$(find_binary)
  fi
  [ -n "$hairceres" ] || { echo "make_figures: no hairceres binary under $build/src; run scripts/quickstart.sh test first" >&2; exit 1; }
  mkdir -p "$scratch"
  # The default run, exactly as the README describes it (seed 1, 8192 paths).
  "$hairceres" --out "$scratch/estimate"
  # Adam against LM on the default experiment, every default.
  "$hairceres" compare --out "$scratch/compare"
fi

for name in target estimate error; do
  src="$estimate_dir/$name.png"
  [ -f "$src" ] || { echo "make_figures: $src is missing (run without --reuse)" >&2; exit 1; }
  cp "$src" "$figures/$name.png"
done

svg="$compare_dir/probe_loss.svg"
[ -f "$svg" ] || { echo "make_figures: $svg is missing (run without --reuse)" >&2; exit 1; }
png="$PWD/$figures/probe_loss.png"
if ! command -v rsvg-convert >/dev/null && ! command -v chromium >/dev/null; then
  echo "make_figures: installing librsvg2-bin"
  as_root apt-get update -qq
  as_root env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends librsvg2-bin
fi
if command -v rsvg-convert >/dev/null; then
  # At the plot's own size, on white.
  rsvg-convert --background-color=white -o "$png" "$svg"
else
  width=$(sed -n 's/.*<svg[^>]* width="\([0-9.]*\)".*/\1/p' "$svg" | head -n 1)
  height=$(sed -n 's/.*<svg[^>]* height="\([0-9.]*\)".*/\1/p' "$svg" | head -n 1)
  log="$scratch/chromium.log"
  chromium --headless --no-sandbox --disable-gpu --hide-scrollbars \
    --window-size="${width%.*},${height%.*}" --screenshot="$png" "file://$PWD/$svg" >"$log" 2>&1 ||
    { cat "$log" >&2; exit 1; }
fi

ls -l "$figures"/*.png
