#!/bin/bash
# Section 3b's table: threshold.sh SUITE2030_JSON (from docs/experiments; the 2030 suite as run2030.sh wrote it).
B=2026-12-18-broad-lobes T=2026-12-18-two-widths
S27=2026-12-18-blocks/suite2027/suite.json S28=$B/s2028base/suite.json S29=$T/s2029/suite.json
/usr/bin/python3 2026-12-18-calibration/threshold.py 10 broad2027=$B/runs/s2027=$S27 broad2028=$B/runs/s2028=$S28 \
  broad2029=$T/runs/s2029broad=$S29 broad2030=suite="$1"
/usr/bin/python3 2026-12-18-calibration/threshold.py 10 one2027=2026-12-18-blocks/suite2027/base=$S27 \
  one2028=$B/s2028base=$S28 two2027=$T/runs/s2027=$S27 two2028=$T/runs/s2028=$S28 two2029=$T/s2029=$S29
