#!/usr/bin/env bash
# Samples a command's resident memory while it runs.
#
#   sample_rss.sh OUT.csv [--every SECONDS] -- COMMAND [ARGS...]
#
# Starts COMMAND (its stderr also copied to OUT.csv's name with .stderr), and
# every SECONDS (0.5) appends to OUT.csv one row:
#   seconds,rss_kb,hwm_kb,iteration
# read from /proc/<pid>/status (VmRSS, VmHWM); `iteration` is the last
# "lm iteration N" or "adam iteration N" that the command printed (-1 before
# the first). Prints the peak (VmHWM) and the exit status at the end.
set -euo pipefail
out=$1; shift
every=0.5
if [[ ${1:-} == --every ]]; then every=$2; shift 2; fi
[[ ${1:-} == -- ]] && shift
err="${out%.csv}.stderr"
echo "seconds,rss_kb,hwm_kb,iteration" > "$out"
"$@" 2> "$err" &
pid=$!
start=$(date +%s.%N)
hwm=0
while kill -0 "$pid" 2>/dev/null; do
  status=$(cat "/proc/$pid/status" 2>/dev/null || true)
  rss=$(awk '/^VmRSS:/ {print $2}' <<<"$status")
  h=$(awk '/^VmHWM:/ {print $2}' <<<"$status")
  [[ -z $rss ]] && break
  hwm=$h
  it=$( (grep -aoE '(lm|adam) iteration +[0-9]+' "$err" || true) | tail -n 1 | awk '{print $3}')
  now=$(date +%s.%N)
  printf '%.2f,%s,%s,%s\n' "$(echo "$now - $start" | bc)" "$rss" "$h" "${it:--1}" >> "$out"
  sleep "$every"
done
set +e
wait "$pid"
rc=$?
echo "peak VmHWM ${hwm} kB (last sample); exit status $rc" >&2
exit $rc
