#!/usr/bin/env bash
# Installs the Debian packages cager builds against. Idempotent: does nothing
# when everything is already there. Needs root (or sudo).
#   --sanitizers  also clang with its sanitizer and libFuzzer runtimes and its
#                 OpenMP, for scripts/sanitize.sh and tests/fuzz/run_fuzz.sh (CI)
set -euo pipefail
PKGS=(cmake ninja-build g++ pkg-config
      libeigen3-dev libcli11-dev nlohmann-json3-dev libfmt-dev
      libgtest-dev libbenchmark-dev
      libtinyobjloader-dev libtinygltf-dev libmeshoptimizer-dev libzstd-dev
      libsuitesparse-dev libcgal-dev libgmp-dev libmpfr-dev libtbb-dev libopenvdb-dev)
PKGS+=(librsvg2-bin)  # optional: rsvg-convert turns cager compare's SVG plots into PNG
PKGS+=(jq)  # optional: scripts/quality_table.sh reads the encode reports
if [ "${1:-}" = --sanitizers ]; then
  PKGS+=(clang libclang-rt-14-dev libomp-14-dev)
fi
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
