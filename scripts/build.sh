#!/usr/bin/env bash
# Configures and builds cager into ./build (Release, Ninja). CAGER_WERROR=ON in
# the environment turns warnings in cager's own code into errors (CI sets it).
set -euo pipefail
cd "$(dirname "$0")/.."
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release -DCAGER_WERROR="${CAGER_WERROR:-OFF}" >/dev/null
cmake --build build
