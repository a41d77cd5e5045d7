#!/bin/bash
# Section 2's table: coverage.sh [--resolved] (from docs/experiments).
B=2026-12-18-broad-lobes T=2026-12-18-two-widths G=2026-12-18-global-phase/suite.json
S27=2026-12-18-blocks/suite2027/suite.json S28=$B/s2028base/suite.json S29=$T/s2029/suite.json
/usr/bin/python3 2026-12-18-calibration/coverage.py "$@" \
  one2027=2026-12-18-blocks/suite2027/base=$S27 one2028=$B/s2028base=$S28 \
  broad2026=$B/runs/s2026=$G broad2027=$B/runs/s2027=$S27 broad2028=$B/runs/s2028=$S28 \
  broad2029=$T/runs/s2029broad=$S29 \
  two2026=$T/runs/s2026=$G two2027=$T/runs/s2027=$S27 two2028=$T/runs/s2028=$S28 two2029=$T/s2029=$S29
