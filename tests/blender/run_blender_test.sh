#!/usr/bin/env bash
# Optional integration test: Blender, a real consumer of cager's output, reads
# the point caches (PC2, MDD) and glTF files that cager writes. Exits 77
# (reported by CTest as skipped) when Blender is not installed.
# Usage: run_blender_test.sh CAGER WORK_DIR
set -euo pipefail
cager=$1
work=$2
here=$(cd "$(dirname "$0")" && pwd)
blender=${BLENDER:-$(command -v blender || true)}
if [[ -z "$blender" ]]; then
  echo "blender not found: skipped (install the Debian package blender to run it)"
  exit 77
fi
rm -rf "$work"
mkdir -p "$work"
"$cager" demo -o "$work/demo" --quiet
in=$work/demo/input
"$cager" decode --mesh "$in/bar.obj" --cage "$in/cage.obj" --cages "$work/demo/encoded/cages.pc2" \
  -o "$work/decoded.mdd" --quiet
# glTF: the rebuilt mesh animation and the cage animation as morph targets.
"$cager" decode --mesh "$in/bar.obj" --cage "$in/cage.obj" --cages "$work/demo/encoded/cages.pc2" \
  -o "$work/decoded.glb" --quiet
"$cager" encode --mesh "$in/bar.obj" --frames "$in/bar.pc2" --cage "$in/cage.obj" -o "$work/encoded" \
  --gltf "$work/cages.glb" --quiet
"$blender" --background --factory-startup --python-exit-code 1 \
  --python "$here/check_in_blender.py" -- "$work"
# The before/after pictures of docs/figures: two panels rendered one by one
# and put side by side.
enc=$work/demo/encoded
"$cager" decode --mesh "$in/bar.obj" --cage "$in/cage.obj" --cages "$enc/cages.pc2" -o "$work/decoded.pc2" --quiet
"$blender" --background --factory-startup --python-exit-code 1 \
  --python "$here/../../blender/render_frames.py" -- "$work/panels.png" 2 \
  "first" "$in/bar.obj" "$work/decoded.pc2" "$in/cage.obj" "$enc/cages.pc2" \
  "second" "$in/bar.obj" "$work/decoded.pc2" "$in/cage.obj" "$enc/cages.pc2"
"$blender" --background --factory-startup --python-exit-code 1 \
  --python "$here/check_panels.py" -- "$work/panels.png" 2
