#!/usr/bin/env bash
# The streaming benchmark of docs/benchmarks.md ("Streaming a long capture"):
# a capture of POINTS points and FRAMES frames made from horse-gallop
# (subdivided, frames looped and blended: 12 GB of float32 for the defaults),
# read once through cager's frame reader, then encoded chunk by chunk, side by
# side, with the wall time and peak memory of each; then deleted.
#   bash bench/long_sequence.sh [BUILD_DIR] [POINTS] [FRAMES] [WORK_DIR]
set -euo pipefail
build=${1:-build}
points=${2:-100000}
frames=${3:-10000}
work=${4:-$(mktemp -d)}
data="$(cd "$(dirname "$0")/.." && pwd)/../shared/data/horse-gallop"
[ -f "$data/animation.pc2" ] || { echo "long_sequence: $data is absent, nothing to do"; exit 0; }
trap 'rm -rf "$work/long"' EXIT
timed() { /usr/bin/time -f "  %e s wall, %M KB peak" "$@"; }
echo "generate: $points points, $frames frames"
timed "$build/bench/make_long_sequence" --mesh "$data/reference.obj" --frames "$data/animation.pc2" \
  --points "$points" --count "$frames" -o "$work/long"
ls -l "$work/long/animation.pc2"
for pass in 1 2; do
  echo "read (pass $pass): every frame through the frame reader, 64 at a time"
  timed "$build/bench/make_long_sequence" --read "$work/long/animation.pc2" --chunk 64
  echo "encode --measures none (pass $pass)"
  timed "$build/cager" encode --mesh "$work/long/reference.obj" --frames "$work/long/animation.pc2" \
    --cage "$work/long/cage.obj" -o "$work/long/enc" --measures none --chunk-frames 64 --quiet
  python3 -c "import json,sys; t=json.load(open(sys.argv[1]))['timings_ms']; print('  stages ms:', {k: round(v) for k, v in t.items()})" "$work/long/enc/report.json"
done
echo "encode --measures errors"
timed "$build/cager" encode --mesh "$work/long/reference.obj" --frames "$work/long/animation.pc2" \
  --cage "$work/long/cage.obj" -o "$work/long/enc" --measures errors --chunk-frames 64 --quiet
python3 -c "import json,sys; j=json.load(open(sys.argv[1])); t=j['timings_ms']; print('  L2 mean', j['l2_mean'], 'Linf max', j['linf_max']); print('  stages ms:', {k: round(v) for k, v in t.items()})" "$work/long/enc/report.json"
