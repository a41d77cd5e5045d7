#!/usr/bin/env bash
# The runs of docs/experiments/2026-12-17-memory.md, one after another, each
# sampled by sample_rss.sh into this folder (<name>.csv, <name>.log).
#
#   measure.sh BUILD_DIR SCRATCH_DIR [NAME...]   (default: default lm200 adam compare)
#
# BUILD_DIR holds src/hairceres and cache/ (with the default target cached).
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
build=$(cd "$1" && pwd); scratch=$2; shift 2
names=("$@"); [[ ${#names[@]} -gt 0 ]] || names=(default lm200 adam compare)
export HAIRCERES_CACHE_DIR=$build/cache
h=$build/src/hairceres
mkdir -p "$scratch"
for name in "${names[@]}"; do
  case $name in
    default) args=(-v --out "$scratch/default") ;;
    lm200)   args=(-v --lm-outer 200 --lm-settle-window 0 --eval-spp 16 --initial-spp 16 --out "$scratch/lm200") ;;
    adam)    args=(-v --solver adam --eval-spp 16 --initial-spp 16 --out "$scratch/adam") ;;
    compare) args=(-v compare --out "$scratch/compare") ;;
    *) echo "unknown run $name" >&2; exit 2 ;;
  esac
  echo "$name: hairceres ${args[*]}" >&2
  nice "$here/sample_rss.sh" "$here/$name.csv" --every 1 -- "$h" "${args[@]}" || echo "$name: exit $?" >&2
  # The log without progress bars.
  tr '\r' '\n' < "$here/$name.stderr" | grep -v '%$' | grep -v '% *$' > "$here/$name.log" || true
  rm -f "$here/$name.stderr"
done
