#!/usr/bin/env bash
# Installs what is missing, builds, runs the demo and the whole test suite.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install_deps.sh
bash scripts/build.sh
./build/cager demo -o build/demo --quiet
ctest --test-dir build --output-on-failure -j "$(nproc)"
