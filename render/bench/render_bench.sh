#!/usr/bin/env bash
# Benchmark (not a test): simulate + render + encode frames per second for a
# 60 s mission at 30 fps (1801 frames), at 640x480 and 1280x720.
# Usage: render/bench/render_bench.sh [path/to/raven] [extra raven render options...]
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
raven="${1:-$here/../../build/raven}"
shift || true
out="$(mktemp -d)"
trap 'rm -rf "$out"' EXIT
echo "load average before: $(cut -d' ' -f1-3 /proc/loadavg), $(nproc) cores"
for size in 640x480 1280x720; do
  for cam in birdseye perspective; do
    echo "== $size $cam"
    /usr/bin/time -f "cpu: user %U s, system %S s, wall %e s" \
      "$raven" render "$here/mission60.yaml" --out "$out/m.mp4" --size "$size" --camera "$cam" -q "$@" \
      2>&1 | grep -E "^(wall|cpu)"
  done
done
