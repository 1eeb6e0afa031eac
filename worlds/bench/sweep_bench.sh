#!/usr/bin/env bash
# Sweep speed (a benchmark, not a test): missions per second and real-time
# factor of `raven sweep` on one thread and on all cores, for the workload of
# the thesis's sweep: worlds/circle_pillar.yaml, 75% loss, the four inner/outer pairs,
# 360 failure phases (1440 missions, each flown until 10 s after the failure).
#
#   worlds/bench/sweep_bench.sh [--quick] [RAVEN_BIN]
#
# --quick flies 36 phases (144 missions) instead of 360. The one-thread row
# always flies 36 phases (its rate does not depend on the grid's size).
# Figures depend on the machine and its load: compare ratios on one machine.
set -euo pipefail
QUICK=0
if [ "${1:-}" = "--quick" ]; then QUICK=1; shift; fi
BIN=${1:-./build/raven}
WORLD=${WORLD:-worlds/circle_pillar.yaml}
OUT=$(mktemp -d /tmp/raven_sweep_bench.XXXXXX)
trap 'rm -rf "$OUT"' EXIT
N=360
[ $QUICK = 1 ] && N=36
CORES=$(nproc)
row() {  # label jobs count
  "$BIN" sweep "$WORLD" --theta-fail -3.14159:3.14159:"$3" --severity 0.75 --combos all \
    --jobs "$2" --out "$OUT/$1" -q --no-plot > /dev/null || true
  python3 - "$OUT/$1/summary.json" "$1" "$2" <<'PY'
import json, sys
s = json.load(open(sys.argv[1]))
print(f"| {sys.argv[2]:<10} | {sys.argv[3]:>7} | {s['ran_now']:>8} | {s['wall_s']:>8.1f} | {s['missions_per_s']:>10.2f} | {s['realtime_factor']:>8.0f} |")
PY
}
echo "raven sweep benchmark: $WORLD, 75% loss, 4 loop pairs; $(nproc) cores; load average $(cut -d' ' -f1-3 /proc/loadavg)"
echo "| run        | threads | missions |   wall s | missions/s | RT factor |"
echo "|------------|---------|----------|----------|------------|-----------|"
row one-thread 1 36
row all-cores "$CORES" "$N"
