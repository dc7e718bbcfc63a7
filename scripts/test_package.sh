#!/usr/bin/env bash
# The CMake package as a user of an installed cager sees it:
#   1. configures and builds the library alone (CAGER_BUILD_CLI, _TESTS,
#      _BENCH and _CAGEGEN off) in build-package/, and checks that configure
#      never looked for the dependencies of what is off (CLI11, fmt,
#      GoogleTest, benchmark, CGAL; nlohmann_json, header-only, is a build
#      dependency of the library itself and never of its users);
#   2. installs it (`cmake --install`) into a temporary prefix and checks
#      what is there;
#   3. configures, builds and runs tests/package/consumer against that
#      prefix: find_package(cager), a small encode with its checks, and the
#      static library linked into a shared object.
# Usage:
#   scripts/test_package.sh                        all three steps (CI)
#   scripts/test_package.sh --installed-from DIR   steps 2 and 3 from an existing
#       build tree DIR (the CTest test `package`; with the cage builder built
#       there, the consumer also finds the cagegen component)
# Environment: CXX (the compiler, for both builds), CAGER_WERROR,
# CAGER_PACKAGE_BUILD (the build folder of step 1; default build-package).
set -euo pipefail
cd "$(dirname "$0")/.."
root=$PWD
from=""
if [[ "${1:-}" == --installed-from ]]; then
  from=$(cd "$2" && pwd)
elif [[ $# -gt 0 ]]; then
  echo "usage: $0 [--installed-from BUILD_DIR]" >&2
  exit 2
fi
launcher=()
command -v ccache >/dev/null && launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
compiler=()
[[ -n "${CXX:-}" ]] && compiler=(-DCMAKE_CXX_COMPILER="$CXX")
fail() { echo "test_package: $*" >&2; exit 1; }

if [[ -z "$from" ]]; then
  from=$root/${CAGER_PACKAGE_BUILD:-build-package}
  echo "== library-only build in $from"
  cmake -S . -B "$from" -G Ninja -DCMAKE_BUILD_TYPE=Release "${launcher[@]}" "${compiler[@]}" \
    -DCAGER_WERROR="${CAGER_WERROR:-OFF}" -DCAGER_BUILD_CLI=OFF -DCAGER_BUILD_TESTS=OFF \
    -DCAGER_BUILD_BENCH=OFF -DCAGER_BUILD_CAGEGEN=OFF -DCAGER_BUILD_PYTHON=OFF >/dev/null
  # find_package leaves <Package>_DIR in the cache, found or not.
  for pkg in CLI11 fmt GTest benchmark CGAL; do
    if grep -q "^${pkg}_DIR:" "$from/CMakeCache.txt"; then
      fail "a library-only configure looked for $pkg"
    fi
  done
  cmake --build "$from"
fi

work=$(mktemp -d "${TMPDIR:-/tmp}/cager-package.XXXXXX")
trap 'rm -rf "$work"' EXIT
prefix=$work/prefix
echo "== install into $prefix"
cmake --install "$from" --prefix "$prefix" --component library >/dev/null
cagegen=OFF
if grep -q "^CAGER_BUILD_CAGEGEN:BOOL=ON" "$from/CMakeCache.txt"; then
  cmake --install "$from" --prefix "$prefix" --component cagegen >/dev/null
  cagegen=ON
fi
for f in include/cager/pipeline.hpp include/cager/codec/cager_file.hpp; do
  [[ -f "$prefix/$f" ]] || fail "$f is not installed"
done
[[ -n "$(find "$prefix" -name libcager.a)" ]] || fail "libcager.a is not installed"
[[ -n "$(find "$prefix" -name cagerConfig.cmake)" ]] || fail "cagerConfig.cmake is not installed"
[[ -n "$(find "$prefix" -name FindCHOLMOD.cmake)" ]] || fail "FindCHOLMOD.cmake is not installed"
if [[ $cagegen == OFF && -e "$prefix/include/cager/cagegen" ]]; then
  fail "the cage builder's header is installed without the cage builder"
fi
# Nothing of the build or source tree may leak into the installed package.
if grep -rq -e "$root" -e "$from" "$prefix"; then
  fail "the installed files name the build or source tree: $(grep -rl -e "$root" -e "$from" "$prefix")"
fi

echo "== consumer against $prefix"
cmake -S tests/package/consumer -B "$work/consumer" -G Ninja -DCMAKE_BUILD_TYPE=Debug \
  "${launcher[@]}" "${compiler[@]}" -DCMAKE_PREFIX_PATH="$prefix" -DCONSUMER_CAGEGEN=$cagegen >/dev/null
cmake --build "$work/consumer"
mkdir -p "$work/scratch"
"$work/consumer/consumer" "$work/scratch"
echo "== package: ok"
