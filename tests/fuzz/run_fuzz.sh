#!/usr/bin/env bash
# Fuzzes cager's parsers with libFuzzer under AddressSanitizer and
# UndefinedBehaviorSanitizer; any report (crash, leak, undefined behaviour,
# timeout, out of memory) stops the run with the input that caused it.
#
#   tests/fuzz/run_fuzz.sh [-n RUNS] [-t SECONDS] [-b BUILD_DIR] [PARSER...]
#
#   -n RUNS     executions per parser (default 1000000; 0: no limit, see -t)
#   -t SECONDS  time limit per parser (default 0: no limit, see -n)
#   -b DIR      the clang build (default build-fuzz); configured if absent
#               (scripts/sanitize.sh's build-asan has the fuzz targets too)
#   PARSER      any of obj pc2 mdd npy gltf cager (default all six)
#
# Each parser keeps its corpus in DIR/fuzz/<parser>/corpus, so later runs
# start where earlier ones stopped; it is seeded from small files the
# library's writers produce (cager_fuzz_driver --write-seeds), the committed
# regression inputs (tests/fuzz/regression) and, when ./build/cager exists,
# the small files of `cager demo`. A failing input is left in
# DIR/fuzz/<parser>/ as crash-*, leak-*, timeout-* or oom-*; replay it with
# DIR/tests/cager_fuzz_<parser> FILE. Needs clang and libclang-rt-14-dev
# (scripts/install_deps.sh --sanitizers).
set -euo pipefail
cd "$(dirname "$0")/../.."

runs=1000000
seconds=0
build=build-fuzz
while getopts "n:t:b:h" opt; do
  case $opt in
    n) runs=$OPTARG ;;
    t) seconds=$OPTARG ;;
    b) build=$OPTARG ;;
    *) sed -n '2,21p' "$0" | sed 's/^# \{0,1\}//'; exit 2 ;;
  esac
done
shift $((OPTIND - 1))
parsers=("$@")
((${#parsers[@]})) || parsers=(obj pc2 mdd npy gltf cager)
for p in "${parsers[@]}"; do
  case $p in obj|pc2|mdd|npy|gltf|cager) ;; *) echo "unknown parser '$p'" >&2; exit 2 ;; esac
done
if [ "$runs" = 0 ] && [ "$seconds" = 0 ]; then echo "give -n RUNS or -t SECONDS" >&2; exit 2; fi

launcher=()
command -v ccache >/dev/null && launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
if [ ! -f "$build/CMakeCache.txt" ]; then
  # -O1 -g: fast enough to fuzz, and reports with line numbers.
  CXX=clang++ cmake -S . -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
    -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g" "${launcher[@]}" \
    -DCAGER_LIBFUZZER=ON -DCAGER_WERROR="${CAGER_WERROR:-OFF}" -DCAGER_BUILD_CAGEGEN=OFF \
    -DCAGER_BUILD_BENCH=OFF >/dev/null
fi
targets=(cager_fuzz_driver)
for p in "${parsers[@]}"; do targets+=("cager_fuzz_$p"); done
cmake --build "$build" --target "${targets[@]}"

seeds=$(mktemp -d)
trap 'rm -rf "$seeds"' EXIT
"$build/tests/cager_fuzz_driver" --write-seeds "$seeds"
if [ -x build/cager ]; then
  build/cager demo -o "$seeds/demo" --quiet
fi

status=0
summary=()
for p in "${parsers[@]}"; do
  work="$build/fuzz/$p"
  mkdir -p "$work/corpus"
  cp -n "$seeds/$p"/* "$work/corpus/" 2>/dev/null || true
  cp -n tests/fuzz/regression/"$p"/* "$work/corpus/" 2>/dev/null || true
  if [ -d "$seeds/demo" ]; then
    ext=$p; [ "$p" = gltf ] && ext=glb
    find "$seeds/demo" -name "*.$ext" -size -16k -exec cp -n {} "$work/corpus/" \;
  fi
  rm -f "$work"/crash-* "$work"/leak-* "$work"/timeout-* "$work"/oom-*
  limits=()
  [ "$runs" != 0 ] && limits+=(-runs="$runs")
  [ "$seconds" != 0 ] && limits+=(-max_total_time="$seconds")
  echo "== $p: ${limits[*]}"
  start=$(date +%s)
  rc=0
  # -timeout: seconds per input; -rss_limit_mb: a lying count that allocates
  # gigabytes is a bug too. The harnesses read no environment.
  ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
    "$build/tests/cager_fuzz_$p" "$work/corpus" "${limits[@]}" -timeout=10 -rss_limit_mb=2048 \
    -print_final_stats=1 -artifact_prefix="$work/" >"$work/log" 2>&1 || rc=$?
  elapsed=$(( $(date +%s) - start ))
  execs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$work/log" | grep -o '[0-9]*$' || echo "?")
  files=$(find "$work/corpus" -type f | wc -l)
  bytes=$(du -sb "$work/corpus" | cut -f1)
  line="$p: $execs executions in $elapsed s, corpus $files files ($bytes bytes)"
  artifact=$(ls "$work"/crash-* "$work"/leak-* "$work"/timeout-* "$work"/oom-* 2>/dev/null | head -1 || true)
  if [ "$rc" != 0 ] || [ -n "$artifact" ]; then
    line="$line: FAILED (exit $rc) ${artifact:-see $work/log}"
    tail -40 "$work/log" >&2
    status=1
  fi
  echo "$line"
  summary+=("$line")
done
echo "== summary ($(date -u '+%Y-%m-%d %H:%M UTC'), $(clang++ --version | head -1))"
printf '%s\n' "${summary[@]}"
exit $status
