#!/usr/bin/env bash
# Builds cager and its tests with AddressSanitizer + UndefinedBehaviorSanitizer
# (clang, -O1 -g, every report fatal) in ./build-asan and runs the test suite
# there. Usage: scripts/sanitize.sh [ctest arguments, e.g. -L unit]
# The same tree has the libFuzzer binaries (CAGER_LIBFUZZER), so that CI's
# short fuzz (tests/fuzz/run_fuzz.sh -b build-asan) builds nothing more.
# Needs clang, libclang-rt-14-dev and libomp-14-dev (scripts/install_deps.sh --sanitizers).
# The tests on ../shared/data are left to the Release suite (scripts/test.sh):
# under the sanitizers their encodes took 25 of the 30 minutes, and they run
# the code the unit and CLI tests run on smaller inputs. CAGER_SANITIZE_REAL_DATA=ON
# runs them here too.
set -euo pipefail
cd "$(dirname "$0")/.."
launcher=()
command -v ccache >/dev/null && launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
CXX=clang++ cmake -S . -B build-asan -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g" "${launcher[@]}" \
  -DCAGER_SANITIZE=ON -DCAGER_LIBFUZZER=ON -DCAGER_WERROR="${CAGER_WERROR:-OFF}" -DCAGER_BUILD_BENCH=OFF \
  -DCAGER_BUILD_PYTHON=OFF -DCAGER_TEST_REAL_DATA="${CAGER_SANITIZE_REAL_DATA:-OFF}" >/dev/null
cmake --build build-asan
# Third-party code only: see tests/sanitizer/README.md for each suppression.
export ASAN_OPTIONS="detect_leaks=1:abort_on_error=1:${ASAN_OPTIONS:-}"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1:${UBSAN_OPTIONS:-}"
if [ -f tests/sanitizer/lsan.supp ]; then
  export LSAN_OPTIONS="suppressions=$PWD/tests/sanitizer/lsan.supp:${LSAN_OPTIONS:-}"
fi
real_data=()
[ "${CAGER_SANITIZE_REAL_DATA:-OFF}" = ON ] || real_data=(-LE data)
ctest --test-dir build-asan --output-on-failure -j "$(nproc)" "${real_data[@]}" "$@"
