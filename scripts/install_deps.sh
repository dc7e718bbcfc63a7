#!/usr/bin/env bash
# Installs the Debian packages cager builds against. Idempotent: does nothing
# when everything is already there. Needs root (or sudo).
# Also the npm packages of `cager report`'s page (three.js, bundled into the
# page at build time) and its browser test (puppeteer-core), into web/node_modules.
#   --sanitizers  also clang with its sanitizer and libFuzzer runtimes and its
#                 OpenMP, for scripts/sanitize.sh and tests/fuzz/run_fuzz.sh (CI)
#   --blender     also Blender and NumPy for its Python, for the add-on in
#                 blender/ and ctest -L blender (large; skipped without them)
set -euo pipefail
PKGS=(cmake ninja-build g++ pkg-config
      libeigen3-dev libcli11-dev nlohmann-json3-dev libfmt-dev
      libgtest-dev libbenchmark-dev
      libtinyobjloader-dev libtinygltf-dev libmeshoptimizer-dev libzstd-dev
      libsuitesparse-dev libcgal-dev libgmp-dev libmpfr-dev libtbb-dev libopenvdb-dev)
# The Python module (python/) and its tests, for the system python3.
PKGS+=(python3-dev python3-pybind11 python3-numpy python3-pytest)
PKGS+=(librsvg2-bin)  # optional: rsvg-convert turns cager compare's SVG plots into PNG
# cager report: node and npm install three.js for the build; Chromium runs the
# browser test (ctest -L browser). A node that came with its own npm is kept.
command -v node >/dev/null || PKGS+=(nodejs)
command -v npm >/dev/null || PKGS+=(npm)
PKGS+=(chromium)
PKGS+=(jq)  # optional: scripts/quality_table.sh reads the encode reports
for flag in "$@"; do
  case "$flag" in
    --sanitizers) PKGS+=(clang libclang-rt-14-dev libomp-14-dev) ;;
    --blender) PKGS+=(blender python3-numpy) ;;
    *) echo "unknown option $flag" >&2; exit 2 ;;
  esac
done
missing=()
for p in "${PKGS[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]})); then
  echo "installing: ${missing[*]}"
  SUDO=""; [ "$(id -u)" -eq 0 ] || SUDO=sudo
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi

# web/node_modules from web/package-lock.json, unless it was installed from
# this very lock file (a stamp of its hash).
web="$(cd "$(dirname "$0")/../web" && pwd)"
lock_hash=$(sha256sum "$web/package-lock.json" | cut -d' ' -f1)
if [ "$(cat "$web/node_modules/.cager-lock-sha256" 2>/dev/null)" != "$lock_hash" ]; then
  echo "installing the npm packages of web/ (three, puppeteer-core)"
  npm ci --prefix "$web" --no-audit --no-fund --loglevel=error
  echo "$lock_hash" > "$web/node_modules/.cager-lock-sha256"
fi
