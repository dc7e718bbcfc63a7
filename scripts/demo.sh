#!/usr/bin/env bash
# Installs what is missing, builds and runs `cager demo` (no input files needed).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install_deps.sh
bash scripts/build.sh
./build/cager demo -o build/demo
