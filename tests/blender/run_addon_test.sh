#!/usr/bin/env bash
# Optional integration test of the Blender add-on (blender/cager_addon): it
# installs from its zip in headless Blender, encodes an animated object,
# decodes an edited cage animation and compares with the CLI; see
# check_addon.py. Exits 77 (reported by CTest as skipped) when Blender is not
# installed.
# Usage: run_addon_test.sh CAGER ADDON_ZIP WORK_DIR
set -euo pipefail
cager=$1
zip=$2
work=$3
here=$(cd "$(dirname "$0")" && pwd)
blender=${BLENDER:-$(command -v blender || true)}
if [[ -z "$blender" ]]; then
  echo "blender not found: skipped (install the Debian package blender to run it)"
  exit 77
fi
if [[ ! -f "$zip" ]]; then
  echo "$zip is missing: build the target cager_blender_addon"
  exit 1
fi
rm -rf "$work"
mkdir -p "$work"
"$cager" demo -o "$work/demo" --quiet
"$cager" coords --mesh "$work/demo/input/bar.obj" --cage "$work/demo/input/cage.obj" -o "$work/W.npy" --quiet
# A fresh user folder: the add-on installs there, not into the user's own Blender.
export BLENDER_USER_CONFIG=$work/user/config BLENDER_USER_SCRIPTS=$work/user/scripts
"$blender" --background --factory-startup --python-exit-code 1 \
  --python "$here/check_addon.py" -- "$zip" "$cager" "$work"
